//! The subcommands: each parses its flags and calls one library function.

pub mod compare;
pub mod draw;
pub mod generate;
pub mod inspect;
pub mod run;

/// Writes to standard output, and nothing once it is closed: with SIGPIPE ignored (as
/// `run` and `compare` have it), a run whose reader went away (`springnet run … | head -1`)
/// still draws its pictures and says how it ended on standard error. SIGPIPE killed it
/// at its first line, before any picture, though `summary.json` said the run was complete
/// (hostile trial 10, D2).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

/// [`say!`] for standard error, with a newline: a closed standard error
/// (`springnet run … 2>&1 | head -1`) loses the messages, not the results.
macro_rules! tell {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// [`say!`] with a newline.
macro_rules! sayln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

pub(crate) use {say, sayln, tell};
