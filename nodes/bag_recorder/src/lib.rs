//! Bags of the running ecosystem: the `bag_recorder` node's recorder
//! ([`record`]), and what `spatial-ee` does with a bag: republish it over
//! DDS ([`replay`]) and draw the per-generation arena pictures from it
//! ([`render`]). The bag format itself is the transport-free `bag` crate;
//! [`types`] maps ROS type names to the message types.

pub mod record;
pub mod render;
pub mod replay;
pub mod types;
