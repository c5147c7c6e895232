//! The envelope `{ts?, etype, key?, value?, probe?}` and the dispatch of `value` by etype.
//!
//! Clients send `etype` before `value`, so `value` is normally read in the same walk, for its
//! kind; when it comes first it is skipped and read again once the etype is known.

use super::wire::{Cursor, First, Item, Wire};
use super::{ClientEvent, controller, hand, head};

/// The events the teleop server reads; any other etype is ignored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Init,
    HeadMove,
    CameraMove,
    ControllerMove,
    HandMove,
}

impl Kind {
    fn of(etype: &[u8]) -> Option<Kind> {
        Some(match etype {
            b"INIT" => Kind::Init,
            b"HEAD_MOVE" => Kind::HeadMove,
            b"CAMERA_MOVE" => Kind::CameraMove,
            b"CONTROLLER_MOVE" => Kind::ControllerMove,
            b"HAND_MOVE" => Kind::HandMove,
            _ => return None,
        })
    }

    fn etype(self) -> &'static str {
        match self {
            Kind::Init => "INIT",
            Kind::HeadMove => "HEAD_MOVE",
            Kind::CameraMove => "CAMERA_MOVE",
            Kind::ControllerMove => "CONTROLLER_MOVE",
            Kind::HandMove => "HAND_MOVE",
        }
    }
}

/// The top-level fields, each as its first occurrence left it.
pub struct Envelope<'a> {
    /// `None` when absent or not a UTF-8 string.
    pub etype: Option<&'a str>,
    pub ts: Option<Item<'a>>,
    pub probe: Option<Item<'a>>,
    /// For a known etype, whether its event was written (or why its value is malformed);
    /// `None` for other etypes.
    pub event: Option<Result<(), String>>,
}

/// Where the first `value` stands in the walk.
enum Value {
    Unseen,
    /// Read before the etype was known: its position in the frame.
    Deferred(usize),
    Read(Result<(), String>),
    /// Not needed: the etype is unknown or not a string.
    Skipped,
}

/// Reads the whole root value, the event into `out`; `Ok(None)` when it is not a map.
pub fn read<'a>(frame: &'a [u8], cur: &mut Cursor<'a>, out: &mut ClientEvent) -> Wire<Option<Envelope<'a>>> {
    let root = cur.head(0)?;
    let Item::Map(n) = root else {
        cur.finish(&root, 0)?;
        return Ok(None);
    };
    let (mut etype, mut ts, mut probe) = (First::default(), First::default(), First::default());
    let mut value = Value::Unseen;
    cur.entries(n, 0, |key, cur| match key {
        Some(b"etype") => etype.read(cur, 1, |cur, l| cur.leaf(l)),
        Some(b"ts") => ts.read(cur, 1, |cur, l| cur.leaf(l)),
        Some(b"probe") => probe.read(cur, 1, |cur, l| cur.leaf(l)),
        Some(b"value") if matches!(value, Value::Unseen) => {
            value = match &etype.0 {
                None => Value::Deferred(cur.pos()),
                Some(Item::Str(s)) => match Kind::of(s) {
                    Some(kind) => Value::Read(body(kind, cur, 1, out)?),
                    None => Value::Skipped,
                },
                Some(_) => Value::Skipped,
            };
            match value {
                Value::Read(_) => Ok(()),
                _ => cur.skip(1),
            }
        }
        _ => cur.skip(1),
    })?;
    // Known etypes are ASCII literals: only the others need checking for UTF-8.
    let (etype, kind) = match etype.0 {
        Some(Item::Str(s)) => match Kind::of(s) {
            Some(kind) => (Some(kind.etype()), Some(kind)),
            None => (std::str::from_utf8(s).ok(), None),
        },
        _ => (None, None),
    };
    let event = match (kind, value) {
        (None, _) => None,
        (Some(_), Value::Read(event)) => Some(event),
        (Some(kind), Value::Deferred(at)) => Some(body(kind, &mut Cursor::at(frame, at), 1, out)?),
        (Some(kind), Value::Unseen | Value::Skipped) => Some(without_value(kind, out)),
    };
    let absent = |i: Option<Item<'a>>| i.filter(|i| !i.is_absent());
    Ok(Some(Envelope { etype, ts: absent(ts.0), probe: absent(probe.0), event }))
}

/// The event of `kind` from the value at `level` (consumed whole), written into `out`.
fn body(kind: Kind, cur: &mut Cursor<'_>, level: u32, out: &mut ClientEvent) -> Wire<Result<(), String>> {
    let value = cur.head(level)?;
    let Item::Map(n) = value else {
        cur.finish(&value, level)?;
        return Ok(without_value(kind, out));
    };
    match kind {
        Kind::Init => {
            *out = init(cur, n, level)?;
            Ok(Ok(()))
        }
        Kind::HeadMove => head::head_move(cur, n, level, out),
        Kind::CameraMove => head::camera_move(cur, n, level, out),
        Kind::ControllerMove => controller::event(cur, n, level, out),
        Kind::HandMove => hand::event(cur, n, level, out),
    }
}

/// Old clients send a bare INIT; every other kind needs a value map.
fn without_value(kind: Kind, out: &mut ClientEvent) -> Result<(), String> {
    match kind {
        Kind::Init => {
            *out = ClientEvent::Init { client: None, version: None };
            Ok(())
        }
        _ => Err("value is not a map".into()),
    }
}

/// INIT of 0.0.98+: `{client, pkgVersion, ...}`.
fn init(cur: &mut Cursor<'_>, n: u32, level: u32) -> Wire<ClientEvent> {
    let (mut client, mut version) = (First::default(), First::default());
    let text = |cur: &mut Cursor<'_>, l| {
        Ok(match cur.leaf(l)? {
            Item::Str(s) => std::str::from_utf8(s).ok().map(str::to_owned),
            _ => None,
        })
    };
    cur.entries(n, level, |key, cur| match key {
        Some(b"client") => client.read(cur, level + 1, text),
        Some(b"pkgVersion") => version.read(cur, level + 1, text),
        _ => cur.skip(level + 1),
    })?;
    Ok(ClientEvent::Init { client: client.0.flatten(), version: version.0.flatten() })
}
