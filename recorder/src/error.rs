//! The one error type of the crate. Every variant names the file (and topic, where there is
//! one) so an operator or experimenter reading it knows what to look at.

use std::path::PathBuf;

/// Why a recorder operation failed.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// Reading, writing, renaming or creating a file or folder failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is empty, is not MCAP, or is damaged before its first usable record.
    #[error("{path}: not a readable MCAP file: {reason}")]
    NotMcap { path: PathBuf, reason: String },
    /// The mcap crate refused an operation (e.g. while writing the recovered copy).
    #[error("{path}: MCAP: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    /// The episode could not be written completely (disk full, I/O error); what was flushed
    /// stays in the `.mcap.partial` file for `recover`.
    #[error("episode {path} is incomplete: {reason}")]
    Incomplete { path: PathBuf, reason: String },
    /// A message could not be CDR-encoded.
    #[error("encoding a message for {topic}: {source}")]
    Encode {
        topic: &'static str,
        #[source]
        source: asa_robot::msg::MsgError,
    },
    /// The `asa_episode` metadata record is missing or unparsable.
    #[error("{path}: episode metadata: {reason}")]
    Metadata { path: PathBuf, reason: String },
    /// The argument names nothing the operation can work on.
    #[error("{path}: {reason}")]
    BadInput { path: PathBuf, reason: String },
    /// The writer thread ended without answering (it panicked, which is a bug).
    #[error("episode writer thread for {path} ended unexpectedly")]
    WriterGone { path: PathBuf },
    /// The Python peer of the benchmark could not be run or gave unreadable output.
    #[error("benchmark: {0}")]
    Bench(String),
}

impl RecorderError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
    pub(crate) fn mcap(path: impl Into<PathBuf>, source: mcap::McapError) -> Self {
        Self::Mcap { path: path.into(), source }
    }
}

/// The crate's result type.
pub type Result<T, E = RecorderError> = std::result::Result<T, E>;
