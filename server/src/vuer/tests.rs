//! Messages shaped as each client generation sends them, and hostile input.

use rmpv::Value;

use super::decode::{ClientEvent, DecodeError, MAX_MESSAGE_BYTES, decode};
use super::encode;
use super::generation::Generation;

fn pack(v: &Value) -> Vec<u8> {
    let mut out = Vec::new();
    rmpv::encode::write_value(&mut out, v).expect("pack");
    out
}

fn map(entries: Vec<(&str, Value)>) -> Value {
    Value::Map(entries.into_iter().map(|(k, v)| (Value::from(k), v)).collect())
}

/// msgpackr's encoding of JavaScript `undefined`.
fn undefined() -> Value {
    Value::Ext(0, vec![0])
}

/// A column-major pose translated to (x, y, z), as float64 — with the integral entries as
/// ints, the way msgpackr writes them.
fn pose(x: f64, y: f64, z: f64) -> Value {
    let m = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, x, y, z, 1.0];
    Value::Array(m.iter().map(|&v| if v.fract() == 0.0 { Value::from(v as i64) } else { Value::F64(v) }).collect())
}

#[test]
fn init_of_old_and_new_clients() {
    let old = decode(&pack(&map(vec![("etype", Value::from("INIT"))]))).expect("old");
    assert_eq!(old.event, ClientEvent::Init { client: None, version: None });
    let new = decode(&pack(&map(vec![
        ("etype", Value::from("INIT")),
        ("value", map(vec![("client", Value::from("browser")), ("pkgVersion", Value::from("0.0.98"))])),
    ])))
    .expect("new");
    assert_eq!(new.event, ClientEvent::Init { client: Some("browser".into()), version: Some("0.0.98".into()) });
}

#[test]
fn controller_move_of_0_0_98_with_seconds_and_undefined_sides() {
    let state = map(vec![
        ("trigger", Value::Boolean(true)),
        ("triggerValue", Value::F64(0.75)),
        ("squeeze", Value::Boolean(true)),
        ("squeezeValue", Value::from(1)),
        ("thumbstickValue", Value::Array(vec![Value::F64(0.25), Value::from(-1)])),
        ("aButton", Value::Boolean(true)),
        ("touchpad", Value::from("touched")),
    ]);
    let msg = map(vec![
        ("ts", Value::F64(1_700_000_000.5)),
        ("etype", Value::from("CONTROLLER_MOVE")),
        ("key", Value::from("whatever-the-server-named-it")),
        (
            "value",
            map(vec![
                ("left", undefined()),
                ("leftState", map(vec![])),
                ("right", pose(0.2, 1.1, -0.3)),
                ("rightState", state),
            ]),
        ),
    ]);
    let d = decode(&pack(&msg)).expect("decode");
    assert_eq!(d.client_ts_s, Some(1_700_000_000.5));
    let ClientEvent::Controllers { left, right } = d.event else { panic!("{:?}", d.event) };
    assert!(left.is_none(), "undefined pose and empty state = no update");
    let right = right.expect("right");
    let m = right.pose.expect("pose");
    assert_eq!((m[12], m[13], m[14]), (0.2, 1.1, -0.3));
    assert_eq!(right.state.trigger, 0.75);
    assert_eq!(right.state.squeeze, 1.0);
    assert_eq!(right.state.thumbstick, [0.25, -1.0]);
    assert!(right.state.a && !right.state.b && !right.state.thumbstick_pressed);
}

#[test]
fn controller_move_of_0_0_60_with_milliseconds_and_booleans_only() {
    let msg = map(vec![
        ("ts", Value::F64(1_700_000_000_500.0)),
        ("etype", Value::from("CONTROLLER_MOVE")),
        (
            "value",
            map(vec![("left", pose(-0.2, 1.0, -0.3)), ("leftState", map(vec![("squeeze", Value::Boolean(true))]))]),
        ),
    ]);
    let d = decode(&pack(&msg)).expect("decode");
    assert_eq!(d.client_ts_s, Some(1_700_000_000.5), "ms normalised to s");
    let ClientEvent::Controllers { left: Some(l), right: None } = d.event else { panic!("{:?}", d.event) };
    assert_eq!(l.state.squeeze, 1.0, "a pressed boolean without a value counts as fully pressed");
}

#[test]
fn head_from_head_move_and_from_camera_move_with_odd_fields() {
    let head = decode(&pack(&map(vec![
        ("etype", Value::from("HEAD_MOVE")),
        ("ts", Value::F64(1_700_000_000_000.0)),
        ("value", map(vec![("matrix", pose(0.0, 1.6, 0.0))])),
    ])))
    .expect("head");
    assert!(matches!(head.event, ClientEvent::Head { matrix } if matrix[13] == 1.6));
    let camera = decode(&pack(&map(vec![
        ("etype", Value::from("CAMERA_MOVE")),
        ("key", Value::from("defaultCamera")),
        (
            "value",
            map(vec![
                (
                    "camera",
                    map(vec![
                        ("matrix", pose(0.1, 1.5, 0.2)),
                        (
                            "rotation",
                            Value::Array(vec![Value::from(0), Value::from(0), Value::from(0), Value::from("XYZ")]),
                        ),
                    ]),
                ),
                ("world", map(vec![("anything", Value::Nil)])),
            ]),
        ),
    ])))
    .expect("camera");
    assert!(matches!(camera.event, ClientEvent::Head { matrix } if matrix[12] == 0.1));
}

#[test]
fn hands_with_one_side_untracked() {
    let joints: Vec<Value> = (0..25)
        .flat_map(|j| match pose(0.0, 1.0 + j as f64 * 0.01, -0.3) {
            Value::Array(a) => a,
            _ => unreachable!(),
        })
        .collect();
    let msg = map(vec![
        ("etype", Value::from("HAND_MOVE")),
        (
            "value",
            map(vec![
                ("left", undefined()),
                ("leftState", map(vec![])),
                ("right", Value::Array(joints)),
                ("rightState", map(vec![("pinchValue", Value::F64(0.02))])),
            ]),
        ),
    ]);
    let ClientEvent::Hands { left, right } = decode(&pack(&msg)).expect("decode").event else { panic!() };
    assert!(left.is_none());
    let r = right.expect("right");
    assert_eq!(r.pinch, Some(0.02));
    assert!((r.joints[24][13] - 1.24).abs() < 1e-12);
}

/// OpenTeleVision's 0.0.32rc7 client: wrist matrix plus 25 landmark positions per hand.
#[test]
fn hands_of_the_0_0_32_client() {
    let landmarks: Vec<Value> = (0..25)
        .map(|j| Value::Array(vec![Value::F64(0.1), Value::F64(1.0 + j as f64 * 0.01), Value::F64(-0.3)]))
        .collect();
    let msg = map(vec![
        ("etype", Value::from("HAND_MOVE")),
        (
            "value",
            map(vec![
                ("leftHand", pose(0.1, 1.0, -0.3)),
                ("leftLandmarks", Value::Array(landmarks.clone())),
                ("leftState", map(vec![("pinching", Value::Boolean(false))])),
            ]),
        ),
    ]);
    let ClientEvent::Hands { left, right } = decode(&pack(&msg)).expect("decode").event else { panic!() };
    assert!(right.is_none());
    let l = left.expect("left");
    assert_eq!(l.joints[0][13], 1.0, "the wrist pose");
    assert!((l.joints[24][13] - 1.24).abs() < 1e-12 && l.joints[24][12] == 0.1, "landmarks as positions");
    assert!((l.pinch.expect("pinch") - 0.05).abs() < 1e-12, "thumb tip (4) to index tip (9)");
    // Bad landmarks are a counted drop like any malformed pose.
    let short = map(vec![
        ("etype", Value::from("HAND_MOVE")),
        (
            "value",
            map(vec![("rightHand", pose(0.0, 1.0, 0.0)), ("rightLandmarks", Value::Array(landmarks[..3].to_vec()))]),
        ),
    ]);
    assert!(matches!(decode(&pack(&short)), Err(DecodeError::Malformed { .. })));
}

#[test]
fn unknown_events_are_ignored_not_errors() {
    for etype in ["KeyDown", "BODY_MOVE", "CAMERA_UPDATE", "GET_STATE_RESPONSE@1234"] {
        let d = decode(&pack(&map(vec![("etype", Value::from(etype))]))).expect(etype);
        assert_eq!(d.event, ClientEvent::Ignored { etype: etype.into() });
    }
}

#[test]
fn malformed_poses_are_rejected_with_the_reason() {
    let with = |p: Value| pack(&map(vec![("etype", Value::from("HEAD_MOVE")), ("value", map(vec![("matrix", p)]))]));
    let mut nan = match pose(0.0, 1.0, 0.0) {
        Value::Array(a) => a,
        _ => unreachable!(),
    };
    nan[12] = Value::F64(f64::NAN);
    for (bad, why) in [
        (Value::Array(vec![Value::from(1); 15]), "15 numbers"),
        (Value::Array(nan), "not finite"),
        (Value::from("not a pose"), "not an array"),
        (pose(1e6, 0.0, 0.0), "100 m"),
    ] {
        let err = decode(&with(bad)).expect_err(why).to_string();
        assert!(err.contains(why) && err.starts_with("HEAD_MOVE"), "{err}");
    }
    assert_eq!(decode(&pack(&Value::from(3))), Err(DecodeError::NotAMap));
    assert_eq!(decode(&pack(&map(vec![("value", Value::Nil)]))), Err(DecodeError::NoEtype));
    assert!(matches!(decode(&vec![0u8; MAX_MESSAGE_BYTES + 1]), Err(DecodeError::TooLarge(_))));
    let mut two = pack(&map(vec![("etype", Value::from("INIT"))]));
    two.extend(two.clone());
    assert!(matches!(decode(&two), Err(DecodeError::Trailing(_))));
}

/// The official 0.1.6 client sends HEAD_MOVE on a timer from the moment it enters VR, with its
/// `Float32Array(16)` still all zeros until the first viewer pose: no pose yet, ignored and
/// not counted as malformed. A matrix with any non-zero entry and a bad last row still is.
#[test]
fn a_head_move_of_zeros_before_tracking_is_no_pose_yet_not_an_error() {
    let zeros = pack(&map(vec![
        ("ts", Value::from(1.7e12)),
        ("etype", Value::from("HEAD_MOVE")),
        ("key", Value::from("head_tracking")),
        ("value", map(vec![("matrix", Value::Array(vec![Value::F32(0.0); 16]))])),
    ]));
    let d = decode(&zeros).expect("no pose yet is not an error");
    assert!(matches!(d.event, ClientEvent::Ignored { .. }), "{:?}", d.event);
    let mut almost = vec![Value::F32(0.0); 16];
    almost[0] = Value::F32(1.0);
    let bad =
        pack(&map(vec![("etype", Value::from("HEAD_MOVE")), ("value", map(vec![("matrix", Value::Array(almost))]))]));
    let err = decode(&bad).expect_err("a last row of zeros under a real rotation").to_string();
    assert!(err.contains("not an affine transform"), "{err}");
}

/// Hostile input: random bytes, every truncation and thousands of bit flips of real
/// messages, and deep nesting, decode to errors (or events) and never panic.
#[test]
fn hostile_input_never_panics() {
    let mut rng = asa_robot::rng::SplitMix64::new(42);
    let real = [
        pack(&map(vec![
            ("etype", Value::from("CONTROLLER_MOVE")),
            (
                "value",
                map(vec![
                    ("right", pose(0.1, 1.0, -0.2)),
                    ("rightState", map(vec![("squeezeValue", Value::F64(0.5))])),
                ]),
            ),
        ])),
        pack(&map(vec![("etype", Value::from("HEAD_MOVE")), ("value", map(vec![("matrix", pose(0.0, 1.6, 0.0))]))])),
    ];
    for m in &real {
        for cut in 0..m.len() {
            let _ = decode(&m[..cut]);
        }
        for _ in 0..3000 {
            let mut b = m.clone();
            let i = (rng.next_u64() as usize) % b.len();
            b[i] ^= 1 << (rng.next_u64() % 8);
            let _ = decode(&b);
        }
    }
    for _ in 0..3000 {
        let n = (rng.next_u64() % 64) as usize;
        let b: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
        let _ = decode(&b);
    }
    // 10,000 nested arrays: bounded recursion.
    let deep: Vec<u8> = std::iter::repeat_n(0x91u8, 10_000).collect();
    assert!(decode(&deep).is_err());
    // A map claiming 4 billion entries in 5 bytes must not allocate them.
    assert!(decode(&[0xdf, 0xff, 0xff, 0xff, 0xff]).is_err());
}

/// The tags of the scene's children sent to `generation`; the controllers' map checked for
/// both sides streaming where present.
fn scene_tags(generation: Generation) -> Vec<String> {
    let v = rmpv::decode::read_value(&mut encode::set_scene(1.0, generation).as_slice()).expect("msgpack");
    assert!(format!("{v}").contains("\"SET\""), "{v}");
    let field = |m: &Value, key: &str| {
        m.as_map().and_then(|m| m.iter().find(|(k, _)| k.as_str() == Some(key))).map(|(_, d)| d.clone())
    };
    let scene = field(&v, "data").expect("data");
    let children = field(&scene, "children").and_then(|c| c.as_array().cloned()).expect("children");
    let mut tags = Vec::new();
    for child in &children {
        let tag = field(child, "tag").and_then(|t| t.as_str().map(str::to_owned)).expect("tag");
        if tag == "MotionControllers" {
            for flag in ["left", "right", "stream"] {
                assert_eq!(field(child, flag).and_then(|v| v.as_bool()), Some(true), "{flag}");
            }
        }
        tags.push(tag);
    }
    tags
}

#[test]
fn each_generation_gets_only_the_elements_it_renders() {
    assert_eq!(scene_tags(Generation::Current), ["MotionControllers", "Hands", "Head"]);
    // 0.0.60 throws on `Head` ("R3F: Head is not part of the THREE namespace!").
    assert_eq!(scene_tags(Generation::Controllers), ["MotionControllers", "Hands"]);
    // 0.0.32rc7 knows no MotionControllers either.
    assert_eq!(scene_tags(Generation::HandsOnly), ["Hands"]);
}

#[test]
fn the_camera_goes_out_as_binary_jpeg() {
    let jpeg = vec![0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3];
    let bytes = encode::image_background(2.0, &jpeg, &encode::ImagePlacement::default(), None);
    let v = rmpv::decode::read_value(&mut bytes.as_slice()).expect("msgpack");
    let text = format!("{v:?}");
    assert!(text.contains("Binary([255, 216, 255, 224, 1, 2, 3])"), "{text}");
    assert!(text.contains("UPSERT") && text.contains("bgChildren") && text.contains("ImageBackground"));
    let blank = rmpv::decode::read_value(&mut encode::remove_camera(3.0).as_slice()).expect("msgpack");
    assert!(format!("{blank}").contains("robot_camera"));
    let pulse =
        rmpv::decode::read_value(&mut encode::haptic(3.0, None, Some((0.5, 40.0))).as_slice()).expect("msgpack");
    assert!(format!("{pulse}").contains("HAPTIC_ACTUATOR_PULSE"));
}

/// msgpackr's layout: every map as map16 (rmpv writes fixmaps), the rest as rmpv does.
fn pack_msgpackr(v: &Value, out: &mut Vec<u8>) {
    match v {
        Value::Map(entries) => {
            out.push(0xde);
            out.extend((entries.len() as u16).to_be_bytes());
            for (k, v) in entries {
                pack_msgpackr(k, out);
                pack_msgpackr(v, out);
            }
        }
        Value::Array(items) if items.len() < 16 => {
            out.push(0x90 | items.len() as u8);
            items.iter().for_each(|v| pack_msgpackr(v, out));
        }
        Value::Array(items) => {
            out.push(0xdc);
            out.extend((items.len() as u16).to_be_bytes());
            items.iter().for_each(|v| pack_msgpackr(v, out));
        }
        v => rmpv::encode::write_value(out, v).expect("pack"),
    }
}

/// The same verdict: equal events, or errors of the same kind (the wording of a msgpack
/// error is the reader's own; every other error must match exactly).
fn agree(a: &Result<super::decode::Decoded, DecodeError>, b: &Result<super::decode::Decoded, DecodeError>) -> bool {
    match (a, b) {
        (Err(DecodeError::NotMsgpack(_)), Err(DecodeError::NotMsgpack(_))) => true,
        (a, b) => a == b,
    }
}

/// Random, realistic messages of all three client generations.
fn realistic(rng: &mut asa_robot::rng::SplitMix64) -> Value {
    let mut pick = |n: u64| rng.next_u64() % n;
    let num = |x: f64| if x.fract() == 0.0 { Value::from(x as i64) } else { Value::F64(x) };
    let state = |p: u64| {
        map(vec![
            ("trigger", Value::Boolean(p & 1 != 0)),
            ("squeeze", Value::Boolean(p & 2 != 0)),
            ("touchpad", if p & 4 != 0 { Value::from("pressed") } else { Value::Boolean(false) }),
            ("thumbstick", Value::Boolean(p & 8 != 0)),
            ("aButton", Value::Boolean(p & 16 != 0)),
            ("bButton", Value::Boolean(p & 32 != 0)),
            ("triggerValue", num((p % 5) as f64 / 4.0)),
            ("squeezeValue", num((p % 3) as f64 / 2.0)),
            ("thumbstickValue", Value::Array(vec![num(0.25 * (p % 9) as f64 - 1.0), num(0.5)])),
        ])
    };
    let joints = |y: f64| {
        Value::Array(
            (0..25)
                .flat_map(|j| match pose(0.01 * j as f64, y + j as f64 * 0.01, -0.3) {
                    Value::Array(a) => a,
                    _ => unreachable!(),
                })
                .collect(),
        )
    };
    let landmarks =
        Value::Array((0..25).map(|j| Value::Array(vec![num(0.1), num(1.0 + j as f64 * 0.01), num(-0.3)])).collect());
    let (a, b) = (pick(1 << 20), pick(6));
    let ts = match a % 3 {
        0 => None,
        1 => Some(Value::F64(1.7e9 + a as f64 / 7.0)),
        _ => Some(Value::F64(1.7e12 + a as f64)),
    };
    let (etype, value) = match b {
        0 => ("INIT", map(vec![("client", Value::from("browser")), ("pkgVersion", Value::from("0.0.98"))])),
        1 => ("HEAD_MOVE", map(vec![("matrix", pose(0.0, 1.6, 0.01 * (a % 7) as f64))])),
        2 => (
            "CAMERA_MOVE",
            map(vec![
                (
                    "camera",
                    map(vec![
                        ("matrix", pose(0.1, 1.5, 0.2)),
                        ("rotation", Value::Array(vec![num(0.0), num(0.5), num(0.0), Value::from("XYZ")])),
                    ]),
                ),
                ("world", map(vec![("anything", Value::Nil)])),
            ]),
        ),
        3 => (
            "CONTROLLER_MOVE",
            map(vec![
                ("left", if a & 1 == 0 { pose(-0.2, 1.0, -0.3) } else { undefined() }),
                ("right", pose(0.2, 1.0, -0.01 * (a % 50) as f64)),
                ("leftState", if a & 2 == 0 { state(a) } else { map(vec![]) }),
                ("rightState", state(a >> 6)),
            ]),
        ),
        4 => (
            "HAND_MOVE",
            map(vec![
                ("left", if a & 1 == 0 { joints(1.0) } else { undefined() }),
                ("right", joints(1.1)),
                ("leftState", map(vec![("pinchValue", Value::F64(0.02))])),
                ("rightState", map(vec![("pinch", Value::Boolean(true)), ("pinchValue", num(0.0))])),
            ]),
        ),
        _ => (
            "HAND_MOVE",
            map(vec![
                ("leftHand", pose(0.1, 1.0, -0.3)),
                ("leftLandmarks", landmarks.clone()),
                ("rightHand", pose(0.2, 1.0, -0.3)),
                ("rightLandmarks", landmarks),
                ("leftState", map(vec![("pinching", Value::Boolean(false))])),
            ]),
        ),
    };
    let mut entries = vec![("etype", Value::from(etype)), ("key", Value::from("k")), ("value", value)];
    if let Some(ts) = ts {
        entries.insert(0, ("ts", ts));
    }
    if a & 4 != 0 {
        entries.push(("probe", Value::from(1u64 << 63)));
    }
    map(entries)
}

/// A value that is wrong somewhere a decoder looks: odd types, absent markers, non-finite and
/// huge numbers, near-miss arrays, nesting near the depth limit.
fn oddity(rng: &mut asa_robot::rng::SplitMix64) -> Value {
    let nest = |leaf: Value, n: u64| {
        (0..n).fold(leaf, |v, i| if i % 2 == 0 { Value::Array(vec![v]) } else { map(vec![("matrix", v)]) })
    };
    match rng.next_u64() % 24 {
        0 => Value::Nil,
        1 => undefined(),
        2 => Value::Ext(1, vec![0]),
        3 => Value::Boolean(true),
        4 => Value::from(-3),
        5 => Value::from(u64::MAX),
        6 => Value::F64(f64::NAN),
        7 => Value::F64(f64::INFINITY),
        8 => Value::F32(0.75),
        9 => Value::F64(1e6),
        10 => Value::from("pressed"),
        11 => Value::from("touched"),
        12 => Value::Binary(vec![1, 2, 3]),
        13 => Value::Array(vec![]),
        14 => Value::Array(vec![Value::from(1); 15]),
        15 => Value::Array(vec![Value::from(1); 400]),
        16 => Value::Array(vec![Value::from(0); 25]),
        17 => map(vec![]),
        18 => map(vec![("pinchValue", Value::F64(-1.0)), ("squeezeValue", Value::F64(2.0))]),
        19 => pose(0.0, 0.0, 0.0),
        20 => Value::Array(vec![Value::Array(vec![Value::from(1); 3]); 25]),
        21 => nest(Value::from("deep"), 2 + rng.next_u64() % 8),
        22 => nest(Value::Ext(0, vec![0]), 2 + rng.next_u64() % 8),
        _ => nest(Value::Array(vec![]), 2 + rng.next_u64() % 8),
    }
}

/// Replaces, duplicates, removes or reorders a random node or map entry of `v`.
fn mutate(v: &mut Value, rng: &mut asa_robot::rng::SplitMix64) {
    let r = rng.next_u64();
    match v {
        Value::Map(entries) if !entries.is_empty() && !r.is_multiple_of(3) => {
            let i = (rng.next_u64() as usize) % entries.len();
            match rng.next_u64() % 6 {
                0 => entries[i].1 = oddity(rng),
                1 => {
                    let e = (entries[i].0.clone(), oddity(rng));
                    entries.push(e)
                }
                2 => {
                    let e = (entries[i].0.clone(), oddity(rng));
                    entries.insert(0, e)
                }
                3 => {
                    entries.remove(i);
                }
                4 => {
                    let j = (rng.next_u64() as usize) % entries.len();
                    entries.swap(i, j)
                }
                _ => mutate(&mut entries[i].1, rng),
            }
        }
        Value::Array(items) if !items.is_empty() && !r.is_multiple_of(3) => {
            let i = (rng.next_u64() as usize) % items.len();
            if rng.next_u64().is_multiple_of(2) { items[i] = oddity(rng) } else { mutate(&mut items[i], rng) }
        }
        v => *v = oddity(rng),
    }
}

/// The walker against the rmpv-tree reference on realistic messages of every generation,
/// mutated at the value level (wrong types, duplicates, reordering, depth) and at the byte
/// level (flips, truncations, insertions): both decoders must reach the same verdict.
#[test]
fn the_walker_agrees_with_the_reference_decoder() {
    use super::decode::reference;
    let mut rng = asa_robot::rng::SplitMix64::new(7);
    let (mut cases, mut events) = (0usize, 0usize);
    let mut check = |bytes: &[u8]| {
        let (new, old) = (decode(bytes), reference::decode(bytes));
        assert!(agree(&new, &old), "{bytes:02x?}\nnew {new:?}\nold {old:?}");
        cases += 1;
        events += usize::from(new.is_ok());
    };
    for round in 0..6000 {
        let mut v = realistic(&mut rng);
        for _ in 0..round % 4 {
            mutate(&mut v, &mut rng);
        }
        let mut bytes = Vec::new();
        if round % 2 == 0 {
            pack_msgpackr(&v, &mut bytes)
        } else {
            bytes = pack(&v)
        }
        check(&bytes);
        for _ in 0..4 {
            let mut b = bytes.clone();
            let i = (rng.next_u64() as usize) % b.len();
            match rng.next_u64() % 4 {
                0 => b[i] ^= 1 << (rng.next_u64() % 8),
                1 => b[i] = rng.next_u64() as u8,
                2 => b.insert(i, rng.next_u64() as u8),
                _ => b.truncate(i),
            }
            check(&b);
        }
    }
    // Nesting right at the limit, with each kind of leaf, in a field both decoders read.
    let leaves = [Value::Nil, Value::from(1), Value::from("s"), Value::Binary(vec![1]), undefined(), map(vec![])];
    for depth in 0..10 {
        for leaf in &leaves {
            let deep = (0..depth).fold(leaf.clone(), |v, _| Value::Array(vec![v]));
            for field in ["etype", "value", "ts", "other"] {
                check(&pack(&map(vec![("etype", Value::from("CONTROLLER_MOVE")), (field, deep.clone())])));
            }
            let in_state =
                map(vec![("right", pose(0.0, 1.0, 0.0)), ("rightState", map(vec![("thumbstickValue", deep)]))]);
            check(&pack(&map(vec![("etype", Value::from("CONTROLLER_MOVE")), ("value", in_state)])));
        }
    }
    assert!(events > cases / 5, "{events} of {cases} decoded: the mutations are too harsh to test events");
}

/// The shapes `asa bench teleop` times, and msgpackr's map16 layout, decode the same way.
#[test]
fn the_bench_messages_decode_as_before() {
    use super::decode::reference;
    for m in crate::cmd::bench_teleop::messages(90.0).iter().take(40) {
        let v = rmpv::decode::read_value(&mut m.as_slice()).expect("msgpack");
        let mut map16 = Vec::new();
        pack_msgpackr(&v, &mut map16);
        for bytes in [m, &map16] {
            let new = decode(bytes).expect("decodes");
            assert_eq!(Ok(&new), reference::decode(bytes).as_ref());
        }
    }
}
