//! A policy reply, checked before anything acts on it: an action chunk of the wrong width or
//! with a NaN in it must never reach a robot.

use crate::message::{Field, Message};
use crate::numpy::{CodecError, Dtype};

/// The action chunk, `[horizon, dim]` (openpi's key).
pub const ACTIONS_KEY: &str = "actions";
/// An optional scalar the policy reports about its own state (e.g. a progress or confidence
/// estimate); a float, or an array whose element 0 is taken (a per-step `[H]` array or `[1]`).
pub const COGNITIVE_KEY: &str = "cognitive";
/// The request counter the ASA client adds to every observation; servers that know it echo
/// it so a reply can be matched to its request (openpi's protocol has no id of its own).
pub const REQUEST_ID_KEY: &str = "asa/request_id";
/// When the observation was taken (ns, the sender's clock), added by the client if given.
pub const OBSERVATION_TIME_KEY: &str = "asa/observation_time_ns";
/// Timing the policy itself reports (`{"infer_ms": ..}`).
pub const POLICY_TIMING_KEY: &str = "policy_timing";
/// Timing the serving loop adds (`{"infer_ms": ..}`).
pub const SERVER_TIMING_KEY: &str = "server_timing";
/// The field inside both timing maps.
pub const INFER_MS_KEY: &str = "infer_ms";

/// Why a reply cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplyError {
    /// No `actions` field.
    #[error("reply has no \"actions\" field (keys: {keys:?})")]
    MissingActions {
        /// The keys the reply did have.
        keys: Vec<String>,
    },
    /// `actions` is not a numpy array.
    #[error("reply \"actions\" is a {found}, expected an ndarray [horizon, {action_dim}]")]
    ActionsNotArray {
        /// What it was.
        found: String,
        /// The width expected.
        action_dim: usize,
    },
    /// `actions` is an integer (or other non-float) array.
    #[error("reply \"actions\" has dtype {dtype}, expected <f4 or <f8")]
    ActionsDtype {
        /// numpy's `dtype.str`.
        dtype: &'static str,
    },
    /// `actions` is not `[H, action_dim]` with `H >= 1`.
    #[error("reply \"actions\" has shape {shape:?}, expected [horizon >= 1, {action_dim}]")]
    ActionsShape {
        /// The shape received.
        shape: Vec<usize>,
        /// The width expected.
        action_dim: usize,
    },
    /// A value in `actions` is NaN or infinite (after conversion to f32).
    #[error("reply \"actions\"[{step}][{joint}] is {value} (every action must be finite)")]
    NonFinite {
        /// Row (time step in the chunk).
        step: usize,
        /// Column (action dimension).
        joint: usize,
        /// The offending value.
        value: f32,
    },
    /// `cognitive` is present but not a finite number or a non-empty numeric array of
    /// length 1 or horizon.
    #[error("reply \"cognitive\": {0}")]
    Cognitive(String),
    /// `asa/request_id` is present but not an int.
    #[error("reply \"asa/request_id\" is a {0}, expected an int")]
    RequestId(String),
    /// An array's bytes are inconsistent with its shape.
    #[error("reply array: {0}")]
    Codec(#[from] CodecError),
}

/// A validated reply: the chunk as rows of f32, plus what else the client uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// `horizon` rows of `action_dim` finite values.
    pub actions: Vec<Vec<f32>>,
    /// The `cognitive` value, if the policy sends one.
    pub cognitive: Option<f32>,
    /// The echoed request id, if the server echoes it.
    pub request_id: Option<i64>,
    /// Inference time: `policy_timing.infer_ms`, else `server_timing.infer_ms`.
    pub infer_ms: Option<f64>,
    /// The whole message, for fields this type does not interpret.
    pub raw: Message,
}

impl Reply {
    /// Validates a reply message against the robot's action width.
    pub fn from_message(m: Message, action_dim: usize) -> Result<Self, ReplyError> {
        let actions = match m.get(ACTIONS_KEY) {
            None => return Err(ReplyError::MissingActions { keys: m.keys() }),
            Some(Field::Array(a)) => a,
            Some(other) => return Err(ReplyError::ActionsNotArray { found: other.kind(), action_dim }),
        };
        if !matches!(actions.dtype, Dtype::F32 | Dtype::F64) {
            return Err(ReplyError::ActionsDtype { dtype: actions.dtype.as_str() });
        }
        let (horizon, dim) = match actions.shape[..] {
            [h, d] if h >= 1 && d >= 1 && d == action_dim => (h, d),
            _ => return Err(ReplyError::ActionsShape { shape: actions.shape.clone(), action_dim }),
        };
        let flat = actions.to_f32()?;
        if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
            return Err(ReplyError::NonFinite { step: i / dim, joint: i % dim, value: flat[i] });
        }
        let rows: Vec<Vec<f32>> = flat.chunks_exact(dim).map(<[f32]>::to_vec).collect();
        debug_assert_eq!(rows.len(), horizon);

        let cognitive = match m.get(COGNITIVE_KEY) {
            None => None,
            Some(f) => Some(cognitive_value(f, horizon)?),
        };
        let request_id = match m.get(REQUEST_ID_KEY) {
            None => None,
            Some(Field::Int(i)) => Some(*i),
            Some(other) => return Err(ReplyError::RequestId(other.kind())),
        };
        let timing = |key: &str| m.get_map(key).and_then(|t| t.get(INFER_MS_KEY)).and_then(Field::as_f64);
        let infer_ms = timing(POLICY_TIMING_KEY).or_else(|| timing(SERVER_TIMING_KEY));
        Ok(Reply { actions: rows, cognitive, request_id, infer_ms, raw: m })
    }

    /// The chunk's horizon (number of rows).
    pub fn horizon(&self) -> usize {
        self.actions.len()
    }
}

fn cognitive_value(f: &Field, horizon: usize) -> Result<f32, ReplyError> {
    let v = match f {
        Field::Float(x) => *x as f32,
        Field::Int(i) => *i as f32,
        Field::Array(a) => {
            let n = a.len();
            if n != 1 && n != horizon {
                return Err(ReplyError::Cognitive(format!(
                    "array of shape {:?} has {n} elements, expected 1 or the horizon {horizon}",
                    a.shape
                )));
            }
            a.to_f32()?.first().copied().ok_or_else(|| ReplyError::Cognitive("empty array".into()))?
        }
        other => return Err(ReplyError::Cognitive(format!("is a {}, expected a float or an array", other.kind()))),
    };
    if !v.is_finite() {
        return Err(ReplyError::Cognitive(format!("is {v}, expected a finite value")));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numpy::NdArray;

    fn chunk(h: usize, d: usize) -> Vec<f32> {
        (0..h * d).map(|i| i as f32 * 0.5).collect()
    }

    fn reply_with(actions: Field) -> Message {
        let mut m = Message::new();
        m.insert(ACTIONS_KEY, actions);
        m
    }

    #[test]
    fn accepts_a_chunk_and_its_extras() {
        let mut m = reply_with(NdArray::from_f32(vec![30, 29], &chunk(30, 29)).into());
        m.insert(COGNITIVE_KEY, 0.75);
        m.insert(REQUEST_ID_KEY, 12i64);
        let mut st = Message::new();
        st.insert(INFER_MS_KEY, 40.0);
        m.insert(SERVER_TIMING_KEY, st);
        let r = Reply::from_message(m.clone(), 29).expect("valid");
        assert_eq!(r.horizon(), 30);
        assert_eq!(r.actions[1][0], 14.5);
        assert_eq!(r.cognitive, Some(0.75));
        assert_eq!(r.request_id, Some(12));
        assert_eq!(r.infer_ms, Some(40.0), "server_timing when policy_timing is absent");
        let mut pt = Message::new();
        pt.insert(INFER_MS_KEY, 35i64);
        m.insert(POLICY_TIMING_KEY, pt);
        assert_eq!(Reply::from_message(m, 29).expect("valid").infer_ms, Some(35.0), "policy_timing first");
    }

    #[test]
    fn accepts_f64_actions() {
        let data = chunk(2, 3).iter().flat_map(|&v| f64::from(v).to_le_bytes()).collect();
        let a = NdArray::new(Dtype::F64, vec![2, 3], data).expect("valid");
        let r = Reply::from_message(reply_with(a.into()), 3).expect("valid");
        assert_eq!(r.actions, vec![vec![0.0, 0.5, 1.0], vec![1.5, 2.0, 2.5]]);
    }

    #[test]
    fn cognitive_as_array() {
        for shape in [vec![1], vec![4], vec![4, 1]] {
            let n = shape.iter().product::<usize>();
            let mut m = reply_with(NdArray::from_f32(vec![4, 2], &chunk(4, 2)).into());
            let vals: Vec<f32> = (0..n).map(|i| 0.25 + i as f32).collect();
            m.insert(COGNITIVE_KEY, NdArray::from_f32(shape.clone(), &vals));
            assert_eq!(Reply::from_message(m, 2).expect("valid").cognitive, Some(0.25), "{shape:?}");
        }
        let mut m = reply_with(NdArray::from_f32(vec![4, 2], &chunk(4, 2)).into());
        m.insert(COGNITIVE_KEY, NdArray::from_f32(vec![3], &[1.0, 2.0, 3.0]));
        let err = Reply::from_message(m.clone(), 2).expect_err("3 is neither 1 nor the horizon");
        assert!(err.to_string().contains("expected 1 or the horizon 4"), "{err}");
        m.insert(COGNITIVE_KEY, "high");
        assert!(matches!(Reply::from_message(m.clone(), 2), Err(ReplyError::Cognitive(_))));
        m.insert(COGNITIVE_KEY, f64::NAN);
        assert!(matches!(Reply::from_message(m, 2), Err(ReplyError::Cognitive(_))));
    }

    #[test]
    fn wrong_dim_says_what_was_expected() {
        let m = reply_with(NdArray::from_f32(vec![30, 7], &chunk(30, 7)).into());
        let err = Reply::from_message(m, 29).expect_err("wrong width");
        assert_eq!(err, ReplyError::ActionsShape { shape: vec![30, 7], action_dim: 29 });
        assert_eq!(err.to_string(), "reply \"actions\" has shape [30, 7], expected [horizon >= 1, 29]");
        let empty = reply_with(NdArray::from_f32(vec![1, 0], &[]).into());
        assert!(
            matches!(Reply::from_message(empty, 0), Err(ReplyError::ActionsShape { .. })),
            "width 0 is never valid"
        );
        for shape in [vec![29], vec![0, 29], vec![1, 29, 1]] {
            let n = shape.iter().product::<usize>();
            let m = reply_with(NdArray::from_f32(shape.clone(), &chunk(n, 1)).into());
            assert!(matches!(Reply::from_message(m, 29), Err(ReplyError::ActionsShape { .. })), "{shape:?}");
        }
    }

    #[test]
    fn nan_says_where() {
        let mut v = chunk(3, 4);
        v[2 * 4 + 1] = f32::NAN;
        let err = Reply::from_message(reply_with(NdArray::from_f32(vec![3, 4], &v).into()), 4).expect_err("NaN");
        assert!(matches!(err, ReplyError::NonFinite { step: 2, joint: 1, .. }), "{err:?}");
        assert_eq!(err.to_string(), "reply \"actions\"[2][1] is NaN (every action must be finite)");
        // An f64 beyond f32 range would become inf on the robot side: refused too.
        let data = [1e300f64, 0.0].iter().flat_map(|x| x.to_le_bytes()).collect();
        let a = NdArray::new(Dtype::F64, vec![1, 2], data).expect("valid");
        assert!(matches!(
            Reply::from_message(reply_with(a.into()), 2),
            Err(ReplyError::NonFinite { step: 0, joint: 0, .. })
        ));
    }

    #[test]
    fn missing_or_mistyped_actions() {
        let mut m = Message::new();
        m.insert("action", NdArray::from_f32(vec![1, 2], &[0.0, 0.0]));
        let err = Reply::from_message(m, 2).expect_err("missing");
        assert_eq!(err.to_string(), "reply has no \"actions\" field (keys: [\"action\"])");
        let err = Reply::from_message(reply_with("x".into()), 2).expect_err("not an array");
        assert!(err.to_string().contains("is a str, expected an ndarray [horizon, 2]"), "{err}");
        let ints = NdArray::new(Dtype::I64, vec![1, 1], 5i64.to_le_bytes().to_vec()).expect("valid");
        let err = Reply::from_message(reply_with(ints.into()), 1).expect_err("ints");
        assert_eq!(err, ReplyError::ActionsDtype { dtype: "<i8" });
        let mut m = reply_with(NdArray::from_f32(vec![1, 1], &[0.0]).into());
        m.insert(REQUEST_ID_KEY, "7");
        assert!(matches!(Reply::from_message(m, 1), Err(ReplyError::RequestId(_))));
    }
}
