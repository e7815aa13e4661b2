//! The pieces of the `reyes` command line behind `main.rs`'s clap definition, one module per
//! concern: the flags the subcommands share and the parsers of their values (`args`), and one
//! module per subcommand (`render`, `info`, `convert`, `turntable`, and `submit` with
//! `submit_plan`, `submit_script` and `submit_report`). Only the binary declares this module;
//! the renderer library knows nothing of it.

pub mod args;
pub mod convert;
pub mod frames;
pub mod info;
pub mod merge;
pub mod overrides;
pub mod render;
pub mod sequence;
pub mod submit;
pub mod submit_convert;
pub mod submit_plan;
pub mod submit_report;
pub mod submit_script;
pub mod submit_tiles;
pub mod turntable;
pub mod video;

use std::process::ExitCode;

/// Why a command failed, which decides its exit status, so scripts can tell a mistyped command
/// line from an input that cannot be rendered. The message is printed as `error: MESSAGE`.
#[derive(Debug)]
pub enum Failure {
    /// The command line asks for something refused before rendering (a flag value out of
    /// range, flags that do not go together): exit status 2, as clap's own usage errors.
    Usage(String),
    /// Reading the input, rendering or writing the output failed: exit status 1.
    Failed(String),
}

/// A plain message is a failure of the work itself (reading, rendering, writing), which is
/// what the readers' and the renderer's errors are; usage errors are marked where they arise.
impl From<String> for Failure {
    fn from(message: String) -> Failure {
        Failure::Failed(message)
    }
}

impl Failure {
    /// The message to print.
    pub fn message(&self) -> &str {
        match self {
            Failure::Usage(m) | Failure::Failed(m) => m,
        }
    }

    /// The exit status: 2 for usage errors, 1 for failed work.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            Failure::Usage(_) => ExitCode::from(2),
            Failure::Failed(_) => ExitCode::FAILURE,
        }
    }
}
