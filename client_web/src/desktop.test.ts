import { describe, expect, it } from "vitest";
import { DesktopRig, EYE_HEIGHT, MOVE_SPEED } from "./desktop";

describe("the desktop stand-in for the headset", () => {
  it("moves the picked controller in local-floor axes (forward is −z)", () => {
    const rig = new DesktopRig();
    const z0 = rig.position.right[2];
    rig.key("KeyI", true);
    for (let i = 0; i < 10; i++) rig.step(0.05);
    rig.key("KeyI", false);
    rig.step(0.05);
    expect(rig.position.right[2]).toBeCloseTo(z0 - MOVE_SPEED * 0.5, 9);
    rig.key("Digit1", true);
    rig.key("KeyR", true);
    rig.step(0.1);
    expect(rig.position.left[1]).toBeCloseTo(1.25 + MOVE_SPEED * 0.1, 9);
    expect(rig.controllers().left?.slice(12, 15)).toEqual(rig.position.left);
  });

  it("holds buttons on the picked controller and the stick on the left one", () => {
    const rig = new DesktopRig();
    rig.key("KeyG", true);
    rig.key("Space", true);
    rig.key("KeyW", true);
    const c = rig.controllers();
    expect(c.rightState).toMatchObject({ squeeze: true, squeezeValue: 1, aButton: true });
    expect(c.leftState).toMatchObject({ squeeze: false, thumbstickValue: [0, -1] });
    rig.releaseAll();
    expect(rig.controllers().rightState?.squeeze).toBe(false);
    rig.key("Escape", true);
    const stop = rig.controllers();
    expect(stop.leftState?.thumbstick && stop.rightState?.thumbstick).toBe(true);
  });

  it("turns the head with the mouse: a pose at eye height, looking −z at rest", () => {
    const rig = new DesktopRig();
    expect(rig.head()).toEqual([1, 0, -0, 0, 0, 1, 0, 0, 0, -0, 1, 0, 0, EYE_HEIGHT, 0, 1]);
    rig.drag(-Math.PI / 2 / 0.005, 0); // drag left by a quarter turn
    const m = rig.head();
    // Forward (−z column) now points to −x: turned left.
    expect(-m[8]).toBeCloseTo(-1, 6);
    expect(-m[10]).toBeCloseTo(0, 6);
  });
});
