//! The viewer's panels, egui-demo style: each owns its own state, reads the
//! [`Session`](super::session::Session) and returns the actions it wants
//! instead of changing it; `ViewerApp` lays them out and applies them.

pub mod mode_table;
pub mod parameters;
pub mod plots;
pub mod status_bar;
pub mod teaching;
pub mod top_bar;
