//! The node's ROS 2 parameters: how it was started, read-only.

use ros2_client::{NodeOptions, ParameterValue};

use crate::{Demo, Settings};

pub(super) fn node_options(settings: &Settings) -> NodeOptions {
    let c = &settings.config;
    let demo = settings.demo.unwrap_or(Demo {
        robots: 0,
        seconds: 0.0,
        realtime: false,
    });
    let int = |v: u64| ParameterValue::Integer(i64::try_from(v).unwrap_or(i64::MAX));
    let params = vec![
        (
            "config",
            ParameterValue::String(settings.config_path.clone()),
        ),
        ("seed", int(c.seed)),
        (
            "command_timeout_ms",
            int(settings.rules.timeout.as_millis() as u64),
        ),
        (
            "timeout_policy",
            ParameterValue::String(settings.rules.policy.name().into()),
        ),
        (
            "wait_limit_s",
            ParameterValue::Double(settings.rules.wait_limit.as_secs_f64()),
        ),
        (
            "match_timeout_s",
            ParameterValue::Double(settings.match_timeout.as_secs_f64()),
        ),
        (
            "await_observers",
            ParameterValue::String(settings.await_observers.to_string()),
        ),
        ("decimation", int(u64::from(c.window.decimation))),
        (
            "actuation_delay_steps",
            int(u64::from(c.window.actuation_delay_steps)),
        ),
        (
            "lockstep",
            ParameterValue::String(settings.lockstep.name().into()),
        ),
        (
            "external_slots",
            ParameterValue::IntegerArray(c.slots.external.iter().map(|&k| k as i64).collect()),
        ),
        (
            "window_duration_s",
            ParameterValue::Double(c.window.duration_s),
        ),
        ("demo_robots", int(demo.robots as u64)),
        ("demo_seconds", ParameterValue::Double(demo.seconds)),
        ("realtime", ParameterValue::Boolean(demo.realtime)),
    ];
    node_support::read_only_options(
        params,
        "/physics reads it once at start from its config and arguments; restart the node to \
         change it",
    )
}
