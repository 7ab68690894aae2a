//! Every topic name, message type name and QoS of the ecosystem.
//!
//! | topic | type | from -> to | QoS |
//! |---|---|---|---|
//! | `/clock` | rosgraph_msgs/Clock | physics -> all | reliable, keep last 1 |
//! | `/robot_<k>/joint_states` | sensor_msgs/JointState | physics -> controller | [`control_qos`] |
//! | `/robot_<k>/direction` | geometry_msgs/Vector3Stamped | physics -> controller | [`control_qos`] |
//! | `/robot_<k>/joint_commands` | std_msgs/Float64MultiArray | controller -> physics | [`control_qos`] |
//! | `/lockstep/states` | spatial_ee_msgs/LockstepStates | physics -> controller processes | [`control_qos`] |
//! | `/lockstep/commands` | spatial_ee_msgs/LockstepCommands | controller processes -> physics | [`lockstep_commands_qos`] |
//! | `/arena/poses` | geometry_msgs/PoseArray | physics -> viewers | reliable, keep last 1 |
//! | `/arena/markers` | visualization_msgs/MarkerArray | physics -> RViz, Foxglove | [`stream_qos`] |
//! | `/evolution/roster` | spatial_ee_msgs/Roster | manager -> physics, controllers | [`evolution_qos`] |
//! | `/evolution/controllers_ready` | spatial_ee_msgs/ControllersReady | controllers -> manager | [`evolution_qos`] |
//! | `/evolution/window_start` | spatial_ee_msgs/WindowStart | manager -> physics | [`evolution_qos`] |
//! | `/evolution/window_end` | spatial_ee_msgs/WindowEnd | physics -> manager | [`evolution_qos`] |
//! | `/evolution/eval_request` | spatial_ee_msgs/EvalRequest | manager -> physics | [`evolution_qos`] |
//! | `/evolution/eval_result` | spatial_ee_msgs/EvalResult | physics -> manager | [`evolution_qos`] |
//! | `/evolution/genomes` | spatial_ee_msgs/Genome | manager -> recorders | [`evolution_qos`] |
//! | `/evolution/matings` | spatial_ee_msgs/MatingEvent | manager -> recorders | [`evolution_qos`] |
//! | `/evolution/generation` | spatial_ee_msgs/GenerationStats | manager -> recorders | [`evolution_qos`] |
//! | `/evolution/config` | std_msgs/String | manager -> recorders | [`evolution_qos`] |

use ros2_client::{
    MessageTypeName, Name, QosProfile,
    names::NameError,
    qos::{Durability, History, WhenFull},
};

/// The interface package name of `msgs/package.xml`.
pub const PACKAGE: &str = "spatial_ee_msgs";

/// A topic: its ROS name and message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicSpec {
    /// Namespace, e.g. `/robot_3` or `/`.
    pub namespace: String,
    /// Base name, e.g. `joint_states`.
    pub name: &'static str,
    /// (package, type), e.g. ("sensor_msgs", "JointState").
    pub type_name: (&'static str, &'static str),
}

impl TopicSpec {
    /// The full ROS topic name, e.g. `/robot_3/joint_states`.
    pub fn ros_name(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.name)
        } else {
            format!("{}/{}", self.namespace, self.name)
        }
    }

    /// The ros2-client name.
    pub fn name(&self) -> Result<Name, NameError> {
        Name::new(&self.namespace, self.name)
    }

    /// The ROS type as rosbag2 and `ros2 topic` name it, e.g.
    /// `sensor_msgs/msg/JointState`.
    pub fn ros_type(&self) -> String {
        format!("{}/msg/{}", self.type_name.0, self.type_name.1)
    }

    /// The ros2-client message type name.
    pub fn message_type(&self) -> MessageTypeName {
        MessageTypeName::new(self.type_name.0, self.type_name.1)
    }
}

fn global(name: &'static str, type_name: (&'static str, &'static str)) -> TopicSpec {
    TopicSpec {
        namespace: "/".into(),
        name,
        type_name,
    }
}

fn slot(k: usize, name: &'static str, type_name: (&'static str, &'static str)) -> TopicSpec {
    TopicSpec {
        namespace: format!("/robot_{k}"),
        name,
        type_name,
    }
}

/// `/clock`.
pub fn clock() -> TopicSpec {
    global("clock", ("rosgraph_msgs", "Clock"))
}
/// `/arena/poses` goes out every this many physics steps of a window
/// (0.1 s of simulation time at the 2 ms step).
pub const ARENA_POSES_EVERY_STEPS: u64 = 50;

/// `/arena/poses`.
pub fn arena_poses() -> TopicSpec {
    TopicSpec {
        namespace: "/arena".into(),
        name: "poses",
        type_name: ("geometry_msgs", "PoseArray"),
    }
}
/// `/arena/markers`: the arena view for RViz / Foxglove (frame `arena`).
pub fn arena_markers() -> TopicSpec {
    TopicSpec {
        namespace: "/arena".into(),
        name: "markers",
        type_name: ("visualization_msgs", "MarkerArray"),
    }
}
/// `/robot_<k>/joint_states`.
pub fn joint_states(k: usize) -> TopicSpec {
    slot(k, "joint_states", ("sensor_msgs", "JointState"))
}
/// `/robot_<k>/direction`.
pub fn direction(k: usize) -> TopicSpec {
    slot(k, "direction", ("geometry_msgs", "Vector3Stamped"))
}
/// `/robot_<k>/joint_commands`.
pub fn joint_commands(k: usize) -> TopicSpec {
    slot(k, "joint_commands", ("std_msgs", "Float64MultiArray"))
}

/// `/lockstep/states`: every slot's joint states and direction of a
/// control step, in one message.
pub fn lockstep_states() -> TopicSpec {
    TopicSpec {
        namespace: "/lockstep".into(),
        name: "states",
        type_name: (PACKAGE, "LockstepStates"),
    }
}
/// `/lockstep/commands`: one controller process's commands of a control
/// step, in one message.
pub fn lockstep_commands() -> TopicSpec {
    TopicSpec {
        namespace: "/lockstep".into(),
        name: "commands",
        type_name: (PACKAGE, "LockstepCommands"),
    }
}

fn evolution(name: &'static str, type_name: &'static str) -> TopicSpec {
    TopicSpec {
        namespace: "/evolution".into(),
        name,
        type_name: (PACKAGE, type_name),
    }
}
/// `/evolution/roster`.
pub fn roster() -> TopicSpec {
    evolution("roster", "Roster")
}
/// `/evolution/controllers_ready`.
pub fn controllers_ready() -> TopicSpec {
    evolution("controllers_ready", "ControllersReady")
}
/// `/evolution/window_start`.
pub fn window_start() -> TopicSpec {
    evolution("window_start", "WindowStart")
}
/// `/evolution/window_end`.
pub fn window_end() -> TopicSpec {
    evolution("window_end", "WindowEnd")
}
/// `/evolution/eval_request`.
pub fn eval_request() -> TopicSpec {
    evolution("eval_request", "EvalRequest")
}
/// `/evolution/eval_result`.
pub fn eval_result() -> TopicSpec {
    evolution("eval_result", "EvalResult")
}
/// `/evolution/genomes`.
pub fn genomes() -> TopicSpec {
    evolution("genomes", "Genome")
}
/// `/evolution/matings`.
pub fn matings() -> TopicSpec {
    evolution("matings", "MatingEvent")
}
/// `/evolution/generation`.
pub fn generation() -> TopicSpec {
    evolution("generation", "GenerationStats")
}
/// `/evolution/config`: the run's resolved config YAML (what the run
/// folder's `config.yaml` holds), published once when the manager starts,
/// so a bag holds what replaying a window needs.
pub fn run_config() -> TopicSpec {
    TopicSpec {
        namespace: "/evolution".into(),
        name: "config",
        type_name: ("std_msgs", "String"),
    }
}

/// Lockstep control topics: reliable (a lost state or command would stall
/// the lockstep), volatile, keep last 1 (only the newest step matters).
pub fn control_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Block)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

/// Controller processes on `/lockstep/commands`: the reader keeps this
/// many samples, so the answers of every process to one step (one sample
/// each, all on one topic) are all there when the physics node takes them.
pub const LOCKSTEP_COMMANDS_DEPTH: usize = 256;

/// `/lockstep/commands`: [`control_qos`], but keep last
/// [`LOCKSTEP_COMMANDS_DEPTH`] (one topic carries every process's answer).
pub fn lockstep_commands_qos() -> QosProfile {
    control_qos().history(History::KeepLast {
        depth: LOCKSTEP_COMMANDS_DEPTH,
    })
}

/// Evolution topics: reliable, transient local (a late joiner, such as a
/// restarted controller process or a recorder, still gets the latest
/// roster), keep last 64.
pub fn evolution_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Block)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 64 })
}

/// `/clock`, `/arena/poses` and `/arena/markers`: reliable keep last 1, which best-effort
/// subscribers (rclcpp's clock QoS) also match.
pub fn stream_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(joint_states(0).ros_name(), "/robot_0/joint_states");
        assert_eq!(joint_commands(12).ros_name(), "/robot_12/joint_commands");
        assert_eq!(clock().ros_name(), "/clock");
        assert_eq!(arena_poses().ros_name(), "/arena/poses");
        assert_eq!(arena_markers().ros_name(), "/arena/markers");
        assert!(arena_markers().name().is_ok());
        assert_eq!(roster().ros_name(), "/evolution/roster");
        assert_eq!(run_config().ros_name(), "/evolution/config");
        assert_eq!(run_config().ros_type(), "std_msgs/msg/String");
        assert_eq!(lockstep_states().ros_name(), "/lockstep/states");
        assert_eq!(lockstep_commands().ros_name(), "/lockstep/commands");
        assert!(lockstep_commands().name().is_ok());
        assert!(joint_states(3).name().is_ok());
        assert!(clock().name().is_ok());
    }
}
