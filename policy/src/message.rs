//! One protocol message (an observation, a reply or the metadata): a str-keyed msgpack map
//! whose values are typed enough to use without matching on raw msgpack every time.

use std::collections::BTreeMap;

use rmpv::Value;

use crate::numpy::{self, CodecError, NdArray};

/// One value of a message. Arrays and numpy scalars are decoded from their msgpack-numpy
/// form; anything without a natural typed form stays as msgpack so it survives a round trip.
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    /// A numpy array (images, states, actions).
    Array(NdArray),
    /// A str (e.g. the `prompt`).
    Text(String),
    /// An int, or a numpy integer scalar.
    Int(i64),
    /// A float, or a numpy float scalar.
    Float(f64),
    /// A bool, or a numpy bool scalar.
    Bool(bool),
    /// A nested str-keyed map (e.g. `policy_timing`).
    Map(Message),
    /// Anything else (nil, lists, bin, ints beyond i64, maps with non-str keys), kept as is.
    Other(Value),
}

impl Field {
    /// Reads one value, recognising msgpack-numpy arrays and scalars.
    pub fn from_value(v: Value) -> Result<Field, CodecError> {
        if let Some(a) = numpy::decode_array(&v) {
            return a.map(Field::Array);
        }
        if let Some(g) = numpy::decode_generic(&v) {
            return Ok(match Field::from_value(g?)? {
                Field::Map(_) => Field::Other(v),
                f => f,
            });
        }
        Ok(match v {
            Value::Boolean(b) => Field::Bool(b),
            Value::Integer(i) => match i.as_i64() {
                Some(i) => Field::Int(i),
                None => Field::Other(v),
            },
            Value::F32(f) => Field::Float(f64::from(f)),
            Value::F64(f) => Field::Float(f),
            Value::String(s) => match s.as_str() {
                Some(t) => Field::Text(t.to_string()),
                None => Field::Other(Value::String(s)),
            },
            Value::Map(entries) if entries.iter().all(|(k, _)| k.as_str().is_some()) => {
                Field::Map(Message::from_entries(entries)?)
            }
            other => Field::Other(other),
        })
    }

    /// The msgpack form, with arrays in msgpack-numpy encoding.
    pub fn to_value(&self) -> Value {
        match self {
            Field::Array(a) => numpy::encode_array(a),
            Field::Text(s) => Value::from(s.as_str()),
            Field::Int(i) => Value::from(*i),
            Field::Float(f) => Value::F64(*f),
            Field::Bool(b) => Value::Boolean(*b),
            Field::Map(m) => m.to_value(),
            Field::Other(v) => v.clone(),
        }
    }

    /// The value as f64 when it is a number (int or float), e.g. timing fields that Python
    /// sends as either.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Field::Float(f) => Some(*f),
            Field::Int(i) => Some(*i as f64),
            _ => None,
        }
    }

    /// A short name of the variant, for error messages.
    pub fn kind(&self) -> String {
        match self {
            Field::Array(a) => format!("ndarray {} {:?}", a.dtype.as_str(), a.shape),
            Field::Text(_) => "str".into(),
            Field::Int(_) => "int".into(),
            Field::Float(_) => "float".into(),
            Field::Bool(_) => "bool".into(),
            Field::Map(_) => "map".into(),
            Field::Other(v) => numpy::kind(v).into(),
        }
    }
}

impl From<NdArray> for Field {
    fn from(a: NdArray) -> Self {
        Field::Array(a)
    }
}
impl From<&str> for Field {
    fn from(s: &str) -> Self {
        Field::Text(s.to_string())
    }
}
impl From<String> for Field {
    fn from(s: String) -> Self {
        Field::Text(s)
    }
}
impl From<i64> for Field {
    fn from(i: i64) -> Self {
        Field::Int(i)
    }
}
impl From<f64> for Field {
    fn from(f: f64) -> Self {
        Field::Float(f)
    }
}
impl From<bool> for Field {
    fn from(b: bool) -> Self {
        Field::Bool(b)
    }
}
impl From<Message> for Field {
    fn from(m: Message) -> Self {
        Field::Map(m)
    }
}

/// A protocol message: a str-keyed map at the top level, sorted by key so its encoding is
/// deterministic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Message(pub BTreeMap<String, Field>);

impl Message {
    /// An empty message (openpi's usual metadata).
    pub fn new() -> Self {
        Message::default()
    }

    /// Encodes to msgpack bytes, as one websocket binary frame carries them.
    ///
    /// Written straight into one buffer sized for the arrays' bytes (no intermediate value
    /// tree, array data copied once): observations carry several images, and every copy of
    /// them costs per request. The bytes are those [`Message::to_value`] would encode to.
    pub fn to_msgpack(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.payload_bytes() + 1024);
        write_message(&mut out, self);
        out
    }

    /// Array bytes in the message, nested maps included.
    fn payload_bytes(&self) -> usize {
        self.0
            .values()
            .map(|f| match f {
                Field::Array(a) => a.data.len(),
                Field::Map(m) => m.payload_bytes(),
                _ => 0,
            })
            .sum()
    }

    /// Decodes one frame's bytes: exactly one msgpack map with str keys.
    pub fn from_msgpack(bytes: &[u8]) -> Result<Self, CodecError> {
        let mut rest = bytes;
        let value = rmpv::decode::read_value(&mut rest).map_err(|e| CodecError::Msgpack(e.to_string()))?;
        if !rest.is_empty() {
            return Err(CodecError::Msgpack(format!("{} trailing bytes after the message", rest.len())));
        }
        Message::from_value(value)
    }

    /// Reads an already-decoded msgpack value as a message.
    pub fn from_value(v: Value) -> Result<Self, CodecError> {
        match v {
            Value::Map(entries) => Message::from_entries(entries),
            other => Err(CodecError::NotAMap(numpy::kind(&other).to_string())),
        }
    }

    fn from_entries(entries: Vec<(Value, Value)>) -> Result<Self, CodecError> {
        let mut map = BTreeMap::new();
        for (k, v) in entries {
            let key = match k {
                Value::String(s) => s.into_str().ok_or_else(|| CodecError::Key("invalid UTF-8".into()))?,
                other => return Err(CodecError::Key(format!("{other}"))),
            };
            map.insert(key, Field::from_value(v)?);
        }
        Ok(Message(map))
    }

    /// The msgpack map this message encodes to.
    pub fn to_value(&self) -> Value {
        Value::Map(self.0.iter().map(|(k, v)| (Value::from(k.as_str()), v.to_value())).collect())
    }

    /// The field under `key`.
    pub fn get(&self, key: &str) -> Option<&Field> {
        self.0.get(key)
    }

    /// Sets a field, returning the one it replaced.
    pub fn insert(&mut self, key: impl Into<String>, value: impl Into<Field>) -> Option<Field> {
        self.0.insert(key.into(), value.into())
    }

    /// Removes a field, returning it.
    pub fn remove(&mut self, key: &str) -> Option<Field> {
        self.0.remove(key)
    }

    /// The nested map under `key`, if that field is one.
    pub fn get_map(&self, key: &str) -> Option<&Message> {
        match self.0.get(key) {
            Some(Field::Map(m)) => Some(m),
            _ => None,
        }
    }

    /// Whether the message has no fields.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The keys, sorted: for error messages that say what a peer did send.
    pub fn keys(&self) -> Vec<String> {
        self.0.keys().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex")).collect()
    }

    #[test]
    fn round_trip_of_an_observation() {
        let mut obs = Message::new();
        obs.insert("observation/image", NdArray::from_u8(vec![224, 224, 3], vec![7; 224 * 224 * 3]));
        obs.insert("observation/state", NdArray::from_f32(vec![1, 29], &[0.5; 29]));
        obs.insert("prompt", "pick up the cup");
        obs.insert("asa/request_id", 3i64);
        obs.insert("flag", true);
        obs.insert("t", 1.25);
        let mut timing = Message::new();
        timing.insert("infer_ms", 12.5);
        obs.insert("policy_timing", timing);
        obs.insert("nothing", Field::Other(Value::Nil));
        let back = Message::from_msgpack(&obs.to_msgpack()).expect("decodes");
        assert_eq!(back, obs);
        assert_eq!(back.get_map("policy_timing").and_then(|m| m.get("infer_ms")).and_then(Field::as_f64), Some(12.5));
    }

    /// `msgpack_numpy.packb({'x': np.float32(0.5), 'n': np.int64(7), 'b': np.bool_(True)})`.
    #[test]
    fn numpy_scalars_decode_to_plain_fields() {
        let py = hex(concat!(
            "83a17883c40d5f5f6e7067656e657269635f5fc3c40464617461cb3fe0000000000000c4056474797065a33c6634",
            "a16e83c40d5f5f6e7067656e657269635f5fc3c4046461746107c4056474797065a33c6938",
            "a16283c40d5f5f6e7067656e657269635f5fc3c40464617461c3c4056474797065a37c6231"
        ));
        let m = Message::from_msgpack(&py).expect("decodes");
        assert_eq!(m.get("x"), Some(&Field::Float(0.5)));
        assert_eq!(m.get("n"), Some(&Field::Int(7)));
        assert_eq!(m.get("b"), Some(&Field::Bool(true)));
    }

    #[test]
    fn rejects_what_is_not_a_message() {
        assert!(matches!(Message::from_msgpack(&[0x93, 1, 2, 3]), Err(CodecError::NotAMap(_))));
        assert!(matches!(Message::from_msgpack(&[0x81, 0x01, 0x02]), Err(CodecError::Key(_))));
        assert!(matches!(Message::from_msgpack(&[0x80, 0x80]), Err(CodecError::Msgpack(_))));
        assert!(matches!(Message::from_msgpack(&[0x81]), Err(CodecError::Msgpack(_))));
        assert!(matches!(Message::from_msgpack(&[]), Err(CodecError::Msgpack(_))));
    }

    #[test]
    fn maps_with_bin_keys_that_are_not_numpy_stay_raw() {
        let v = Value::Map(vec![(Value::from("k"), Value::Map(vec![(Value::Binary(b"x".to_vec()), Value::from(1))]))]);
        let m = Message::from_value(v.clone()).expect("decodes");
        assert!(matches!(m.get("k"), Some(Field::Other(_))));
        assert_eq!(m.to_value(), v);
    }
}

// Writing into a Vec cannot fail (rmp's only error source is the writer): results ignored.
fn write_message(out: &mut Vec<u8>, m: &Message) {
    let _ = rmp::encode::write_map_len(out, m.0.len() as u32);
    for (k, v) in &m.0 {
        let _ = rmp::encode::write_str(out, k);
        write_field(out, v);
    }
}

fn write_field(out: &mut Vec<u8>, f: &Field) {
    match f {
        Field::Array(a) => {
            // The key order of `numpy::encode_array` (openpi_client's pack_array).
            let _ = rmp::encode::write_map_len(out, 4);
            let _ = rmp::encode::write_bin(out, crate::numpy::NDARRAY_KEY);
            let _ = rmp::encode::write_bool(out, true);
            let _ = rmp::encode::write_bin(out, b"data");
            let _ = rmp::encode::write_bin(out, &a.data);
            let _ = rmp::encode::write_bin(out, b"dtype");
            let _ = rmp::encode::write_str(out, a.dtype.as_str());
            let _ = rmp::encode::write_bin(out, b"shape");
            let _ = rmp::encode::write_array_len(out, a.shape.len() as u32);
            for &d in &a.shape {
                let _ = rmp::encode::write_uint(out, d as u64);
            }
        }
        Field::Text(s) => {
            let _ = rmp::encode::write_str(out, s);
        }
        Field::Int(i) => {
            let _ = rmpv::encode::write_value(out, &Value::from(*i));
        }
        Field::Float(x) => {
            let _ = rmp::encode::write_f64(out, *x);
        }
        Field::Bool(b) => {
            let _ = rmp::encode::write_bool(out, *b);
        }
        Field::Map(m) => write_message(out, m),
        Field::Other(v) => {
            let _ = rmpv::encode::write_value(out, v);
        }
    }
}

#[cfg(test)]
mod direct_write_tests {
    use super::*;
    use crate::NdArray;

    #[test]
    fn the_direct_writer_writes_the_bytes_of_the_value_tree() {
        let mut inner = Message::new();
        inner.insert("infer_ms", 1.5);
        let mut m = Message::new();
        m.insert("image", NdArray::from_u8(vec![2, 2, 3], (0..12).collect()));
        m.insert("state", NdArray::from_f32(vec![3], &[1.0, -2.0, 0.5]));
        m.insert("prompt", "pick");
        m.insert("step", -7i64);
        m.insert("big", 300i64);
        m.insert("ok", true);
        m.insert("timing", inner);
        let mut tree = Vec::new();
        rmpv::encode::write_value(&mut tree, &m.to_value()).expect("encode");
        assert_eq!(m.to_msgpack(), tree);
        assert_eq!(Message::from_msgpack(&m.to_msgpack()).expect("decode"), m);
    }
}
