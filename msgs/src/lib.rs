//! The ROS 2 side of the data model: the `spatial_ee_msgs` interfaces of
//! `msgs/msg/*.msg` as serde types (field order = wire order, CDR), the
//! standard ROS types the ecosystem uses (so stock tools decode them
//! without our package), every topic name and QoS in one place, and the
//! DDS context setup (`ROS_DOMAIN_ID`, localhost-only discovery).
//!
//! Conventions: robot topics are keyed by *arena slot* k (the robot's index
//! in the window's roster): `/robot_<k>/...`, node `controller_<k>`; the
//! individual in a slot changes between generations, the endpoints stay.

pub mod catalog;
mod context;
pub mod definitions;
mod ecosystem;
mod lockstep_mode;
mod logging;
pub mod node;
mod orphan;
mod rate_limit;
mod robots;
mod standard;
pub mod topics;
mod type_hash;

pub use context::{ContextError, DdsSettings, make_context};
pub use ecosystem::*;
pub use lockstep_mode::LockstepMode;
pub use logging::{BENCH_NODE_FILTER, DEFAULT_FILTER, init_logging};
pub use orphan::exit_when_orphaned;
pub use rate_limit::RateLimit;
pub use robots::Robots;
pub use standard::*;
pub use type_hash::type_hash;
