//! The one error type of the client and the server, so callers match on what happened
//! (timeout, back-off, server-side failure) rather than on which layer noticed it.

use crate::numpy::CodecError;
use crate::reply::ReplyError;

/// Why a policy call (or serving) failed.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// No connection could be made: TCP refused or timed out, the websocket handshake
    /// failed, or `/healthz` did not answer 200.
    #[error("cannot connect to the policy server: {0}")]
    Connect(String),
    /// No reply within the reply timeout. The connection is kept; the late reply, when it
    /// comes, is discarded.
    #[error("no policy reply within {waited_ms} ms")]
    Timeout {
        /// How long the call waited.
        waited_ms: u64,
    },
    /// The server reported an error (openpi sends the traceback as a text frame and closes
    /// with 1011). The connection is dropped.
    #[error("policy server error: {0}")]
    Server(String),
    /// The connection closed or broke mid-call. The next call reconnects (after back-off).
    #[error("policy connection closed: {0}")]
    Closed(String),
    /// A reconnect was attempted too recently; failing fast instead of blocking the control
    /// loop on another connect.
    #[error("policy server unreachable; next reconnect attempt in {retry_in_ms} ms")]
    BackingOff {
        /// Time until the next attempt is allowed.
        retry_in_ms: u64,
    },
    /// A frame that is not a valid protocol message.
    #[error(transparent)]
    Codec(#[from] CodecError),
    /// A reply that is a valid message but unusable (wrong action width, NaN, ...).
    #[error(transparent)]
    Reply(#[from] ReplyError),
    /// A URL this client cannot use (not `ws://host[:port][/path]`).
    #[error("invalid policy URL: {0}")]
    Url(String),
    /// A socket-level failure not covered above (e.g. binding the server's port).
    #[error("policy socket error: {0}")]
    Io(#[from] std::io::Error),
}
