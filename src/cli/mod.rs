//! The pieces of the `reyes` command line behind `main.rs`'s clap definition, one module per
//! concern: the flags the subcommands share and the parsers of their values (`args`), and one
//! module per subcommand (`render`, `info`, `convert`). Only the binary declares this module;
//! the renderer library knows nothing of it.

pub mod args;
pub mod convert;
pub mod info;
pub mod render;
