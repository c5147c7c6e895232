//! The previous decoder, kept for tests only: it builds an `rmpv::Value` tree and looks fields
//! up by linear search. The differential test checks the zero-allocation walker against it.

use rmpv::Value;

use super::{ClientEvent, Controller, ControllerState, DecodeError, Decoded, Hand, MAX_MESSAGE_BYTES, Matrix16};

/// The nesting limit the reference always had.
const MAX_DEPTH: usize = 16;

fn field<'a>(map: &'a [(Value, Value)], name: &str) -> Option<&'a Value> {
    map.iter().find(|(k, _)| k.as_str() == Some(name)).map(|(_, v)| v).filter(|v| !is_absent(v))
}

/// `nil` and msgpackr's `undefined` (fixext1 type 0) both mean "not sent".
fn is_absent(v: &Value) -> bool {
    matches!(v, Value::Nil) || matches!(v, Value::Ext(0, _))
}

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::F64(x) => Some(*x),
        Value::F32(x) => Some(f64::from(*x)),
        Value::Integer(i) => i.as_f64(),
        _ => None,
    }
}

fn boolean(v: Option<&Value>) -> bool {
    match v {
        Some(Value::Boolean(b)) => *b,
        // 0.0.98 sends touchpad: "pressed" | "touched" | false.
        Some(Value::String(s)) => s.as_str() == Some("pressed"),
        Some(v) => number(v).is_some_and(|x| x > 0.5),
        None => false,
    }
}

fn unit(v: Option<&Value>) -> f64 {
    v.and_then(number).filter(|x| x.is_finite()).map_or(0.0, |x| x.clamp(0.0, 1.0))
}

/// A 16-number pose with finite entries and a proper last row.
fn matrix(v: &Value) -> Result<Matrix16, String> {
    let arr = v.as_array().ok_or("pose is not an array")?;
    if arr.len() != 16 {
        return Err(format!("pose has {} numbers, not 16", arr.len()));
    }
    let mut m = [0.0; 16];
    for (slot, x) in m.iter_mut().zip(arr) {
        *slot = number(x).ok_or("pose entry is not a number")?;
        if !slot.is_finite() {
            return Err("pose entry is not finite".into());
        }
    }
    // Column-major: the bottom row is m[3], m[7], m[11], m[15].
    if m[3].abs() > 1e-3 || m[7].abs() > 1e-3 || m[11].abs() > 1e-3 || (m[15] - 1.0).abs() > 1e-3 {
        return Err("pose is not an affine transform".into());
    }
    if m[12].abs() > 100.0 || m[13].abs() > 100.0 || m[14].abs() > 100.0 {
        return Err("pose is more than 100 m from the origin".into());
    }
    Ok(m)
}

/// A head pose, or nothing yet: 16 zeros before tracking starts (see `head.rs`).
fn head(v: &Value) -> Result<ClientEvent, String> {
    let zeros = v.as_array().is_some_and(|a| a.len() == 16 && a.iter().all(|x| number(x) == Some(0.0)));
    if zeros {
        return Ok(ClientEvent::Ignored { etype: super::head::NO_POSE_YET.into() });
    }
    Ok(ClientEvent::Head { matrix: matrix(v)? })
}

fn controller_state(v: Option<&Value>) -> ControllerState {
    let Some(map) = v.and_then(Value::as_map) else { return ControllerState::default() };
    let f = |n: &str| field(map, n);
    let analog = |value: &str, button: &str| {
        let a = unit(f(value));
        if a > 0.0 {
            a
        } else if boolean(f(button)) {
            1.0
        } else {
            0.0
        }
    };
    let stick = f("thumbstickValue").and_then(Value::as_array).map_or([0.0; 2], |a| {
        let g = |i: usize| a.get(i).and_then(number).filter(|x| x.is_finite()).map_or(0.0, |x| x.clamp(-1.0, 1.0));
        [g(0), g(1)]
    });
    ControllerState {
        trigger: analog("triggerValue", "trigger"),
        squeeze: analog("squeezeValue", "squeeze"),
        thumbstick: stick,
        thumbstick_pressed: boolean(f("thumbstick")),
        a: boolean(f("aButton")),
        b: boolean(f("bButton")),
    }
}

fn controller(value: &[(Value, Value)], side: &str) -> Result<Option<Controller>, String> {
    let pose = field(value, side).map(matrix).transpose().map_err(|e| format!("{side}: {e}"))?;
    let state_key = format!("{side}State");
    let state_v = field(value, &state_key);
    if pose.is_none() && state_v.and_then(Value::as_map).is_none_or(|m| m.is_empty()) {
        return Ok(None);
    }
    Ok(Some(Controller { pose, state: controller_state(state_v) }))
}

fn hand(value: &[(Value, Value)], side: &str) -> Result<Option<Hand>, String> {
    let Some(v) = field(value, side) else { return hand_0032(value, side) };
    let arr = v.as_array().ok_or_else(|| format!("{side}: not an array"))?;
    if arr.len() != 400 {
        return Err(format!("{side}: {} numbers, not 25 joint poses", arr.len()));
    }
    let mut joints = Box::new([[0.0; 16]; 25]);
    for (j, chunk) in joints.iter_mut().zip(arr.chunks_exact(16)) {
        *j = matrix(&Value::Array(chunk.to_vec())).map_err(|e| format!("{side}: {e}"))?;
    }
    let pinch = field(value, &format!("{side}State"))
        .and_then(Value::as_map)
        .and_then(|m| field(m, "pinchValue"))
        .and_then(number)
        .filter(|x| x.is_finite() && *x >= 0.0);
    Ok(Some(Hand { joints, pinch }))
}

/// The 0.0.32rc7 (OpenTeleVision) hand: `{side}Hand` is the wrist pose (16 numbers) and
/// `{side}Landmarks` the 25 joint positions `[[x, y, z] × 25]`, in the same reference space.
/// Joints get the landmark positions with the wrist's orientation (the old client sends no
/// joint orientations); the pinch is the thumb-tip to index-tip distance.
fn hand_0032(value: &[(Value, Value)], side: &str) -> Result<Option<Hand>, String> {
    let (Some(wrist), Some(landmarks)) =
        (field(value, &format!("{side}Hand")), field(value, &format!("{side}Landmarks")))
    else {
        return Ok(None);
    };
    let wrist = matrix(wrist).map_err(|e| format!("{side}Hand: {e}"))?;
    let points = landmarks.as_array().ok_or_else(|| format!("{side}Landmarks: not an array"))?;
    if points.len() != 25 {
        return Err(format!("{side}Landmarks: {} points, not 25", points.len()));
    }
    let mut joints = Box::new([wrist; 25]);
    for (j, p) in joints.iter_mut().zip(points).skip(1) {
        let xyz = p
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| format!("{side}Landmarks: a point is not [x, y, z]"))?;
        for (k, c) in xyz.iter().enumerate() {
            let x = number(c).filter(|x| x.is_finite() && x.abs() <= 100.0);
            j[12 + k] = x.ok_or_else(|| format!("{side}Landmarks: a coordinate is not a finite number"))?;
        }
    }
    let d = |a: usize, b: usize| {
        ((joints[a][12] - joints[b][12]).powi(2)
            + (joints[a][13] - joints[b][13]).powi(2)
            + (joints[a][14] - joints[b][14]).powi(2))
        .sqrt()
    };
    let pinch = Some(d(4, 9));
    Ok(Some(Hand { joints, pinch }))
}

/// Decodes one binary websocket frame.
pub fn decode(bytes: &[u8]) -> Result<Decoded, DecodeError> {
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(DecodeError::TooLarge(bytes.len()));
    }
    let mut rd = bytes;
    let root = rmpv::decode::read_value_with_max_depth(&mut rd, MAX_DEPTH)
        .map_err(|e| DecodeError::NotMsgpack(e.to_string()))?;
    if !rd.is_empty() {
        return Err(DecodeError::Trailing(rd.len()));
    }
    let map = root.as_map().ok_or(DecodeError::NotAMap)?;
    let etype = field(map, "etype").and_then(Value::as_str).ok_or(DecodeError::NoEtype)?.to_owned();
    let client_ts_s = field(map, "ts")
        .and_then(number)
        .filter(|t| t.is_finite() && *t > 0.0)
        .map(|t| if t > 1e11 { t / 1000.0 } else { t });
    let probe_ns = field(map, "probe").and_then(|v| match v {
        Value::Integer(i) => i.as_u64(),
        v => number(v).filter(|x| x.is_finite() && *x >= 0.0).map(|x| x as u64),
    });
    let value = field(map, "value");
    let bad = |what: String| DecodeError::Malformed { etype: etype.clone(), what };
    let value_map = || value.and_then(Value::as_map).map(Vec::as_slice).ok_or_else(|| bad("value is not a map".into()));
    let event = match etype.as_str() {
        "INIT" => {
            let info = value.and_then(Value::as_map);
            let s = |k| info.and_then(|m| field(m, k)).and_then(Value::as_str).map(str::to_owned);
            ClientEvent::Init { client: s("client"), version: s("pkgVersion") }
        }
        "HEAD_MOVE" => {
            let m = value_map()?;
            let matrix_v = field(m, "matrix").ok_or_else(|| bad("no matrix".into()))?;
            head(matrix_v).map_err(bad)?
        }
        "CAMERA_MOVE" => {
            let m = value_map()?;
            let cam = field(m, "camera").and_then(Value::as_map).ok_or_else(|| bad("no camera".into()))?;
            let matrix_v = field(cam, "matrix").ok_or_else(|| bad("no camera.matrix".into()))?;
            head(matrix_v).map_err(bad)?
        }
        "CONTROLLER_MOVE" => {
            let m = value_map()?;
            ClientEvent::Controllers {
                left: controller(m, "left").map_err(bad)?,
                right: controller(m, "right").map_err(bad)?,
            }
        }
        "HAND_MOVE" => {
            let m = value_map()?;
            ClientEvent::Hands { left: hand(m, "left").map_err(bad)?, right: hand(m, "right").map_err(bad)? }
        }
        _ => ClientEvent::Ignored { etype: etype.clone() },
    };
    Ok(Decoded { event, client_ts_s, probe_ns })
}
