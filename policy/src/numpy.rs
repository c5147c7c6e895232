//! The msgpack-numpy codec openpi uses (`openpi_client.msgpack_numpy`), over [`rmpv::Value`].
//!
//! An array travels as a map whose keys are msgpack **bin** (Python `bytes`), not str:
//! `{b"__ndarray__": true, b"data": <raw C-order bytes>, b"dtype": "<f4", b"shape": [..]}`,
//! with `dtype` numpy's `dtype.str`. A numpy scalar travels as
//! `{b"__npgeneric__": true, b"data": <value>, b"dtype": ...}`. A decoder that looks for str
//! keys silently sees a plain map instead of an array, so recognition here is by bin key only.

use rmpv::Value;

/// The ndarray marker key (bin): present on every encoded array.
pub const NDARRAY_KEY: &[u8] = b"__ndarray__";
/// The numpy scalar marker key (bin): present on every encoded `np.generic`.
pub const NPGENERIC_KEY: &[u8] = b"__npgeneric__";
const DATA_KEY: &[u8] = b"data";
const DTYPE_KEY: &[u8] = b"dtype";
const SHAPE_KEY: &[u8] = b"shape";

/// Why bytes or a value could not be read as (or written from) the openpi message format.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CodecError {
    /// The bytes are not one complete msgpack value.
    #[error("invalid msgpack: {0}")]
    Msgpack(String),
    /// A message must be a msgpack map at the top level.
    #[error("expected a msgpack map at the top level, found {0}")]
    NotAMap(String),
    /// Message keys must be UTF-8 str (openpi observation and reply keys are).
    #[error("message key is not a str: {0}")]
    Key(String),
    /// A dtype this codec does not handle (big-endian, bool, complex, str, ...).
    #[error("unsupported numpy dtype {0:?} (supported: |u1, <i4, <i8, <f4, <f8)")]
    Dtype(String),
    /// An ndarray map lacks a field or has one of the wrong msgpack type.
    #[error("ndarray field {field}: {reason}")]
    Field {
        /// Which field (`data`, `dtype`, `shape`).
        field: &'static str,
        /// What was wrong with it.
        reason: String,
    },
    /// The raw bytes do not hold exactly `prod(shape) * itemsize` bytes.
    #[error("ndarray of shape {shape:?} and dtype {dtype} needs {expected} data bytes, got {got}")]
    Length {
        /// The declared shape.
        shape: Vec<usize>,
        /// The declared dtype (numpy's `dtype.str`).
        dtype: &'static str,
        /// `prod(shape) * itemsize`.
        expected: usize,
        /// The data length actually present.
        got: usize,
    },
    /// The shape's element count overflows `usize`.
    #[error("ndarray shape {0:?} is too large")]
    ShapeOverflow(Vec<usize>),
}

/// The element types the policy protocol carries: camera images (u8), states and actions
/// (f32, sometimes f64 from numpy defaults), and integer counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dtype {
    /// `|u1`: images.
    U8,
    /// `<f4`: states and actions.
    F32,
    /// `<f8`: numpy's default float, common in hand-written policies.
    F64,
    /// `<i8`: numpy's default int.
    I64,
    /// `<i4`.
    I32,
}

impl Dtype {
    /// numpy's `dtype.str` for this type, the exact string openpi puts on the wire.
    pub fn as_str(self) -> &'static str {
        match self {
            Dtype::U8 => "|u1",
            Dtype::F32 => "<f4",
            Dtype::F64 => "<f8",
            Dtype::I64 => "<i8",
            Dtype::I32 => "<i4",
        }
    }

    /// Reads a numpy dtype string. Besides `dtype.str` it accepts the equivalent spellings
    /// `np.dtype()` itself accepts for little-endian data (`u1`, `<u1`, `f4`, `=f4`,
    /// `float32`, ...), since hand-written peers send those too. Big-endian is refused.
    pub fn parse(s: &str) -> Option<Self> {
        let body = match s.as_bytes().first() {
            Some(b'<' | b'|' | b'=') => &s[1..],
            _ => s,
        };
        match body {
            "u1" | "B" | "uint8" => Some(Dtype::U8),
            "f4" | "f" | "float32" => Some(Dtype::F32),
            "f8" | "d" | "float64" => Some(Dtype::F64),
            "i8" | "q" | "int64" => Some(Dtype::I64),
            "i4" | "i" | "int32" => Some(Dtype::I32),
            _ => None,
        }
    }

    /// Bytes per element (numpy's `itemsize`).
    pub fn size(self) -> usize {
        match self {
            Dtype::U8 => 1,
            Dtype::F32 | Dtype::I32 => 4,
            Dtype::F64 | Dtype::I64 => 8,
        }
    }
}

/// A numpy array as it travels: dtype, shape and the raw little-endian C-order bytes. Kept
/// as bytes so images pass through without a per-pixel copy into a typed vector.
#[derive(Debug, Clone, PartialEq)]
pub struct NdArray {
    /// Element type.
    pub dtype: Dtype,
    /// Dimensions, outermost first (C order).
    pub shape: Vec<usize>,
    /// `prod(shape) * dtype.size()` bytes, little-endian, C order.
    pub data: Vec<u8>,
}

impl NdArray {
    /// A checked constructor for arrays assembled from parts (e.g. a buffer from a camera):
    /// the data length must match the shape.
    pub fn new(dtype: Dtype, shape: Vec<usize>, data: Vec<u8>) -> Result<Self, CodecError> {
        let a = NdArray { dtype, shape, data };
        a.check()?;
        Ok(a)
    }

    /// An f32 array (states, actions). `shape` must multiply out to `v.len()`; a mismatch is
    /// a programming error, caught by a debug assertion here and by [`NdArray::check`] or any
    /// peer's decoder otherwise.
    pub fn from_f32(shape: Vec<usize>, v: &[f32]) -> Self {
        debug_assert_eq!(element_count(&shape), Some(v.len()), "shape {shape:?} does not hold {} values", v.len());
        let data = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        NdArray { dtype: Dtype::F32, shape, data }
    }

    /// A u8 array (images, HWC). Same shape contract as [`NdArray::from_f32`]; the bytes are
    /// moved, not copied.
    pub fn from_u8(shape: Vec<usize>, v: Vec<u8>) -> Self {
        debug_assert_eq!(element_count(&shape), Some(v.len()), "shape {shape:?} does not hold {} bytes", v.len());
        NdArray { dtype: Dtype::U8, shape, data: v }
    }

    /// Number of elements (`prod(shape)`; 1 for a 0-d array). Saturates on overflow, which
    /// [`NdArray::check`] reports.
    pub fn len(&self) -> usize {
        element_count(&self.shape).unwrap_or(usize::MAX)
    }

    /// Whether the array has no elements (some dimension is 0).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Verifies `data.len() == prod(shape) * itemsize`: the fields are public, so anything
    /// that reads the bytes checks first instead of trusting them.
    pub fn check(&self) -> Result<(), CodecError> {
        let expected = element_count(&self.shape)
            .and_then(|n| n.checked_mul(self.dtype.size()))
            .ok_or_else(|| CodecError::ShapeOverflow(self.shape.clone()))?;
        if expected != self.data.len() {
            return Err(CodecError::Length {
                shape: self.shape.clone(),
                dtype: self.dtype.as_str(),
                expected,
                got: self.data.len(),
            });
        }
        Ok(())
    }

    /// The elements as f32, converting from any supported dtype: policies reply in f32 or
    /// f64 and the robot side wants one type. f64 values outside f32 range become ±inf, which
    /// callers that need finite values check for.
    pub fn to_f32(&self) -> Result<Vec<f32>, CodecError> {
        self.check()?;
        let d = &self.data;
        Ok(match self.dtype {
            Dtype::U8 => d.iter().map(|&b| f32::from(b)).collect(),
            Dtype::F32 => d.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect(),
            Dtype::F64 => d
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) as f32)
                .collect(),
            Dtype::I64 => d
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) as f32)
                .collect(),
            Dtype::I32 => d.chunks_exact(4).map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f32).collect(),
        })
    }
}

/// `prod(shape)`, or None on overflow.
fn element_count(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d))
}

/// Encodes an array the way `openpi_client.msgpack_numpy.pack_array` does, key order
/// included, so the bytes match Python's.
pub fn encode_array(a: &NdArray) -> Value {
    let shape = a.shape.iter().map(|&d| Value::from(d as u64)).collect();
    Value::Map(vec![
        (Value::Binary(NDARRAY_KEY.to_vec()), Value::Boolean(true)),
        (Value::Binary(DATA_KEY.to_vec()), Value::Binary(a.data.clone())),
        (Value::Binary(DTYPE_KEY.to_vec()), Value::from(a.dtype.as_str())),
        (Value::Binary(SHAPE_KEY.to_vec()), Value::Array(shape)),
    ])
}

/// Looks up a bin key in a msgpack map.
fn bin_field<'a>(map: &'a [(Value, Value)], key: &[u8]) -> Option<&'a Value> {
    map.iter().find(|(k, _)| matches!(k, Value::Binary(b) if b == key)).map(|(_, v)| v)
}

/// Decodes an encoded array. `None`: the value is not an ndarray map (no bin `__ndarray__`
/// key; a str-keyed look-alike is deliberately not one, as in Python). `Some(Err)`: it claims
/// to be one but is malformed, e.g. its data length does not match `prod(shape) * itemsize`.
pub fn decode_array(v: &Value) -> Option<Result<NdArray, CodecError>> {
    let Value::Map(map) = v else { return None };
    bin_field(map, NDARRAY_KEY)?;
    Some(decode_array_fields(map))
}

fn decode_array_fields(map: &[(Value, Value)]) -> Result<NdArray, CodecError> {
    let field_err = |field: &'static str, reason: &str| CodecError::Field { field, reason: reason.to_string() };
    let data = match bin_field(map, DATA_KEY) {
        Some(Value::Binary(b)) => b.clone(),
        Some(other) => return Err(field_err("data", &format!("expected bin, found {}", kind(other)))),
        None => return Err(field_err("data", "missing")),
    };
    let dtype_str = match bin_field(map, DTYPE_KEY) {
        Some(Value::String(s)) => s.as_str().ok_or_else(|| field_err("dtype", "not UTF-8"))?.to_string(),
        Some(Value::Binary(b)) => String::from_utf8_lossy(b).into_owned(),
        Some(other) => return Err(field_err("dtype", &format!("expected str, found {}", kind(other)))),
        None => return Err(field_err("dtype", "missing")),
    };
    let dtype = Dtype::parse(&dtype_str).ok_or(CodecError::Dtype(dtype_str))?;
    let shape = match bin_field(map, SHAPE_KEY) {
        Some(Value::Array(dims)) => dims
            .iter()
            .map(|d| d.as_u64().and_then(|d| usize::try_from(d).ok()))
            .collect::<Option<Vec<usize>>>()
            .ok_or_else(|| field_err("shape", "dimensions must be non-negative integers"))?,
        Some(other) => return Err(field_err("shape", &format!("expected an array, found {}", kind(other)))),
        None => return Err(field_err("shape", "missing")),
    };
    NdArray::new(dtype, shape, data)
}

/// Decodes an encoded numpy scalar to its plain msgpack value (`obj.item()` on the Python
/// side: int, float, bool or str). `None`: not an npgeneric map (no bin `__npgeneric__` key).
pub fn decode_generic(v: &Value) -> Option<Result<Value, CodecError>> {
    let Value::Map(map) = v else { return None };
    bin_field(map, NPGENERIC_KEY)?;
    Some(match bin_field(map, DATA_KEY) {
        Some(data) => Ok(data.clone()),
        None => Err(CodecError::Field { field: "data", reason: "missing".to_string() }),
    })
}

/// A short name of a value's msgpack type, for error messages.
pub(crate) fn kind(v: &Value) -> &'static str {
    match v {
        Value::Nil => "nil",
        Value::Boolean(_) => "bool",
        Value::Integer(_) => "int",
        Value::F32(_) | Value::F64(_) => "float",
        Value::String(_) => "str",
        Value::Binary(_) => "bin",
        Value::Array(_) => "array",
        Value::Map(_) => "map",
        Value::Ext(..) => "ext",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn to_bytes(v: &Value) -> Vec<u8> {
        let mut out = Vec::new();
        rmpv::encode::write_value(&mut out, v).expect("write to a Vec");
        out
    }

    fn from_bytes(b: &[u8]) -> Value {
        rmpv::decode::read_value(&mut &b[..]).expect("valid msgpack")
    }

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex")).collect()
    }

    fn round_trip(a: &NdArray) -> NdArray {
        let bytes = to_bytes(&encode_array(a));
        decode_array(&from_bytes(&bytes)).expect("recognised").expect("valid")
    }

    #[test]
    fn dtype_strings_round_trip() {
        for d in [Dtype::U8, Dtype::F32, Dtype::F64, Dtype::I64, Dtype::I32] {
            assert_eq!(Dtype::parse(d.as_str()), Some(d));
        }
        assert_eq!(Dtype::parse("float32"), Some(Dtype::F32));
        assert_eq!(Dtype::parse(">f4"), None, "big-endian is refused, not misread");
        assert_eq!(Dtype::parse("|b1"), None);
    }

    #[test]
    fn each_dtype_round_trips() {
        let f32s = NdArray::from_f32(vec![2, 3], &[0.0, 1.5, -2.25, f32::MAX, f32::MIN_POSITIVE, 7.0]);
        let u8s = NdArray::from_u8(vec![2, 2, 3], (0..12).collect());
        let f64s =
            NdArray::new(Dtype::F64, vec![3], [1.0f64, -0.5, 1e300].iter().flat_map(|x| x.to_le_bytes()).collect())
                .expect("valid");
        let i64s =
            NdArray::new(Dtype::I64, vec![1, 2], [-3i64, 1 << 40].iter().flat_map(|x| x.to_le_bytes()).collect())
                .expect("valid");
        let i32s = NdArray::new(Dtype::I32, vec![2], [-7i32, 9].iter().flat_map(|x| x.to_le_bytes()).collect())
            .expect("valid");
        for a in [&f32s, &u8s, &f64s, &i64s, &i32s] {
            assert_eq!(&round_trip(a), a, "{:?}", a.dtype);
        }
        assert_eq!(f32s.to_f32().expect("f32"), vec![0.0, 1.5, -2.25, f32::MAX, f32::MIN_POSITIVE, 7.0]);
        assert_eq!(u8s.to_f32().expect("u8")[11], 11.0);
        assert_eq!(f64s.to_f32().expect("f64")[..2], [1.0, -0.5]);
        assert!(f64s.to_f32().expect("f64")[2].is_infinite(), "out of f32 range becomes inf for the caller to catch");
        assert_eq!(i64s.to_f32().expect("i64"), vec![-3.0, (1u64 << 40) as f32]);
        assert_eq!(i32s.to_f32().expect("i32"), vec![-7.0, 9.0]);
        let scalar = NdArray::from_f32(vec![], &[4.0]);
        assert_eq!(scalar.len(), 1);
        assert_eq!(round_trip(&scalar), scalar);
        let empty = NdArray::from_f32(vec![0, 29], &[]);
        assert!(empty.is_empty());
        assert_eq!(round_trip(&empty), empty);
    }

    /// Bytes from `openpi_client.msgpack_numpy.packb` (numpy 2.4.6, msgpack 1.2.4).
    #[test]
    fn matches_python_bytes() {
        let u8_py =
            hex("84c40b5f5f6e6461727261795f5fc3c40464617461c403010203c4056474797065a37c7531c4057368617065920103");
        let u8_rs = NdArray::from_u8(vec![1, 3], vec![1, 2, 3]);
        assert_eq!(to_bytes(&encode_array(&u8_rs)), u8_py);
        assert_eq!(decode_array(&from_bytes(&u8_py)).expect("ndarray").expect("valid"), u8_rs);

        let f32_py = hex(
            "84c40b5f5f6e6461727261795f5fc3c40464617461c4080000c03f000000c0c4056474797065a33c6634c40573686170659102",
        );
        let f32_rs = NdArray::from_f32(vec![2], &[1.5, -2.0]);
        assert_eq!(to_bytes(&encode_array(&f32_rs)), f32_py);

        // {"n": np.int64(7)}'s value: an npgeneric map.
        let generic = hex("83c40d5f5f6e7067656e657269635f5fc3c4046461746107c4056474797065a33c6938");
        assert_eq!(decode_generic(&from_bytes(&generic)).expect("npgeneric").expect("data"), Value::from(7));
        assert!(decode_array(&from_bytes(&generic)).is_none());
    }

    #[test]
    fn str_keyed_look_alike_is_not_an_array() {
        let fake = Value::Map(vec![
            (Value::from("__ndarray__"), Value::Boolean(true)),
            (Value::from("data"), Value::Binary(vec![1, 2, 3])),
            (Value::from("dtype"), Value::from("|u1")),
            (Value::from("shape"), Value::Array(vec![Value::from(3)])),
        ]);
        assert!(decode_array(&fake).is_none());
        assert!(decode_generic(&fake).is_none());
        assert!(decode_array(&Value::from(3)).is_none());
    }

    #[test]
    fn malformed_arrays_are_errors() {
        let mut a = NdArray::from_f32(vec![2, 2], &[1.0, 2.0, 3.0, 4.0]);
        a.shape = vec![2, 3];
        let err = decode_array(&encode_array(&a)).expect("recognised").expect_err("length mismatch");
        assert_eq!(
            err,
            CodecError::Length { shape: vec![2, 3], dtype: "<f4", expected: 24, got: 16 },
            "message: {err}"
        );
        assert!(err.to_string().contains("needs 24 data bytes, got 16"), "{err}");
        assert!(a.to_f32().is_err());

        let Value::Map(mut map) = encode_array(&NdArray::from_u8(vec![1], vec![0])) else { unreachable!() };
        map[2].1 = Value::from(">f4");
        let err = decode_array(&Value::Map(map.clone())).expect("recognised").expect_err("big-endian");
        assert_eq!(err, CodecError::Dtype(">f4".into()));
        map[2].1 = Value::from("|u1");
        map[3].1 = Value::Array(vec![Value::from(-1)]);
        assert!(matches!(decode_array(&Value::Map(map.clone())), Some(Err(CodecError::Field { field: "shape", .. }))));
        map[3].1 = Value::Array(vec![Value::from(u64::MAX), Value::from(u64::MAX)]);
        assert!(matches!(decode_array(&Value::Map(map.clone())), Some(Err(CodecError::ShapeOverflow(_)))));
        map.remove(1);
        assert!(matches!(decode_array(&Value::Map(map)), Some(Err(CodecError::Field { field: "data", .. }))));
    }
}
