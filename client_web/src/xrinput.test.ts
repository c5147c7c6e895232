import { describe, expect, it } from "vitest";
import { gamepadState, handState, HAND_JOINTS, PINCH_OFF_M, PINCH_ON_M } from "./xrinput";

const button = (value: number, pressed = value > 0.5) => ({ pressed, touched: value > 0, value });

describe("gamepadState (xr-standard mapping)", () => {
  it("reads a Quest Touch controller: trigger, squeeze, stick, A/B, no touchpad", () => {
    const s = gamepadState({
      buttons: [button(0.3, false), button(1), null, button(1), button(1), button(0)],
      axes: [0, 0, 0.25, -1],
    });
    expect(s).toEqual({
      trigger: false, triggerValue: 0.3, squeeze: true, squeezeValue: 1, touchpad: false, touchpadValue: [0, 0],
      thumbstick: true, thumbstickValue: [0.25, -1], aButton: true, bButton: false,
    });
  });

  it("clamps and zeroes what is out of range or missing", () => {
    const s = gamepadState({ buttons: [button(7)], axes: [Number.NaN, 0, -3] });
    expect(s.triggerValue).toBe(1);
    expect(s.touchpadValue).toEqual([0, 0]);
    expect(s.thumbstickValue).toEqual([-1, 0]);
    expect(s.aButton).toBe(false);
  });
});

/** 25 joints: all at the wrist, but thumb tip, index tip and middle tip where given. */
function hand(thumb: number[], index: number[], middle: number[]): Float32Array {
  const out = new Float32Array(400);
  for (let j = 0; j < 25; j++) out.set([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1], j * 16);
  out.set(thumb, 4 * 16 + 12);
  out.set(index, 9 * 16 + 12);
  out.set(middle, 14 * 16 + 12);
  return out;
}

describe("handState", () => {
  it("uses WebXR's joint order (thumb tip 4, index tip 9, middle tip 14)", () => {
    expect(HAND_JOINTS).toHaveLength(25);
    expect([HAND_JOINTS[0], HAND_JOINTS[4], HAND_JOINTS[9], HAND_JOINTS[14], HAND_JOINTS[24]]).toEqual([
      "wrist", "thumb-tip", "index-finger-tip", "middle-finger-tip", "pinky-finger-tip",
    ]);
  });

  it("pinches with hysteresis and reads a fist as squeeze", () => {
    const open = hand([0.05, 1, 0], [0.1, 1, 0], [0, 1.18, 0]);
    expect(handState(open)).toMatchObject({ pinch: false, squeeze: false, squeezeValue: 0 });
    expect(handState(open).pinchValue).toBeCloseTo(0.05, 6);
    const between = hand([0, 1, 0], [(PINCH_ON_M + PINCH_OFF_M) / 2, 1, 0], [0, 1.07, 0]);
    expect(handState(between, false).pinch).toBe(false);
    expect(handState(between, true).pinch).toBe(true);
    expect(handState(between).squeeze).toBe(true);
  });
});
