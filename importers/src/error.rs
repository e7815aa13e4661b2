//! The error every reader returns: which file, and what is wrong with it.

use std::path::PathBuf;

/// A file could not be read into a scene description.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file (or a buffer it names) could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file that failed.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file was read but its contents are wrong; `location` says where (a JSON path such as
    /// `objects[2].primitive.points`, or a line number).
    #[error("{path}: {location}: {message}")]
    Invalid {
        /// The file that is wrong.
        path: PathBuf,
        /// Where in the file.
        location: String,
        /// What is wrong.
        message: String,
    },
}
