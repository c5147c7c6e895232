//! libFuzzer target for the Vuer decoder: any bytes a websocket can carry must give an event
//! or a `DecodeError`, never a panic, an abort or unbounded memory.
//!
//! The decoder is compiled in by path (it needs only `thiserror`, and `rmpv` for its test
//! reference), so a sanitizer build does not have to build the whole server with its MuJoCo
//! and wgpu. The inline module with a path keeps `decode/*.rs` where `decode.rs` expects them.
#![no_main]

#[path = "../../server/src/vuer"]
#[allow(dead_code)]
mod vuer {
    pub mod decode;
}
use vuer::decode;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(d) = decode::decode(data) {
        // Whatever decodes is finite: the teleop mapping relies on it.
        if let decode::ClientEvent::Head { matrix } = d.event {
            assert!(matrix.iter().all(|x| x.is_finite()));
        }
    }
});
