//! Episodes on disk: one MCAP file per episode, written so that a crash loses at most the
//! last second, and read back by our tools and by third-party ones (Foxglove, rosbags,
//! `mcap-ros2-support`).
//!
//! - [`EpisodeWriter`] (writer.rs): the control loop's non-blocking `log`, a writer thread,
//!   `.mcap.partial` → `.mcap` at finish; errors reported through [`WriterStatus`].
//! - [`Topic`] (topics.rs): the episode's topics and ROS 2 schemas.
//! - [`EpisodeMetadata`] (metadata.rs): the `asa_episode` metadata record and `/episode/events`.
//! - [`recover`]: salvaging crashed files; [`inspect`]: reading back; [`index`]: list,
//!   label, delete under `--data DIR`; [`layout`]: where files go.
//! - [`randomize`]: permuted-block draws of task configs; [`bench`]: `asa bench record`.

pub mod bench;
mod error;
pub mod frames;
pub mod human;
pub mod index;
pub mod inspect;
pub mod layout;
pub mod metadata;
pub mod randomize;
pub mod recorded;
pub mod recover;
pub mod scan;
pub mod seek;
pub mod topics;
pub mod writer;

pub use error::{RecorderError, Result};
pub use index::{EpisodeList, EpisodeRow, delete, label, list};
pub use inspect::{EpisodeInfo, TopicStats, inspect, summarize};
pub use metadata::{EpisodeEvent, EpisodeMetadata, Outcome, ProtocolTimestamps};
pub use recover::{RecoveryReport, recover_all, recover_file};
pub use topics::Topic;
pub use writer::{
    EpisodeSink, EpisodeWriter, EpisodeWriterOptions, FinishedEpisode, PendingFinish, StatusHandle, WriterState,
    WriterStatus,
};

#[cfg(test)]
mod smoke {
    use std::collections::BTreeMap;
    use std::io::BufWriter;

    /// Smoke test: the mcap crate writes a chunked, compressed ros2-profile file to disk and
    /// reads every message back byte-identically, with its channel and both timestamps.
    #[test]
    fn mcap_round_trips_messages_byte_identically() {
        let dir = tempfile::tempdir().expect("tmp dir");
        let path = dir.path().join("smoke.mcap");

        // Distinct, incompressible-ish payloads of varied sizes (0 B up to 64 KiB).
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let payloads: Vec<Vec<u8>> =
            (0..200).map(|i| (0..(i * 331) % 65_536).map(|_| next() as u8).collect()).collect();

        {
            let file = std::fs::File::create(&path).expect("create");
            let mut w = mcap::WriteOptions::new()
                .profile("ros2")
                .chunk_size(Some(16 * 1024))
                .create(BufWriter::new(file))
                .expect("writer");
            let schema = w.add_schema("std_msgs/msg/ByteMultiArray", "ros2msg", b"uint8[] data").expect("schema");
            let a = w.add_channel(schema, "/a", "cdr", &BTreeMap::new()).expect("channel a");
            let b = w.add_channel(schema, "/b", "cdr", &BTreeMap::new()).expect("channel b");
            for (i, p) in payloads.iter().enumerate() {
                let header = mcap::records::MessageHeader {
                    channel_id: if i % 3 == 0 { b } else { a },
                    sequence: i as u32,
                    log_time: 1_000_000_000 + i as u64 * 33_333_333,
                    publish_time: 999_000_000 + i as u64 * 33_333_333,
                };
                w.write_to_known_channel(&header, p).expect("write");
            }
            w.finish().expect("finish");
        }

        let bytes = std::fs::read(&path).expect("read");
        let mut count = 0;
        for (i, m) in mcap::MessageStream::new(&bytes).expect("stream").enumerate() {
            let m = m.expect("message");
            assert_eq!(m.data.as_ref(), payloads[i].as_slice(), "message {i}");
            assert_eq!(m.channel.topic, if i % 3 == 0 { "/b" } else { "/a" });
            assert_eq!(m.sequence, i as u32);
            assert_eq!(m.log_time, 1_000_000_000 + i as u64 * 33_333_333);
            assert_eq!(m.publish_time, 999_000_000 + i as u64 * 33_333_333);
            count += 1;
        }
        assert_eq!(count, payloads.len());

        let summary = mcap::Summary::read(&bytes).expect("summary").expect("has a summary");
        assert_eq!(summary.stats.expect("stats").message_count, payloads.len() as u64);
        assert!(summary.chunk_indexes.len() > 1, "written in several chunks");
    }
}
