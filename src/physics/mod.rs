//! The physics: one spring's kernels and their assembly over a network.

pub mod assembly;
pub mod gather;
pub mod loads;
pub mod spring;

pub use spring::HessianMode;
