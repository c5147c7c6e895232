//! CONTROLLER_MOVE: `value: {left, right, leftState, rightState}` of every client generation.

use super::pose::{self, PoseField};
use super::wire::{Cursor, First, Item, Wire};
use super::{ClientEvent, Controller, ControllerState, Matrix16};

/// What one side's keys said.
#[derive(Default)]
struct Side {
    pose: First<PoseField>,
    /// Where `pose` was read to.
    matrix: Matrix16,
    /// `None` when the state is not a map, else whether it had entries.
    state_entries: First<Option<bool>>,
    /// Where the state was read to (written in place: returning it through `Result`s costs
    /// store-forwarding stalls worth a third of the decode).
    state: ControllerState,
}

impl Side {
    /// The reference's rule: no pose and no (or an empty) state means no update for that side.
    fn controller(&self, name: &str) -> Result<Option<Controller>, String> {
        let pose = match self.pose.0.flatten() {
            None => None,
            Some(Ok(())) => Some(self.matrix),
            Some(Err(e)) => return Err(format!("{name}: {e}")),
        };
        let entries = self.state_entries.0.flatten();
        if pose.is_none() && entries != Some(true) {
            return Ok(None);
        }
        Ok(Some(Controller { pose, state: if entries.is_some() { self.state } else { ControllerState::default() } }))
    }
}

/// Reads the `n` entries of a CONTROLLER_MOVE value map at `level` into `out`.
pub fn event(cur: &mut Cursor<'_>, n: u32, level: u32, out: &mut ClientEvent) -> Wire<Result<(), String>> {
    let (mut left, mut right) = (Side::default(), Side::default());
    cur.entries(n, level, |key, cur| match key {
        Some(b"left") => left.pose.read(cur, level + 1, |cur, l| pose::field(cur, l, &mut left.matrix)),
        Some(b"right") => right.pose.read(cur, level + 1, |cur, l| pose::field(cur, l, &mut right.matrix)),
        Some(b"leftState") => left.state_entries.read(cur, level + 1, |cur, l| state(cur, l, &mut left.state)),
        Some(b"rightState") => right.state_entries.read(cur, level + 1, |cur, l| state(cur, l, &mut right.state)),
        _ => cur.skip(level + 1),
    })?;
    // Left before right: the first side's error is the one reported.
    let left = match left.controller("left") {
        Ok(c) => c,
        Err(e) => return Ok(Err(e)),
    };
    let right = match right.controller("right") {
        Ok(c) => c,
        Err(e) => return Ok(Err(e)),
    };
    *out = ClientEvent::Controllers { left, right };
    Ok(Ok(()))
}

/// The gamepad state (xr-standard names) into `out`; `None` when it is not a map, else
/// whether it had entries. Unknown keys and wrong types read as released.
fn state(cur: &mut Cursor<'_>, level: u32, out: &mut ControllerState) -> Wire<Option<bool>> {
    let head = cur.head(level)?;
    let Item::Map(n) = head else {
        cur.finish(&head, level)?;
        return Ok(None);
    };
    let (mut trigger, mut squeeze, mut stick_pressed, mut a, mut b) =
        (First::default(), First::default(), First::default(), First::default(), First::default());
    let (mut trigger_value, mut squeeze_value, mut stick) = (First::default(), First::default(), First::default());
    let inner = level + 1;
    cur.entries(n, level, |key, cur| match key {
        Some(b"trigger") => trigger.read(cur, inner, flag),
        Some(b"squeeze") => squeeze.read(cur, inner, flag),
        Some(b"thumbstick") => stick_pressed.read(cur, inner, flag),
        Some(b"aButton") => a.read(cur, inner, flag),
        Some(b"bButton") => b.read(cur, inner, flag),
        Some(b"triggerValue") => trigger_value.read(cur, inner, unit),
        Some(b"squeezeValue") => squeeze_value.read(cur, inner, unit),
        Some(b"thumbstickValue") => stick.read(cur, inner, thumbstick),
        _ => cur.skip(inner),
    })?;
    let get = |f: First<f64>| f.0.unwrap_or(0.0);
    // An analog value when there is one, else a pressed button counts as fully pressed.
    let analog = |value: f64, button: f64| if value > 0.0 { value } else { button };
    *out = ControllerState {
        trigger: analog(get(trigger_value), get(trigger)),
        squeeze: analog(get(squeeze_value), get(squeeze)),
        thumbstick: stick.0.unwrap_or([0.0; 2]),
        thumbstick_pressed: get(stick_pressed) > 0.0,
        a: get(a) > 0.0,
        b: get(b) > 0.0,
    };
    Ok(Some(n > 0))
}

/// A button as 1.0 (pressed) or 0.0. 0.0.98 sends touchpad: "pressed" | "touched" | false;
/// numbers count as pressed above one half.
fn flag(cur: &mut Cursor<'_>, level: u32) -> Wire<f64> {
    let pressed = match cur.leaf(level)? {
        Item::Bool(b) => b,
        Item::Str(s) => s == b"pressed",
        other => other.number().is_some_and(|x| x > 0.5),
    };
    Ok(if pressed { 1.0 } else { 0.0 })
}

/// An analog value clamped to 0..1; anything that is not a finite number reads as 0.
fn unit(cur: &mut Cursor<'_>, level: u32) -> Wire<f64> {
    Ok(cur.leaf(level)?.number().filter(|x| x.is_finite()).map_or(0.0, |x| x.clamp(0.0, 1.0)))
}

/// `[x, y]` clamped to −1..1; missing or non-numeric axes read as 0, extra entries are ignored.
fn thumbstick(cur: &mut Cursor<'_>, level: u32) -> Wire<[f64; 2]> {
    let head = cur.head(level)?;
    let Item::Array(n) = head else {
        cur.finish(&head, level)?;
        return Ok([0.0; 2]);
    };
    let mut xy = [0.0; 2];
    for i in 0..n as usize {
        let item = cur.leaf(level + 1)?;
        if let Some(slot) = xy.get_mut(i) {
            *slot = item.number().filter(|x| x.is_finite()).map_or(0.0, |x| x.clamp(-1.0, 1.0));
        }
    }
    Ok(xy)
}
