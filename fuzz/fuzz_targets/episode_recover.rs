//! libFuzzer target for the paths that read episodes after a crash: `recover_file`,
//! `inspect` and `summarize`. Whatever a disk holds must give a clear error or a recovered
//! file of original messages — never a panic, an abort or unbounded memory.
//!
//! Raw bytes rarely get past the MCAP magic, so most inputs are read as damage done to a real
//! episode instead (written once by the recorder itself): the first byte picks the mode, the
//! next four where the file is cut, then pairs of (position, bit) to flip, and the rest is a
//! torn tail appended after the cut.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use asa_recorder::{EpisodeMetadata, EpisodeWriter, EpisodeWriterOptions, Outcome, Topic, inspect, recover_file};
use asa_robot::msg;

struct Reference {
    bytes: Vec<u8>,
    /// The original messages' payloads: whatever is recovered must be among them.
    payloads: Vec<Vec<u8>>,
    work: PathBuf,
}

fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        let work = std::env::temp_dir().join(format!("asa-fuzz-recover-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&work);
        std::fs::create_dir_all(&work).expect("fuzz work dir");
        let mut meta = EpisodeMetadata::new("croissant_search", "left");
        meta.seed = 7;
        let opts = EpisodeWriterOptions { chunk_size: 2048, sync_on_finish: false, urdf: None, ..Default::default() };
        let w = EpisodeWriter::create(&work, &meta, &opts).expect("writer");
        let mut payloads = Vec::new();
        for i in 0..12u64 {
            let t = 1_700_000_000_000_000_000 + i * 33_333_333;
            let header = msg::Header { stamp: msg::Time::from_nanos(t), frame_id: "base_link".into() };
            let js = msg::JointState {
                header: header.clone(),
                name: vec!["j1".into()],
                position: vec![i as f64],
                velocity: vec![0.0],
                effort: vec![],
            };
            let img = msg::CompressedImage { header, format: "jpeg".into(), data: vec![i as u8; 200] };
            w.log_msg(Topic::JointStates, t, t, &js).expect("log");
            w.log_msg(Topic::HeadCamera, t, t, &img).expect("log");
        }
        meta.outcome = Some(Outcome::Success);
        let done = w.finish(meta).expect("finish");
        let path = done.path.expect("file");
        let bytes = std::fs::read(&path).expect("read back");
        let stream = mcap::MessageStream::new(&bytes).expect("a valid reference");
        for m in stream {
            payloads.push(m.expect("message").data.into_owned());
        }
        Reference { bytes, payloads, work }
    })
}

fn damaged(r: &Reference, data: &[u8]) -> Vec<u8> {
    let Some((&mode, rest)) = data.split_first() else { return Vec::new() };
    if mode & 1 == 1 {
        return rest.to_vec();
    }
    let (cut, rest) = match rest.split_first_chunk::<4>() {
        Some((c, rest)) => (u32::from_le_bytes(*c) as usize % (r.bytes.len() + 1), rest),
        None => (r.bytes.len(), rest),
    };
    let mut out = r.bytes[..cut].to_vec();
    let flips = usize::from(mode >> 1) % 8;
    let mut rest = rest;
    for _ in 0..flips {
        let Some((f, tail)) = rest.split_first_chunk::<3>() else { break };
        rest = tail;
        if !out.is_empty() {
            let at = usize::from(u16::from_le_bytes([f[0], f[1]])) * out.len() / 65536;
            out[at] ^= 1 << (f[2] % 8);
        }
    }
    out.extend_from_slice(rest);
    out
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let r = reference();
    let bytes = damaged(r, data);
    let dir = r.work.join("case");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("case dir");
    let src = dir.join("episode.mcap.partial");
    std::fs::write(&src, &bytes).expect("write case");
    let _ = inspect(&src).map(|i| i.to_string());
    let _ = asa_recorder::summarize(&src);
    if let Ok(report) = recover_file(&src) {
        if let Some(out) = report.output {
            // A recovered file is complete and holds only messages the recorder wrote.
            let info = inspect(&out).expect("a recovered file inspects");
            assert!(info.messages <= r.payloads.len() as u64 + 2);
            let out_bytes = std::fs::read(&out).expect("read recovered");
            for m in mcap::MessageStream::new(&out_bytes).expect("a recovered file reads") {
                let m = m.expect("a recovered message reads");
                if m.channel.topic != "/episode/events" {
                    assert!(r.payloads.iter().any(|p| *p == *m.data), "a recovered message is not an original");
                }
            }
        }
    }
});
