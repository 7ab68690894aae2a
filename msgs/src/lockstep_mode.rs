//! Which form the lockstep between the physics node and the controllers
//! takes (msgs/README.md, "The protocol of one generation", step 4). A
//! launch setting, not part of the experiment: both give the same records.

/// The form of the lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LockstepMode {
    /// One `/lockstep/states` per control step to every controller
    /// process, one `/lockstep/commands` back from each (the default: 1 +
    /// M messages a step).
    #[default]
    Batched,
    /// Each slot over its own topics: `/robot_<k>/direction` and
    /// `/robot_<k>/joint_states` to the slot's node `controller_<k>`,
    /// `/robot_<k>/joint_commands` (stamped) back (3 messages per slot a
    /// step).
    PerRobot,
}

impl LockstepMode {
    /// The name on the command line and as a ROS parameter.
    pub fn name(self) -> &'static str {
        match self {
            Self::Batched => "batched",
            Self::PerRobot => "per-robot",
        }
    }
}

impl std::fmt::Display for LockstepMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for LockstepMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "batched" => Ok(Self::Batched),
            "per-robot" | "per_robot" => Ok(Self::PerRobot),
            other => Err(format!(
                "unknown lockstep `{other}`: expected `batched` or `per-robot`"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in [LockstepMode::Batched, LockstepMode::PerRobot] {
            assert_eq!(m.name().parse::<LockstepMode>(), Ok(m));
        }
        assert!("both".parse::<LockstepMode>().is_err());
    }
}
