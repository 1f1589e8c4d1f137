//! The subcommands: each parses its flags and calls one library function.

pub mod compare;
pub mod draw;
pub mod generate;
pub mod inspect;
pub mod run;
