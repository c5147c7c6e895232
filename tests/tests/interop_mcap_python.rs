//! Interop: an MCAP file written by Rust is read by the reference Python `mcap` reader, with
//! every message, topic, schema and timestamp intact.

use std::collections::BTreeMap;
use std::io::BufWriter;

const READER: &str = r#"
import hashlib, json, sys
from mcap.reader import make_reader
out = []
with open(sys.argv[1], "rb") as f:
    r = make_reader(f)
    profile = r.get_header().profile
    for schema, channel, message in r.iter_messages(log_time_order=False):
        out.append([channel.topic, schema.name, schema.encoding, channel.message_encoding,
                    message.sequence, message.log_time, message.publish_time,
                    hashlib.sha256(message.data).hexdigest()])
print(json.dumps({"profile": profile, "messages": out}))
"#;

#[test]
fn python_mcap_reads_what_rust_wrote() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("interop.mcap");
    let mut expected = Vec::new();
    {
        let file = std::fs::File::create(&path).expect("create");
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .chunk_size(Some(4096))
            .create(BufWriter::new(file))
            .expect("writer");
        let schema = w.add_schema("std_msgs/msg/String", "ros2msg", b"string data").expect("schema");
        let ch = w.add_channel(schema, "/episode/events", "cdr", &BTreeMap::new()).expect("channel");
        for i in 0..50u32 {
            let data: Vec<u8> = format!("event {i} ").repeat(i as usize + 1).into_bytes();
            let header = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: i,
                log_time: 10 + u64::from(i) * 1000,
                publish_time: 5 + u64::from(i) * 1000,
            };
            w.write_to_known_channel(&header, &data).expect("write");
            expected.push((i, header.log_time, header.publish_time, sha256_hex(&data)));
        }
        w.finish().expect("finish");
    }

    let out = asa_tests::interop_python().arg("-c").arg(READER).arg(&path).output().expect("run python");
    assert!(out.status.success(), "python failed: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["profile"], "ros2");
    let messages = v["messages"].as_array().expect("messages");
    assert_eq!(messages.len(), expected.len());
    for (m, (seq, log, publish, sha)) in messages.iter().zip(&expected) {
        assert_eq!(m[0], "/episode/events");
        assert_eq!(m[1], "std_msgs/msg/String");
        assert_eq!(m[2], "ros2msg");
        assert_eq!(m[3], "cdr");
        assert_eq!(m[4], *seq);
        assert_eq!(m[5], *log);
        assert_eq!(m[6], *publish);
        assert_eq!(m[7], sha.as_str());
    }
}

fn sha256_hex(data: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(data).iter().map(|b| format!("{b:02x}")).collect()
}
