//! Bags of the running ecosystem: the `bag_recorder` node's recorder
//! ([`record`]), and what `spatial-ee` does with a bag: republish it over
//! DDS ([`replay`]), draw the per-generation arena pictures from it
//! ([`render`]) and read what a video of a window needs ([`windows`]). The bag format itself is the transport-free `bag` crate;
//! [`types`] maps ROS type names to the message types.

pub mod record;
pub mod render;
pub mod replay;
pub mod types;
pub mod windows;

mod cli;
pub use cli::main;
