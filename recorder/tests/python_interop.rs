//! Acceptance: an episode we record (and one we recover) opens in the third-party Python
//! reader — `mcap` with the `mcap-ros2-support` CDR decoder — with every topic decoded, the
//! metadata record and the URDF attachment. Fails (does not skip) without the venv.

mod common;

use std::process::Command;

use asa_recorder::{EpisodeWriter, recover_file};
use common::*;

const READER: &str = r#"
import json, sys
from mcap.reader import make_reader
try:
    from mcap_ros2.decoder import DecoderFactory
except ImportError:
    sys.exit("mcap-ros2-support is not installed in the venv (pip install mcap-ros2-support)")
out = {"topics": {}, "metadata": [], "attachments": [], "first": {}}
with open(sys.argv[1], "rb") as f:
    r = make_reader(f, decoder_factories=[DecoderFactory()])
    out["profile"] = r.get_header().profile
    for schema, channel, message, ros in r.iter_decoded_messages(log_time_order=False):
        t = channel.topic
        out["topics"][t] = out["topics"].get(t, 0) + 1
        if t not in out["first"]:
            d = {"schema": schema.name, "log_time": message.log_time, "publish_time": message.publish_time}
            if hasattr(ros, "header"):
                d["stamp_ns"] = ros.header.stamp.sec * 10**9 + ros.header.stamp.nanosec
            if t == "/joint_states":
                d["name"] = list(ros.name)
            if t.endswith("/compressed"):
                d["format"] = ros.format
                d["len"] = len(ros.data)
            if t == "/episode/events":
                d["data"] = ros.data
            out["first"][t] = d
    f.seek(0)
    r = make_reader(f)
    for m in r.iter_metadata():
        out["metadata"].append({"name": m.name, "task": m.metadata.get("task"), "json": m.metadata.get("json")})
    for a in r.iter_attachments():
        out["attachments"].append({"name": a.name, "media_type": a.media_type, "len": len(a.data)})
print(json.dumps(out))
"#;

fn read_with_python(path: &std::path::Path) -> serde_json::Value {
    let out = Command::new(python()).arg("-c").arg(READER).arg(path).output().expect("run python");
    assert!(
        out.status.success(),
        "python reader failed on {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("json")
}

#[test]
fn python_mcap_ros2_reads_a_recorded_episode() {
    let dir = tempfile::tempdir().unwrap();
    let (path, n) = record_episode(dir.path(), 20);
    let v = read_with_python(&path);
    assert_eq!(v["profile"], "ros2");
    let topics = v["topics"].as_object().unwrap();
    assert_eq!(topics.len(), asa_recorder::Topic::ALL.len(), "{topics:?}");
    assert_eq!(topics.values().map(|c| c.as_u64().unwrap()).sum::<u64>(), n);
    let js = &v["first"]["/joint_states"];
    assert_eq!(js["schema"], "sensor_msgs/msg/JointState");
    assert_eq!(js["name"], serde_json::json!(["j1", "j2"]));
    assert_eq!(js["publish_time"], js["stamp_ns"], "publish time = capture time (header stamp)");
    let img = &v["first"]["/head_camera/image/compressed"];
    assert_eq!((img["format"].as_str(), img["len"].as_u64()), (Some("jpeg"), Some(300)));
    assert!(v["first"]["/episode/events"]["data"].as_str().unwrap().contains("view_granted"));
    assert_eq!(v["first"]["/operator/buttons"]["schema"], "sensor_msgs/msg/Joy");
    let meta = v["metadata"].as_array().unwrap();
    assert_eq!(meta.len(), 2, "start and final records");
    let last: asa_recorder::EpisodeMetadata = serde_json::from_str(meta[1]["json"].as_str().unwrap()).unwrap();
    assert!(last.complete);
    assert_eq!(meta[1]["task"], "croissant_search");
    let att = &v["attachments"][0];
    assert_eq!(att["name"], "robot_description");
    assert!(att["len"].as_u64().unwrap() > 1000);
}

#[test]
fn python_mcap_ros2_reads_a_recovered_episode() {
    let dir = tempfile::tempdir().unwrap();
    let w = EpisodeWriter::create(dir.path(), &meta(), &small_opts()).unwrap();
    let n = log_ticks(&w, 1_700_000_000_000_000_000, 20);
    let partial = w.path().unwrap().to_path_buf();
    drop(w);
    // Also cut the partial mid-way, as a kill during a write would.
    let bytes = std::fs::read(&partial).unwrap();
    std::fs::write(&partial, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let r = recover_file(&partial).unwrap();
    assert!(r.messages > 0 && r.messages < n);
    let v = read_with_python(r.output.as_ref().unwrap());
    let total: u64 = v["topics"].as_object().unwrap().values().map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(total, r.messages);
}
