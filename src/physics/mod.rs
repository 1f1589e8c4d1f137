//! The physics: one spring's kernels and their assembly over a network; contact with
//! obstacles.

pub mod assembly;
pub mod contact;
pub mod gather;
pub mod renumber;
pub mod spring;

pub use spring::HessianMode;
