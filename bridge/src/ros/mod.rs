//! ROS 2 services and topics over Zenoh, as rmw_zenoh maps them.

pub mod messages;
pub mod node;
pub mod types;
