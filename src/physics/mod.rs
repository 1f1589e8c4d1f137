//! The physics: one spring's kernels and their assembly over a network, and the spring
//! parameters that change in time (actuators, breaking springs); contact with obstacles.

pub mod actuators;
pub mod assembly;
pub mod contact;
pub mod fracture;
pub mod gather;
pub mod loads;
pub mod renumber;
pub mod schedule;
pub mod spring;

pub use spring::HessianMode;
