/**
 * WebXR input in the protocol's shapes: a gamepad (xr-standard mapping) to Vuer's controller
 * state, 25 hand joints to 400 numbers and a pinch distance. Pure functions over minimal
 * structural types, so that they are tested without a headset.
 */
import type { GamepadState, HandState } from "./protocol";

/** What we read of a Gamepad (the DOM type, or IWER's emulated one). */
export interface PadLike {
  buttons: ReadonlyArray<{ pressed: boolean; touched?: boolean; value: number } | null | undefined>;
  axes: ReadonlyArray<number>;
}

const clamp = (x: number, lo: number, hi: number) => (Number.isFinite(x) ? Math.min(hi, Math.max(lo, x)) : 0);

/**
 * xr-standard: buttons 0 trigger, 1 squeeze, 2 touchpad, 3 thumbstick press, 4 A/X, 5 B/Y;
 * axes 0–1 touchpad, 2–3 thumbstick. Quest controllers have no touchpad: button 2 is absent
 * or a placeholder, and the thumbstick is on axes 2–3.
 */
export function gamepadState(pad: PadLike): GamepadState {
  const b = (i: number) => pad.buttons[i] ?? undefined;
  const pressed = (i: number) => b(i)?.pressed === true;
  const value = (i: number) => clamp(b(i)?.value ?? 0, 0, 1);
  const axis = (i: number) => clamp(pad.axes[i] ?? 0, -1, 1);
  return {
    trigger: pressed(0),
    triggerValue: value(0),
    squeeze: pressed(1),
    squeezeValue: value(1),
    touchpad: pressed(2),
    touchpadValue: [axis(0), axis(1)],
    thumbstick: pressed(3),
    thumbstickValue: [axis(2), axis(3)],
    aButton: pressed(4),
    bButton: pressed(5),
  };
}

/** WebXR's hand joint order; the index is the joint's place in HAND_MOVE's 25 poses. */
export const HAND_JOINTS = [
  "wrist",
  "thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip",
  "index-finger-metacarpal", "index-finger-phalanx-proximal", "index-finger-phalanx-intermediate", "index-finger-phalanx-distal", "index-finger-tip",
  "middle-finger-metacarpal", "middle-finger-phalanx-proximal", "middle-finger-phalanx-intermediate", "middle-finger-phalanx-distal", "middle-finger-tip",
  "ring-finger-metacarpal", "ring-finger-phalanx-proximal", "ring-finger-phalanx-intermediate", "ring-finger-phalanx-distal", "ring-finger-tip",
  "pinky-finger-metacarpal", "pinky-finger-phalanx-proximal", "pinky-finger-phalanx-intermediate", "pinky-finger-phalanx-distal", "pinky-finger-tip",
] as const;

const THUMB_TIP = 4;
const INDEX_TIP = 9;
const MIDDLE_TIP = 14;
const WRIST = 0;

/** Pinch closes below 2 cm and opens above 3 cm (hysteresis, so it does not chatter). */
export const PINCH_ON_M = 0.02;
export const PINCH_OFF_M = 0.03;

function distance(poses: ArrayLike<number>, a: number, b: number): number {
  const dx = poses[a * 16 + 12] - poses[b * 16 + 12];
  const dy = poses[a * 16 + 13] - poses[b * 16 + 13];
  const dz = poses[a * 16 + 14] - poses[b * 16 + 14];
  return Math.hypot(dx, dy, dz);
}

/**
 * A hand's state from its 400 joint numbers: pinch from the thumb-tip↔index-tip distance,
 * squeeze (a fist) from the middle tip's distance to the wrist (0 when open, 1 when closed).
 */
export function handState(poses: ArrayLike<number>, wasPinching = false): HandState {
  const d = distance(poses, THUMB_TIP, INDEX_TIP);
  const grip = distance(poses, MIDDLE_TIP, WRIST);
  // Open hand: middle tip ~17 cm from the wrist; fist: ~7 cm.
  const squeezeValue = clamp((0.17 - grip) / 0.1, 0, 1);
  return {
    pinch: wasPinching ? d < PINCH_OFF_M : d < PINCH_ON_M,
    pinchValue: d,
    squeeze: squeezeValue > 0.5,
    squeezeValue,
  };
}
