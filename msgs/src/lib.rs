//! The ROS 2 side of the data model: the `spatial_ee_msgs` interfaces of
//! `msgs/msg/*.msg` as serde types (field order = wire order, CDR), the
//! standard ROS types the ecosystem uses (so stock tools decode them
//! without our package), and every topic name and QoS in one place. What
//! the nodes need besides (the DDS context, endpoints, logging, signals)
//! is the `node_support` crate's.
//!
//! Conventions: robot topics are keyed by *arena slot* k (the robot's index
//! in the window's roster): `/robot_<k>/...`, node `controller_<k>`; the
//! individual in a slot changes between generations, the endpoints stay.

pub mod catalog;
pub mod definitions;
mod ecosystem;
mod lockstep_mode;
mod robots;
mod standard;
pub mod topics;
mod type_hash;

pub use ecosystem::*;
pub use lockstep_mode::LockstepMode;
pub use robots::Robots;
pub use standard::*;
pub use type_hash::type_hash;
