//! The ROS 2 Jazzy command line (`ros2`, installed by
//! `launch_scripts/setup.sh` from `vendor/ros2-python/`) against a running
//! ecosystem, as a user gets it: `source launch_scripts/ros2_env.sh RUN`
//! in a shell, then `ros2 ...`. The ecosystem runs in a network namespace
//! of its own (`launch_scripts/loopback.sh`, as `run.sh` starts it), so
//! every call also goes through the namespace wrapper the env script puts
//! on PATH. `topic info -v` shows the type hash rosidl computes for every
//! endpoint of a project topic. Every call passes `--no-daemon` where the verb takes it, and
//! the test checks that no `ros2` daemon is left.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

#[path = "support/records.rs"]
mod records;
mod support;

use support::root;

/// Four robots (the population stays 4 under fitness death), two
/// controller processes, windows short enough that every topic carries
/// samples within a few seconds, and generations enough to outlast the
/// calls (the test stops the run itself).
const CONFIG: &str = "name: ros2cli\nseed: 5\ngenerations: 2000\npopulation: {initial: 4, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.3}\nwindow: {duration_s: 1.5, decimation: 5}\ndeath: {method: fitness}\n";
const ROBOTS: usize = 4;

/// `ros2 ARGS` in a shell that sourced `launch_scripts/ros2_env.sh RUN`,
/// bounded by `limit`.
fn ros2(run: &Path, args: &[&str], limit: Duration) -> Output {
    support::output(
        Command::new("bash")
            .arg("-c")
            .arg(r#"e=$0; r=$1; shift; source "$e" "$r" || exit 97; exec ros2 "$@""#)
            .arg(root().join("launch_scripts/ros2_env.sh"))
            .arg(run)
            .args(args),
        limit,
        &[&run.join("logs")],
    )
}

/// Its stdout, after checking it succeeded.
fn ros2_ok(run: &Path, args: &[&str]) -> String {
    let o = ros2(run, args, Duration::from_secs(60));
    support::ok(&o, &format!("ros2 {}", args.join(" ")));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Every process whose command line names the `ros2` daemon.
fn daemons() -> Vec<u32> {
    std::fs::read_dir("/proc")
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&pid| {
            support::cmdline(pid)
                .iter()
                .any(|a| a.contains("_ros2_daemon"))
        })
        .collect()
}

/// The topics and types the run's nodes (and the `ros2` tool's own node)
/// have: msgs/README.md's table for `ROBOTS` slots.
fn expected_topics() -> BTreeMap<String, String> {
    let mut t: BTreeMap<String, String> = [
        ("/arena/markers", "visualization_msgs/msg/MarkerArray"),
        ("/arena/poses", "geometry_msgs/msg/PoseArray"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/evolution/config", "std_msgs/msg/String"),
        (
            "/evolution/controllers_ready",
            "spatial_ee_msgs/msg/ControllersReady",
        ),
        ("/evolution/eval_request", "spatial_ee_msgs/msg/EvalRequest"),
        ("/evolution/eval_result", "spatial_ee_msgs/msg/EvalResult"),
        (
            "/evolution/generation",
            "spatial_ee_msgs/msg/GenerationStats",
        ),
        ("/evolution/genomes", "spatial_ee_msgs/msg/Genome"),
        ("/evolution/matings", "spatial_ee_msgs/msg/MatingEvent"),
        ("/evolution/roster", "spatial_ee_msgs/msg/Roster"),
        ("/evolution/window_end", "spatial_ee_msgs/msg/WindowEnd"),
        ("/evolution/window_start", "spatial_ee_msgs/msg/WindowStart"),
        ("/lockstep/commands", "spatial_ee_msgs/msg/LockstepCommands"),
        ("/lockstep/states", "spatial_ee_msgs/msg/LockstepStates"),
        ("/parameter_events", "rcl_interfaces/msg/ParameterEvent"),
        ("/rosout", "rcl_interfaces/msg/Log"),
    ]
    .into_iter()
    .map(|(a, b)| (a.to_owned(), b.to_owned()))
    .collect();
    for k in 0..ROBOTS {
        for (topic, ty) in [
            ("direction", "geometry_msgs/msg/Vector3Stamped"),
            ("joint_commands", "std_msgs/msg/Float64MultiArray"),
            ("joint_states", "sensor_msgs/msg/JointState"),
        ] {
            t.insert(format!("/robot_{k}/{topic}"), ty.to_owned());
        }
    }
    t
}

/// `ros2 topic list -t` as topic -> types.
fn topic_list(run: &Path) -> BTreeMap<String, Vec<String>> {
    ros2_ok(run, &["topic", "list", "-t", "--no-daemon"])
        .lines()
        .filter_map(|l| {
            let (name, types) = l.split_once(' ')?;
            let types = types.trim().trim_start_matches('[').trim_end_matches(']');
            Some((
                name.to_owned(),
                types.split(", ").map(str::to_owned).collect(),
            ))
        })
        .collect()
}

/// The RIHS01 hash rosidl wrote for `ros_type` (`pkg/msg/Name`): in the
/// colcon build of `msgs/` for the project's types, in `.venv/share` for
/// the standard ones.
fn rosidl_hash(ros_type: &str) -> String {
    let (pkg, name) = ros_type.split_once("/msg/").expect("pkg/msg/Name");
    let file = if pkg == "spatial_ee_msgs" {
        root().join(format!(
            "target/colcon/install/spatial_ee_msgs/share/spatial_ee_msgs/msg/{name}.json"
        ))
    } else {
        root().join(format!(".venv/share/{pkg}/msg/{name}.json"))
    };
    let text = std::fs::read_to_string(&file)
        .unwrap_or_else(|e| panic!("{}: {e} (launch_scripts/setup.sh makes it)", file.display()));
    let json: serde_json::Value = serde_json::from_str(&text).expect("rosidl JSON");
    json["type_hashes"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|h| h["type_name"] == ros_type)
        .and_then(|h| h["hash_string"].as_str())
        .unwrap_or_else(|| panic!("no hash of {ros_type} in {}", file.display()))
        .to_owned()
}

/// The text lines of a `.msg` or of `ros2 interface show`, trailing space
/// and blank lines at the end dropped.
fn lines(text: &str) -> Vec<String> {
    let mut l: Vec<String> = text.lines().map(|l| l.trim_end().to_owned()).collect();
    while l.last().is_some_and(String::is_empty) {
        l.pop();
    }
    l
}

#[test]
fn the_ros2_command_line_sees_and_describes_a_running_ecosystem() {
    support::require_loopback_only();
    assert!(
        root().join(".venv/bin/ros2").exists(),
        ".venv/bin/ros2 missing: run launch_scripts/setup.sh (it installs the Jazzy ros2 command line)"
    );
    let before = daemons();
    let bins = support::bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
    ]);
    let dir = support::tmp("ros2_cli", "run");
    let cfg = dir.join("ros2cli.yaml");
    std::fs::write(&cfg, CONFIG).expect("config");
    let run: PathBuf = dir.join("run");
    let domain = 160 + (std::process::id() % 20) as u16;
    let mut eco = support::Proc::spawn_captured(
        Command::new("bash")
            .arg(root().join("launch_scripts/loopback.sh"))
            .arg("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&run)
            .args(["--controllers", "2"])
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env("ROS_DOMAIN_ID", domain.to_string()),
        &[&run.join("logs")],
    );
    support::wait_rows(&run, 2, &mut eco, Duration::from_secs(120));

    // The env script found the run's namespace: from this one, the run's
    // nodes are out of reach.
    let env = support::output(
        Command::new("bash")
            .arg("-c")
            .arg(r#"source "$0" "$1" && printf '%s\n' "$SPATIAL_EE_NETNS_PID" "$ROS_DOMAIN_ID" "$(type -P ros2)""#)
            .arg(root().join("launch_scripts/ros2_env.sh"))
            .arg(&run),
        Duration::from_secs(60),
        &[],
    );
    support::ok(&env, "source launch_scripts/ros2_env.sh");
    let env = String::from_utf8_lossy(&env.stdout).into_owned();
    let env: Vec<&str> = env.lines().collect();
    assert!(
        env.len() == 3
            && !env[0].is_empty()
            && env[1] == domain.to_string()
            && env[2].ends_with("launch_scripts/netns/ros2"),
        "ros2_env.sh set {env:?}"
    );

    // node list: exactly the run's nodes.
    let want_nodes: BTreeSet<String> = ["/physics", "/evolution_manager"]
        .into_iter()
        .map(str::to_owned)
        .chain((0..2).map(|p| format!("/controller_process_{p}")))
        .chain((0..ROBOTS).map(|k| format!("/controller_{k}")))
        .collect();
    let mut nodes = BTreeSet::new();
    for _ in 0..10 {
        nodes = ros2_ok(&run, &["node", "list", "--no-daemon"])
            .lines()
            .map(str::to_owned)
            .collect();
        if nodes == want_nodes {
            break;
        }
        eco.assert_running();
    }
    assert_eq!(nodes, want_nodes, "ros2 node list");

    // topic list -t: exactly the table's topics, one type each.
    let want_topics = expected_topics();
    let topics = topic_list(&run);
    let got: BTreeMap<String, String> = topics
        .iter()
        .map(|(t, types)| {
            assert_eq!(types.len(), 1, "{t} has types {types:?}");
            (t.clone(), types[0].clone())
        })
        .collect();
    assert_eq!(got, want_topics, "ros2 topic list -t");

    // topic echo --once: one topic of every type the run publishes
    // (parameter events and rosout only carry samples on events).
    let mut echoed = BTreeMap::<String, String>::new();
    for (topic, ty) in &want_topics {
        if echoed.contains_key(ty) || ty.starts_with("rcl_interfaces/") {
            continue;
        }
        // The type is given: without a daemon, `echo` looks the type up
        // before discovery has told it.
        let text = ros2_ok(
            &run,
            &[
                "topic",
                "echo",
                topic,
                ty,
                "--once",
                "--no-daemon",
                "--full-length",
            ],
        );
        assert!(text.contains("---"), "ros2 topic echo {topic}:\n{text}");
        echoed.insert(ty.clone(), text);
    }
    let config = &echoed["std_msgs/msg/String"];
    assert!(config.contains("seed: 5"), "/evolution/config:\n{config}");
    let stats = &echoed["spatial_ee_msgs/msg/GenerationStats"];
    assert!(
        stats.contains(&format!("population: {ROBOTS}")) && stats.contains("dropped_topics: []"),
        "/evolution/generation:\n{stats}"
    );
    let roster = &echoed["spatial_ee_msgs/msg/Roster"];
    assert!(roster.contains("ids:"), "/evolution/roster:\n{roster}");

    // topic hz /clock: the physics node's clock ticks.
    // `hz` runs until stopped: the shell's timeout stops it.
    let hz = support::output(
        Command::new("bash")
            .arg("-c")
            .arg(r#"source "$0" "$1" || exit 97; timeout -s INT 8 ros2 topic hz /clock; true"#)
            .arg(root().join("launch_scripts/ros2_env.sh"))
            .arg(&run),
        Duration::from_secs(60),
        &[],
    );
    let hz = String::from_utf8_lossy(&hz.stdout).into_owned();
    let rate = hz
        .lines()
        .filter_map(|l| l.trim().strip_prefix("average rate: "))
        .filter_map(|r| r.trim().parse::<f64>().ok())
        .next_back();
    assert!(rate.is_some_and(|r| r > 0.0), "ros2 topic hz /clock:\n{hz}");

    // topic info -v: publisher, QoS.
    let info = ros2_ok(
        &run,
        &["topic", "info", "-v", "/evolution/roster", "--no-daemon"],
    );
    for want in [
        "Type: spatial_ee_msgs/msg/Roster",
        "Publisher count: 1",
        "Node name: evolution_manager",
        "Reliability: RELIABLE",
        "Durability: TRANSIENT_LOCAL",
    ] {
        assert!(
            info.contains(want),
            "ros2 topic info -v /evolution/roster lacks {want:?}:\n{info}"
        );
    }
    let info = ros2_ok(&run, &["topic", "info", "-v", "/clock", "--no-daemon"]);
    assert!(
        info.contains("Node name: physics") && info.contains("Durability: VOLATILE"),
        "ros2 topic info -v /clock:\n{info}"
    );

    // Every endpoint of a project topic announces the type hash that
    // rosidl computes for its type (the JSON files of the colcon build and
    // of the Jazzy wheels).
    for (topic, ty) in &want_topics {
        if ty.starts_with("rcl_interfaces/")
            || (topic.starts_with("/robot_") && !topic.starts_with("/robot_0/"))
        {
            continue;
        }
        let want = rosidl_hash(ty);
        let info = ros2_ok(&run, &["topic", "info", "-v", topic, "--no-daemon"]);
        let hashes: Vec<&str> = info
            .lines()
            .filter_map(|l| l.trim().strip_prefix("Topic type hash: "))
            .collect();
        assert!(
            !hashes.is_empty() && hashes.iter().all(|h| *h == want),
            "ros2 topic info -v {topic}: hashes {hashes:?}, rosidl's {want}:\n{info}"
        );
    }

    // Parameters: listed, read, described as read-only, and a set refused.
    let list = ros2_ok(&run, &["param", "list", "/physics", "--no-daemon"]);
    for p in ["seed", "decimation", "lockstep", "config"] {
        assert!(
            list.lines().any(|l| l.trim() == p),
            "ros2 param list /physics lacks {p}:\n{list}"
        );
    }
    let seed = ros2_ok(&run, &["param", "get", "/physics", "seed", "--no-daemon"]);
    assert!(
        seed.contains("Integer value is: 5"),
        "ros2 param get:\n{seed}"
    );
    let gens = ros2_ok(
        &run,
        &[
            "param",
            "get",
            "/evolution_manager",
            "generations",
            "--no-daemon",
        ],
    );
    assert!(
        gens.contains("Integer value is: 2000"),
        "ros2 param get:\n{gens}"
    );
    for (node, param) in [
        ("/physics", "decimation"),
        ("/evolution_manager", "seed"),
        ("/controller_process_1", "process"),
    ] {
        let d = ros2_ok(&run, &["param", "describe", node, param, "--no-daemon"]);
        assert!(
            d.contains("Type: integer")
                && d.contains("Read only: true")
                && !d.contains("description missing"),
            "ros2 param describe {node} {param}:\n{d}"
        );
    }
    let set = ros2(
        &run,
        &["param", "set", "/physics", "seed", "6", "--no-daemon"],
        Duration::from_secs(60),
    );
    let said =
        String::from_utf8_lossy(&set.stdout).into_owned() + &String::from_utf8_lossy(&set.stderr);
    assert!(
        said.contains("Setting parameter failed") && said.contains("read-only"),
        "ros2 param set /physics seed 6:\n{said}"
    );
    let seed = ros2_ok(&run, &["param", "get", "/physics", "seed", "--no-daemon"]);
    assert!(
        seed.contains("Integer value is: 5"),
        "after the refused set:\n{seed}"
    );

    // node info: the manager's endpoints and services.
    let info = ros2_ok(&run, &["node", "info", "/evolution_manager", "--no-daemon"]);
    for want in [
        "/evolution/roster: spatial_ee_msgs/msg/Roster",
        "/evolution/window_end: spatial_ee_msgs/msg/WindowEnd",
        "/evolution/eval_result: spatial_ee_msgs/msg/EvalResult",
        "/evolution_manager/get_parameters: rcl_interfaces/srv/GetParameters",
    ] {
        assert!(
            info.contains(want),
            "ros2 node info lacks {want:?}:\n{info}"
        );
    }

    // service list: every parameterised node's parameter services.
    let services = ros2_ok(&run, &["service", "list", "--no-daemon"]);
    for node in ["physics", "evolution_manager", "controller_process_0"] {
        for s in [
            "get_parameters",
            "set_parameters",
            "describe_parameters",
            "list_parameters",
        ] {
            let want = format!("/{node}/{s}");
            assert!(
                services.lines().any(|l| l.trim() == want),
                "ros2 service list lacks {want}:\n{services}"
            );
        }
    }

    // interface show: the colcon-built interface is msgs/msg/*.msg.
    for name in ["Roster", "GenerationStats", "WindowEnd"] {
        let shown = ros2_ok(
            &run,
            &["interface", "show", &format!("spatial_ee_msgs/msg/{name}")],
        );
        let file =
            std::fs::read_to_string(root().join(format!("msgs/msg/{name}.msg"))).expect("msg");
        assert_eq!(
            lines(&shown),
            lines(&file),
            "ros2 interface show spatial_ee_msgs/msg/{name}"
        );
    }

    eco.assert_running();
    eco.kill();
    let left: Vec<u32> = daemons()
        .into_iter()
        .filter(|p| !before.contains(p))
        .collect();
    assert!(left.is_empty(), "ros2 daemons left running: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The colcon install of the workspace (`colcon build` at the root, which
/// launch_scripts/test.sh runs after the release build): the node
/// executables, byte for byte the release binaries, and the launch file
/// as in the repository. Its prefix.
fn colcon_install() -> PathBuf {
    let bins = support::bin_dir(&NODE_EXECUTABLES);
    let prefix = root().join("target/colcon/install/spatial_ee");
    let stale = "run `colcon build` at the repository root after `cargo build --release` \
        (in a shell that sourced launch_scripts/ros2_env.sh; launch_scripts/test.sh does)";
    for exe in NODE_EXECUTABLES {
        let installed = prefix.join("lib/spatial_ee").join(exe);
        let a = std::fs::read(&installed)
            .unwrap_or_else(|e| panic!("{}: {e}: {stale}", installed.display()));
        assert!(
            a == std::fs::read(bins.join(exe)).expect("release binary"),
            "{} is not the release build's: {stale}",
            installed.display()
        );
    }
    let launch = "launch/ecosystem.launch.py";
    assert_eq!(
        std::fs::read_to_string(prefix.join("share/spatial_ee").join(launch)).ok(),
        std::fs::read_to_string(root().join("nodes/spatial_ee").join(launch)).ok(),
        "the installed {launch}: {stale}"
    );
    prefix
}

/// The executables of the spatial_ee package.
const NODE_EXECUTABLES: [&str; 5] = [
    "bag_recorder",
    "controller_node",
    "evolution_manager",
    "foxglove_bridge",
    "physics_node",
];

#[test]
fn node_binaries_take_ros_arguments_and_a_published_command_moves_a_joint() {
    support::require_loopback_only();
    let prefix = colcon_install();
    let dir = support::tmp("ros2_cli", "ros-args");
    let domain = 180 + (std::process::id() % 20) as u16;
    // A run folder that names only the domain: ros2_env.sh then enters no
    // namespace (the node runs in this one).
    std::fs::create_dir_all(dir.join("logs")).expect("logs");
    std::fs::write(
        dir.join("logs/ros2.env"),
        format!("ROS_DOMAIN_ID={domain}\nROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST\n"),
    )
    .expect("ros2.env");
    let params = dir.join("params.yaml");
    std::fs::write(
        &params,
        "/**:\n  ros__parameters:\n    realtime: true\n/lab/arena:\n  ros__parameters:\n    seed: 3\n    demo_seconds: 40.0\n",
    )
    .expect("params file");
    // The package's executables, as `ros2 pkg executables` lists them.
    let listed = ros2_ok(&dir, &["pkg", "executables", "spatial_ee"]);
    let want: Vec<String> = NODE_EXECUTABLES
        .iter()
        .map(|e| format!("spatial_ee {e}"))
        .collect();
    assert_eq!(lines(&listed), want, "ros2 pkg executables spatial_ee");
    // Started by `ros2 run`, from the colcon install.
    let log = dir.join("physics.log");
    let mut physics = support::Proc::spawn(
        Command::new("bash")
            .arg("-c")
            .arg(r#"e=$0; r=$1; shift; source "$e" "$r" 2>/dev/null || exit 97; exec ros2 "$@""#)
            .arg(root().join("launch_scripts/ros2_env.sh"))
            .arg(&dir)
            .args([
                "run",
                "spatial_ee",
                "physics_node",
                "--ros-args",
                "-r",
                "__node:=arena",
                "-r",
                "__ns:=/lab",
                "-r",
                "/arena/poses:=/lab/poses",
                "-p",
                "demo_robots:=1",
                "--params-file",
            ])
            .arg(&params)
            .args(["--log-level", "warn"])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .stdout(std::fs::File::create(&log).expect("log"))
            .stderr(std::fs::File::create(dir.join("physics.err")).expect("log")),
        &[&log, &dir.join("physics.err")],
    );
    let nodes = support::poll(Duration::from_secs(30), Duration::from_millis(200), || {
        physics.assert_running();
        let n = ros2_ok(&dir, &["node", "list", "--no-daemon"]);
        n.lines().any(|l| l.trim() == "/lab/arena").then_some(n)
    });
    assert!(nodes.is_some(), "no /lab/arena in ros2 node list");
    let installed = prefix.join("lib/spatial_ee/physics_node");
    let started = support::descendants_named(physics.id(), "physics_node");
    assert!(
        started
            .iter()
            .any(|(_, argv)| argv.first().map(PathBuf::from) == Some(installed.clone())),
        "ros2 run started no {}: {started:?}",
        installed.display()
    );
    let get = |p: &str| ros2_ok(&dir, &["param", "get", "/lab/arena", p, "--no-daemon"]);
    assert!(
        get("seed").contains("Integer value is: 3"),
        "{}",
        get("seed")
    );
    assert!(
        get("realtime").contains("Boolean value is: True"),
        "{}",
        get("realtime")
    );
    assert!(get("demo_robots").contains("Integer value is: 1"));
    let topics = ros2_ok(&dir, &["topic", "list", "--no-daemon"]);
    assert!(
        topics.lines().any(|l| l == "/lab/poses") && !topics.lines().any(|l| l == "/arena/poses"),
        "the remap of /arena/poses:\n{topics}"
    );

    // Demo mode takes a command from any writer: one `ros2 topic pub
    // --once` moves the joints toward its targets.
    let position = || -> Vec<f64> {
        let text = ros2_ok(
            &dir,
            &[
                "topic",
                "echo",
                "/robot_0/joint_states",
                "sensor_msgs/msg/JointState",
                "--once",
                "--no-daemon",
                "--field",
                "position",
            ],
        );
        // A float64[] field prints as Python shows it: `array('d', [...])`.
        let inner = text
            .split_once('[')
            .and_then(|(_, r)| r.split_once(']'))
            .map_or("", |(l, _)| l);
        inner
            .split(',')
            .filter_map(|v| v.trim().parse::<f64>().ok())
            .collect()
    };
    let before = position();
    assert_eq!(before.len(), 8, "joint positions {before:?}");
    let error = |p: &[f64]| p.iter().map(|x| (x - 0.6).abs()).sum::<f64>() / 8.0;
    let err0 = error(&before);
    // `--once` publishes one sample as soon as it sees the node's reader,
    // which may not have seen the new writer yet (discovery is not
    // symmetric in time; the command topic keeps no history): a lost
    // first sample is sent again by another `ros2 topic pub --once`.
    let mut moved = None;
    for _ in 0..5 {
        let sent = ros2_ok(
            &dir,
            &[
                "topic",
                "pub",
                "--once",
                "-w",
                "1",
                "/robot_0/joint_commands",
                "std_msgs/msg/Float64MultiArray",
                "{data: [0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6]}",
            ],
        );
        assert!(sent.contains("publishing"), "ros2 topic pub:\n{sent}");
        moved = support::poll(Duration::from_secs(6), Duration::from_millis(200), || {
            let now = position();
            (now.len() == 8 && error(&now) < 0.3 && error(&now) < 0.5 * err0).then_some(now)
        });
        if moved.is_some() {
            break;
        }
    }
    assert!(
        moved.is_some(),
        "the joints did not follow the command: mean |error| {err0:.3} rad before, now {:?}",
        position()
    );

    physics.kill();
    // --log-level warn: none of the node's info lines.
    let err = std::fs::read_to_string(dir.join("physics.err")).unwrap_or_default();
    assert!(
        !err.contains(" INFO "),
        "info lines at --log-level warn:\n{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `ros2 launch spatial_ee ecosystem.launch.py` in a shell that sourced
/// launch_scripts/ros2_env.sh, in `dir`, on `domain`: its output.
fn ros2_launch(dir: &Path, domain: u16, args: &[&str]) -> Output {
    support::output(
        &mut ros2_launch_command(dir, domain, args),
        Duration::from_secs(240),
        &[&dir.join("ros_log")],
    )
}

/// The command of [`ros2_launch`] (the shell execs `ros2 launch`, so its
/// pid is the launch's).
fn ros2_launch_command(dir: &Path, domain: u16, args: &[&str]) -> Command {
    // A folder that names only the domain: ros2_env.sh takes it from there
    // (and enters no namespace).
    std::fs::create_dir_all(dir.join("logs")).expect("logs");
    std::fs::write(
        dir.join("logs/ros2.env"),
        format!("ROS_DOMAIN_ID={domain}\nROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST\n"),
    )
    .expect("ros2.env");
    let mut cmd = Command::new("bash");
    cmd
            .arg("-c")
            .arg(r#"e=$0; r=$1; shift; source "$e" "$r" 2>/dev/null || exit 97; exec ros2 launch spatial_ee ecosystem.launch.py "$@""#)
            .arg(root().join("launch_scripts/ros2_env.sh"))
            .arg(dir)
            .args(args)
            .current_dir(dir)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("ROS_LOCALHOST_ONLY")
            .env("ROS_LOG_DIR", dir.join("ros_log"));
    cmd
}

#[test]
fn ros2_launch_runs_the_ecosystem_from_the_colcon_install_with_the_in_process_records() {
    support::require_loopback_only();
    colcon_install();
    let bins = support::bin_dir(&["spatial-ee"]);
    let dir = support::tmp("ros2_cli", "launch");
    let domain = 200 + (std::process::id() % 20) as u16;
    std::fs::write(
        dir.join("small.yaml"),
        "name: launch\nseed: 17\ngenerations: 8\npopulation: {initial: 6, min: 2, max: 60}\n\
         evaluation: {duration_s: 0.3}\nwindow: {duration_s: 1.5, decimation: 5}\ndeath: {method: fitness}\n",
    )
    .expect("config");
    let reference = dir.join("reference");
    let o = support::output(
        Command::new(bins.join("spatial-ee"))
            .arg("run")
            .arg(dir.join("small.yaml"))
            .args(["--set", "seed=2", "--out"])
            .arg(&reference),
        Duration::from_secs(120),
        &[],
    );
    support::ok(&o, "spatial-ee run (the in-process twin)");

    // Relative paths, as a user types them in the run's folder.
    let o = ros2_launch(
        &dir,
        domain,
        &["config:=small.yaml", "seed:=2", "out:=launched"],
    );
    let console = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    support::ok(&o, "ros2 launch spatial_ee ecosystem.launch.py");
    let out = dir.join("launched");
    records::assert_same_records(&reference, &out, &console);
    // A healthy launch: the manager's progress, each process finished
    // cleanly, nothing alarming.
    for bad in ["ERROR", "WARN", "process has died"] {
        assert!(!console.contains(bad), "{bad} in the launch:\n{console}");
    }
    for exe in [
        "physics_node",
        "controller_node_0",
        "controller_node_1",
        "evolution_manager",
    ] {
        assert!(
            console
                .lines()
                .any(|l| l.starts_with(&format!("[INFO] [{exe}-"))
                    && l.contains("process has finished cleanly")),
            "{exe} did not finish cleanly:\n{console}"
        );
    }
    assert!(
        console.contains("generation done"),
        "no progress of the manager on the console:\n{console}"
    );

    // Bad arguments: named, with what is allowed, and nothing started.
    for (arg, says) in [
        (
            "controllers:=0",
            "controllers:=0: must be a positive integer",
        ),
        (
            "lockstep:=fast",
            "lockstep:=fast: must be batched or per-robot",
        ),
        ("seed:=-1", "seed:=-1: must be a non-negative integer"),
    ] {
        let o = ros2_launch(&dir, domain, &["config:=small.yaml", arg, "out:=refused"]);
        let text =
            String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
        assert!(!o.status.success() && text.contains(says), "{arg}:\n{text}");
        assert!(!dir.join("refused").exists(), "{arg} wrote a run folder");
    }
    // kill -9 of `ros2 launch` mid-run: its nodes notice and stop (their
    // stderr, a pipe to the launch, is broken by then).
    std::fs::write(
        dir.join("long.yaml"),
        std::fs::read_to_string(dir.join("small.yaml"))
            .expect("config")
            .replace("generations: 8", "generations: 500"),
    )
    .expect("config");
    let mut launch = support::Proc::spawn(
        ros2_launch_command(&dir, domain, &["config:=long.yaml", "out:=killed"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null()),
        &[&dir.join("ros_log")],
    );
    support::wait_rows(
        &dir.join("killed"),
        3,
        &mut launch,
        Duration::from_secs(120),
    );
    let nodes: Vec<u32> = ["physics_node", "controller_node", "evolution_manager"]
        .iter()
        .flat_map(|n| support::descendants_named(launch.id(), n))
        .map(|(pid, _)| pid)
        .collect();
    assert_eq!(nodes.len(), 4, "the launch's nodes: {nodes:?}");
    launch.signal("KILL");
    let left = support::all_gone(&nodes, Duration::from_secs(10));
    assert!(
        left.is_empty(),
        "nodes alive 10 s after kill -9 of ros2 launch: {left:?}"
    );
    launch.kill();

    let o = ros2_launch(&dir, domain, &["config:=missing.yaml"]);
    let text =
        String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
    assert!(
        !o.status.success() && text.contains("config:=missing.yaml: no such file"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
