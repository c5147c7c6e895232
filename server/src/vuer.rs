//! The Vuer wire protocol (all three client generations in use: 0.0.32rc7, 0.0.60, 0.0.98+),
//! so that the official Vuer client and ours both drive ASA. See
//! `../shared/design/vuer-protocol.md`.

pub mod decode;
pub mod encode;
pub mod generation;

#[cfg(test)]
mod tests;
