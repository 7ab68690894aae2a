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
    let params: Vec<node_support::ReadOnly> = vec![
        (
            "config",
            ParameterValue::String(settings.config_path.clone()),
            "the experiment config file the node read",
        ),
        ("seed", int(c.seed), "the config's seed"),
        (
            "command_timeout_ms",
            int(settings.rules.timeout.as_millis() as u64),
            "how long a control step waits for a slot's command, ms",
        ),
        (
            "timeout_policy",
            ParameterValue::String(settings.rules.policy.name().into()),
            "what a late command leads to: hold (the slot keeps its last targets) or wait (up to wait_limit_s)",
        ),
        (
            "wait_limit_s",
            ParameterValue::Double(settings.rules.wait_limit.as_secs_f64()),
            "the longest a control step waits for a late command under timeout_policy wait, s",
        ),
        (
            "match_timeout_s",
            ParameterValue::Double(settings.match_timeout.as_secs_f64()),
            "the longest a window waits for every slot's controller endpoints to match, s",
        ),
        (
            "await_observers",
            ParameterValue::String(settings.await_observers.to_string()),
            "slots whose joint_states must have a subscriber (a recorder) before a window starts: all, none or a list",
        ),
        (
            "decimation",
            int(u64::from(c.window.decimation)),
            "physics steps per control step",
        ),
        (
            "actuation_delay_steps",
            int(u64::from(c.window.actuation_delay_steps)),
            "control steps between a command and its targets taking effect",
        ),
        (
            "lockstep",
            ParameterValue::String(settings.lockstep.name().into()),
            "how states and commands travel: batched (/lockstep/*) or per-robot (/robot_<k>/*)",
        ),
        (
            "external_slots",
            ParameterValue::IntegerArray(c.slots.external.iter().map(|&k| k as i64).collect()),
            "slots driven by an outside node on /robot_<k>/joint_commands",
        ),
        (
            "window_duration_s",
            ParameterValue::Double(c.window.duration_s),
            "simulated length of a mating window, s",
        ),
        (
            "demo_robots",
            int(demo.robots as u64),
            "robots of the demo arena (0: no demo, the node serves a run)",
        ),
        (
            "demo_seconds",
            ParameterValue::Double(demo.seconds),
            "simulated length of the demo, s",
        ),
        (
            "realtime",
            ParameterValue::Boolean(demo.realtime),
            "whether the demo runs at wall-clock speed",
        ),
    ];
    node_support::read_only_options(
        params,
        "/physics reads it once at start from its config and arguments; restart the node to \
         change it",
        &crate::ROS_ARGS,
    )
}
