//! Server → client: the scene a teleop session needs and the camera frames, as Vuer's
//! `{ts, etype, data}` messages.
//!
//! Floats go out as float32 and bytes as msgpack `bin`, like the Python reference server; a
//! string `src` would be fetched as a URL by the client.

use rmpv::Value;

use super::generation::Generation;

/// Keys of the scene elements, so that later UPSERT/UPDATE/REMOVE address the same nodes.
pub const KEY_CONTROLLERS: &str = "motionControllers";
pub const KEY_HANDS: &str = "hands";
pub const KEY_HEAD: &str = "head_tracking";
pub const KEY_CAMERA: &str = "robot_camera";

fn s(x: &str) -> Value {
    Value::from(x)
}

fn map(entries: Vec<(&str, Value)>) -> Value {
    Value::Map(entries.into_iter().map(|(k, v)| (s(k), v)).collect())
}

fn message(etype: &str, ts_s: f64, data: Value) -> Vec<u8> {
    let v = map(vec![("ts", Value::F32(ts_s as f32)), ("etype", s(etype)), ("data", data)]);
    let mut out = Vec::with_capacity(64);
    // Writing into a Vec cannot fail.
    let _ = rmpv::encode::write_value(&mut out, &v);
    out
}

/// The whole scene for a client of `generation`: controllers with both sides streaming,
/// hands streaming, head tracking, and an empty background for the camera — each element only
/// where that generation renders it (an unknown tag takes the official client's page down).
pub fn set_scene(ts_s: f64, generation: Generation) -> Vec<u8> {
    let mut children = Vec::with_capacity(3);
    if generation.has_controllers() {
        children.push(map(vec![
            ("tag", s("MotionControllers")),
            ("key", s(KEY_CONTROLLERS)),
            ("stream", Value::Boolean(true)),
            ("left", Value::Boolean(true)),
            ("right", Value::Boolean(true)),
        ]));
    }
    children.push(map(vec![("tag", s("Hands")), ("key", s(KEY_HANDS)), ("stream", Value::Boolean(true))]));
    if generation.has_head() {
        children.push(map(vec![("tag", s("Head")), ("key", s(KEY_HEAD)), ("stream", Value::Boolean(true))]));
    }
    let scene = map(vec![
        ("tag", s("Scene")),
        ("key", s("scene")),
        ("up", Value::Array(vec![Value::F32(0.0), Value::F32(1.0), Value::F32(0.0)])),
        ("children", Value::Array(children)),
        ("bgChildren", Value::Array(vec![])),
        ("rawChildren", Value::Array(vec![])),
        ("htmlChildren", Value::Array(vec![])),
    ]);
    message("SET", ts_s, scene)
}

/// How the camera image hangs in front of the operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImagePlacement {
    /// Width / height of the image.
    pub aspect: f64,
    /// Height of the plane (m).
    pub height: f64,
    pub distance: f64,
}

impl Default for ImagePlacement {
    /// 4:3 at 1.5 m, 1 m tall: the head camera's 640×480 filling a comfortable part of view.
    fn default() -> Self {
        Self { aspect: 4.0 / 3.0, height: 1.0, distance: 1.5 }
    }
}

/// The robot's camera as a head-locked ImageBackground; `layers` 1 or 2 for one eye of a
/// stereo pair, `None` for both eyes.
pub fn image_background(ts_s: f64, jpeg: &[u8], placement: &ImagePlacement, layers: Option<u8>) -> Vec<u8> {
    let key = match layers {
        Some(l) => format!("{KEY_CAMERA}_{l}"),
        None => KEY_CAMERA.to_owned(),
    };
    let mut node = vec![
        ("tag", s("ImageBackground")),
        ("key", Value::from(key.as_str())),
        ("src", Value::Binary(jpeg.to_vec())),
        ("aspect", Value::F32(placement.aspect as f32)),
        ("height", Value::F32(placement.height as f32)),
        ("distanceToCamera", Value::F32(placement.distance as f32)),
        ("interpolate", Value::Boolean(true)),
        ("fixed", Value::Boolean(false)),
    ];
    if let Some(l) = layers {
        node.push(("layers", Value::from(l)));
    }
    message("UPSERT", ts_s, map(vec![("nodes", Value::Array(vec![map(node)])), ("to", s("bgChildren"))]))
}

/// Removes the camera image: the blank view of the blind protocol.
pub fn remove_camera(ts_s: f64) -> Vec<u8> {
    let keys = [KEY_CAMERA.to_owned(), format!("{KEY_CAMERA}_1"), format!("{KEY_CAMERA}_2")];
    message("REMOVE", ts_s, map(vec![("keys", Value::Array(keys.iter().map(|k| Value::from(k.as_str())).collect()))]))
}

/// A haptic pulse on one or both controllers (strength 0..1, duration ms).
pub fn haptic(ts_s: f64, left: Option<(f64, f64)>, right: Option<(f64, f64)>) -> Vec<u8> {
    let pulse = |p: (f64, f64)| {
        map(vec![("strength", Value::F32(p.0.clamp(0.0, 1.0) as f32)), ("duration", Value::F32(p.1.max(0.0) as f32))])
    };
    let mut data = Vec::new();
    if let Some(p) = left {
        data.push(("left", pulse(p)));
    }
    if let Some(p) = right {
        data.push(("right", pulse(p)));
    }
    message("HAPTIC_ACTUATOR_PULSE", ts_s, map(data))
}
