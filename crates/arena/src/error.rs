use crate::sim::Pose;

/// Everything that can go wrong when building or driving a world.
#[derive(Debug, thiserror::Error)]
pub enum ArenaError {
    /// The linked libmujoco is not the version the project pins.
    #[error(
        "MuJoCo {found} is loaded but the project needs {expected}: run `bash launch_scripts/setup.sh` and rebuild"
    )]
    MujocoVersion {
        /// Version reported by the loaded library.
        found: String,
        /// Version the project pins.
        expected: &'static str,
    },
    /// More robots than the arena accepts.
    #[error("{requested} robots requested, the arena holds at most {max}")]
    TooManyRobots {
        /// Number asked for.
        requested: usize,
        /// The configured maximum.
        max: usize,
    },
    /// A spawn pose is NaN, infinite or outside the world box.
    #[error("robot {id}: pose {pose:?} is invalid: {reason}")]
    BadPose {
        /// Robot id.
        id: u32,
        /// The rejected pose.
        pose: Pose,
        /// What is wrong with it.
        reason: String,
    },
    /// Two robots of one roster share an id.
    #[error("robot id {0} appears twice in the roster")]
    DuplicateId(u32),
    /// A target or output slice of the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Length required.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A non-finite joint target.
    #[error("robot index {robot}: joint target {joint} is {value}, targets must be finite")]
    NonFiniteTarget {
        /// Robot index in the roster.
        robot: usize,
        /// Actuator index.
        joint: usize,
        /// The rejected value.
        value: f64,
    },
    /// A robot index past the end of the roster.
    #[error("robot index {index} out of range: the world holds {len} robots")]
    RobotIndex {
        /// Index given.
        index: usize,
        /// Robots in the world.
        len: usize,
    },
    /// An invalid arena configuration value.
    #[error("arena config: {0}")]
    Config(String),
    /// The gecko template does not have the expected structure.
    #[error("gecko MJCF template: {0}")]
    Template(String),
    /// MuJoCo refused the generated model.
    #[error("MuJoCo could not compile the world: {0}")]
    Compile(String),
    /// Writing a file failed.
    #[error("writing {path}")]
    Io {
        /// File path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}
