//! The ROS 2 parameter services of the real `physics_node` binary (demo
//! mode): a ros2-client service client calls `/physics/list_parameters`
//! (rcl_interfaces/ListParameters, the request/reply topics `ros2 param
//! list` uses) and `/physics/get_parameters`, and finds the node's
//! settings. Bounded in time (fails within ~20 s); the child is killed at
//! the end, also when an assertion fails. Run inside
//! `launch_scripts/loopback.sh`.

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

mod node;

use std::time::{Duration, Instant};

use futures::FutureExt as _;
use node_support::DdsSettings;
use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, ListParametersRequest, ListParametersResponse,
};
use ros2_client::{
    Message, Name, Node, NodeName, NodeOptions, QosProfile, ServiceMapping, ServiceTypeName,
    qos::History, service::Client,
};

/// The QoS of ros2-client's parameter servers (and rclcpp's services):
/// reliable, volatile, keep last 1.
fn service_qos() -> QosProfile {
    QosProfile::publisher_default().history(History::KeepLast { depth: 1 })
}

fn client<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut Node,
    service: &str,
    type_name: &str,
) -> Client<Req, Resp> {
    node.create_client::<Req, Resp>(
        ServiceMapping::Enhanced,
        &Name::new("/physics", service).expect("service name"),
        &ServiceTypeName::new("rcl_interfaces", type_name),
        service_qos(),
        service_qos(),
    )
    .expect("service client")
}

/// Call `client` with `request` until `deadline`: wait for the server's
/// endpoints to match, send, wait up to 2 s for the answer to that request,
/// send again if none came (a request written before the match is lost).
fn call<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &Node,
    client: &Client<Req, Resp>,
    request: &Req,
    deadline: Instant,
    what: &str,
) -> Resp {
    while client.wait_for_service(node).now_or_never().is_none() {
        assert!(
            Instant::now() < deadline,
            "{what}: the service never matched"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    loop {
        assert!(Instant::now() < deadline, "{what}: no response in time");
        let id = client
            .send_request(request.clone())
            .unwrap_or_else(|e| panic!("{what}: sending the request: {e:?}"));
        let resend = Instant::now() + Duration::from_secs(2);
        while Instant::now() < resend.min(deadline) {
            match client.receive_response() {
                Ok(Some((got, response))) if got == id => return response,
                Ok(Some(_)) => {} // an answer to an earlier, resent request
                Ok(None) => std::thread::sleep(Duration::from_millis(10)),
                Err(e) => panic!("{what}: reading the response: {e:?}"),
            }
        }
    }
}

#[test]
fn parameter_services_list_the_node_settings() {
    e2e::require_loopback_only();
    let domain = 30 + (std::process::id() % 50) as u16;
    let mut child = node::start(
        domain,
        &[
            "--demo-robots",
            "1",
            "--demo-seconds",
            "60",
            "--realtime",
            "--seed",
            "1234",
        ],
    );
    let deadline = Instant::now() + Duration::from_secs(20);

    let context = node_support::make_context(DdsSettings::localhost(domain)).expect("DDS context");
    let mut node = context
        .new_node(
            NodeName::new("/", "parameters_test").expect("name"),
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .expect("node");
    let list = client::<ListParametersRequest, ListParametersResponse>(
        &mut node,
        "list_parameters",
        "ListParameters",
    );
    let get = client::<GetParametersRequest, GetParametersResponse>(
        &mut node,
        "get_parameters",
        "GetParameters",
    );
    // The spinner delivers the match events wait_for_service needs.
    let _spin = node_support::node::spin(&mut node).expect("spinner");

    let listed = call(
        &node,
        &list,
        &ListParametersRequest {
            prefixes: Vec::new(),
            depth: 0,
        },
        deadline,
        "/physics/list_parameters",
    );
    let names = &listed.result.names;
    for want in [
        "config",
        "seed",
        "command_timeout_ms",
        "timeout_policy",
        "decimation",
        "actuation_delay_steps",
        "lockstep",
        "external_slots",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} missing from {names:?}"
        );
    }

    let got = call(
        &node,
        &get,
        &GetParametersRequest {
            names: vec!["seed".into(), "timeout_policy".into(), "demo_robots".into()],
        },
        deadline,
        "/physics/get_parameters",
    );
    let v = &got.values;
    assert_eq!(v.len(), 3, "{v:?}");
    assert_eq!(v[0].int_value, 1234, "seed: {:?}", v[0]);
    // Demo mode holds every slot's last command.
    assert_eq!(v[1].string_value, "hold", "timeout_policy: {:?}", v[1]);
    assert_eq!(v[2].int_value, 1, "demo_robots: {:?}", v[2]);

    assert!(
        child.0.try_wait().expect("wait").is_none(),
        "physics_node exited early"
    );
}
