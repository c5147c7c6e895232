//! The openpi websocket policy protocol, both ends.
//!
//! openpi's serving protocol is the de-facto way pi0/pi0.5-class VLAs are served: plain
//! websocket (default port 8000), binary msgpack frames with numpy arrays in
//! msgpack-numpy form, a metadata frame on connect, one reply per observation, errors as a
//! text frame followed by close code 1011, and `GET /healthz` on the same port.
//!
//! - [`OpenPiClient`] talks to any such server and fixes the protocol's known weakness: it
//!   tags each request with an id and never returns a reply that arrives after its request
//!   timed out (a stale chunk executed late is worse than none). It reconnects with
//!   exponential back-off and fails fast in between, so a control loop never blocks on a
//!   dead server.
//! - [`PolicyServer`] is a small reference server (for `asa policy serve`, tests and demos)
//!   that real openpi clients can talk to.
//! - [`numpy`] and [`message`] are the codec; [`Reply`] validates a reply before anything
//!   acts on it.

#![warn(missing_docs)]

pub mod client;
pub mod deploy;
pub mod error;
pub mod message;
pub mod numpy;
pub mod onnx;
pub mod reply;
pub mod server;

pub use client::{ClientOptions, ClientStats, OpenPiClient, healthz};
pub use error::PolicyError;
pub use message::{Field, Message};
pub use numpy::{CodecError, Dtype, NdArray, decode_array, encode_array};
pub use reply::{COGNITIVE_KEY, OBSERVATION_TIME_KEY, REQUEST_ID_KEY, Reply, ReplyError};
pub use server::{Handler, PolicyServer};

/// openpi's default serving port.
pub const DEFAULT_PORT: u16 = 8000;

/// The largest message either side accepts. A 224×224×3 image is 150 KB; this leaves room
/// for several full-resolution cameras while bounding what a broken peer can make us buffer.
pub const MAX_MESSAGE_BYTES: usize = 32 << 20;
