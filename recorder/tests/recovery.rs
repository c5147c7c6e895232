//! Crash recovery: partial files left by a dropped writer, files cut at random points, and
//! damaged or garbage files (seeded random truncations, bit flips and garbage — a fuzz of
//! the recovery and inspect paths without cargo-fuzz). Nothing may panic; what is recovered
//! must be exactly the messages before the cut.

mod common;

use std::path::Path;

use asa_recorder::{EpisodeWriter, RecorderError, inspect, layout, recover_all, recover_file};
use asa_robot::rng::SplitMix64 as Rng;
use common::*;

#[test]
fn a_dropped_writer_leaves_a_partial_that_startup_recovery_completes() {
    let dir = tempfile::tempdir().unwrap();
    let w = EpisodeWriter::create(dir.path(), &meta(), &small_opts()).unwrap();
    let partial = w.path().unwrap().to_path_buf();
    let n = log_ticks(&w, 1_700_000_000_000_000_000, 40);
    drop(w); // crash-like: no finish, no footer
    let reports = recover_all(dir.path());
    assert_eq!(reports.len(), 1);
    let r = reports.into_iter().next().unwrap().unwrap();
    assert_eq!(r.messages, n);
    let out = r.output.clone().unwrap();
    assert_eq!(out, layout::finished_path(&partial));
    assert!(!partial.exists(), "source moved away");
    assert!(r.source_moved_to.as_ref().unwrap().starts_with(dir.path().join("trash/recovered")));
    let info = inspect(&out).unwrap();
    assert_eq!(info.messages, n);
    let m = info.metadata.unwrap();
    assert!(!m.complete, "recovered episodes are marked incomplete");
    assert!(m.timestamps.view_granted_ns.is_some() && m.timestamps.marks_ns.len() == 1, "{:?}", m.timestamps);
    assert_eq!(m.recovery.as_ref().unwrap().messages, n);
    assert_eq!(info.attachments, vec!["robot_description".to_string()]);
    // The recovered file has a valid summary.
    let bytes = std::fs::read(&out).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.stats.unwrap().message_count, n);
    assert!(!summary.chunk_indexes.is_empty());
    // Nothing left to recover.
    assert!(recover_all(dir.path()).is_empty());
    println!("{r}");
}

/// A finished reference episode, its messages, and its bytes.
fn reference(dir: &Path) -> (Vec<Seen>, Vec<u8>) {
    let (path, _) = record_episode(dir, 30);
    let msgs = read_messages(&path);
    (msgs, std::fs::read(&path).unwrap())
}

#[test]
fn truncation_at_random_points_recovers_exactly_the_messages_before_the_cut() {
    let dir = tempfile::tempdir().unwrap();
    let (all, bytes) = reference(dir.path());
    let mut rng = Rng::new(0xDEADBEEF);
    let work = dir.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    let mut max_recovered = 0;
    for case in 0..150 {
        let cut = if case < 10 {
            [0, 1, 7, 8, 9, 20, bytes.len() - 1, bytes.len() - 8, bytes.len() - 9, 100][case]
        } else {
            rng.below(bytes.len() as u64) as usize
        };
        let src = work.join(format!("c{case}.mcap.partial"));
        std::fs::write(&src, &bytes[..cut]).unwrap();
        match recover_file(&src) {
            Ok(r) => {
                let out = r.output.unwrap();
                let got = read_messages(&out);
                assert_eq!(got.len() as u64, r.messages);
                assert!(got.len() <= all.len());
                assert_eq!(&got[..], &all[..got.len()], "cut {cut}: not a prefix");
                // Completed chunks before the cut are all recovered: each 4 KiB chunk ends
                // within ~one chunk of the cut, so we must get messages up to near it.
                let info = inspect(&out).unwrap();
                assert!(info.complete || info.metadata.as_ref().is_some_and(|m| !m.complete));
                max_recovered = max_recovered.max(got.len());
                let _ = std::fs::remove_file(out);
                let _ = std::fs::remove_file(r.source_moved_to.unwrap());
            }
            Err(e) => {
                assert!(matches!(e, RecorderError::NotMcap { .. }), "cut {cut}: {e}");
                assert!(cut < 200, "cut {cut} of {} failed: {e}", bytes.len());
                assert!(src.exists(), "a failed recovery leaves the source alone");
            }
        }
    }
    assert_eq!(max_recovered, all.len(), "a cut in the summary keeps every message");
}

#[test]
fn the_loss_is_bounded_by_the_open_chunk() {
    // Every message of every chunk that ends before the cut must come back: a crash loses at
    // most the chunk being written (≤ flush_interval of data).
    let dir = tempfile::tempdir().unwrap();
    let (all, bytes) = reference(dir.path());
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunks: Vec<(u64, usize)> = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            let n = if c.message_index_offsets.is_empty() {
                0 // the first chunk holds only schemas and channels
            } else {
                summary.read_message_indexes(&bytes, c).unwrap().values().map(|v| v.len()).sum()
            };
            (c.chunk_start_offset + c.chunk_length, n)
        })
        .collect();
    assert!(chunks.len() > 5);
    let mut rng = Rng::new(7);
    for case in 0..60 {
        let cut = 100 + rng.below(bytes.len() as u64 - 100) as usize;
        let src = dir.path().join(format!("b{case}.mcap.partial"));
        std::fs::write(&src, &bytes[..cut]).unwrap();
        let r = recover_file(&src).unwrap();
        let must: usize = chunks.iter().filter(|(end, _)| *end as usize <= cut).map(|(_, n)| n).sum();
        assert!(r.messages as usize >= must, "cut {cut}: {} recovered, {must} in complete chunks", r.messages);
        assert!(r.messages as usize <= all.len());
    }
}

#[test]
fn garbage_empty_and_bit_flipped_files_give_errors_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let (all, bytes) = reference(dir.path());
    let work = dir.path().join("fuzz");
    std::fs::create_dir_all(&work).unwrap();

    let empty = work.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let e = inspect(&empty).unwrap_err().to_string();
    assert!(e.contains("empty"), "{e}");
    assert!(matches!(recover_file(&empty), Err(RecorderError::NotMcap { .. })));
    assert!(matches!(inspect(&work.join("missing.mcap")), Err(RecorderError::Io { .. })));

    let mut rng = Rng::new(0x5EED);
    for case in 0..200 {
        let data: Vec<u8> = match case % 4 {
            // pure garbage
            0 => (0..rng.below(5000)).map(|_| rng.next_u64() as u8).collect(),
            // valid magic, then garbage
            1 => {
                let mut v = bytes[..8].to_vec();
                v.extend((0..rng.below(5000)).map(|_| rng.next_u64() as u8));
                v
            }
            // bit flips
            2 => {
                let mut v = bytes.clone();
                for _ in 0..1 + rng.below(8) {
                    let i = rng.below(v.len() as u64) as usize;
                    v[i] ^= 1 << rng.below(8);
                }
                v
            }
            // truncation plus a garbage tail (a torn write)
            _ => {
                let mut v = bytes[..rng.below(bytes.len() as u64) as usize].to_vec();
                v.extend((0..rng.below(300)).map(|_| rng.next_u64() as u8));
                v
            }
        };
        let src = work.join(format!("f{case}.mcap.partial"));
        std::fs::write(&src, &data).unwrap();
        let _ = inspect(&src).map(|i| i.to_string());
        let _ = asa_recorder::summarize(&src);
        match recover_file(&src) {
            Ok(r) => {
                let out = r.output.unwrap();
                let got = read_messages(&out);
                assert!(got.len() <= all.len(), "case {case}");
                assert!(got.iter().all(|m| all.contains(m)), "case {case}: a recovered message is not an original one");
                inspect(&out).unwrap();
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(!msg.is_empty());
            }
        }
    }
}
