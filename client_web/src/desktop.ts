/**
 * The desktop fallback: a browser without WebXR stands in for the headset, for development.
 * The mouse turns the head; keys move one controller at a time and press its buttons. It
 * produces the same poses and gamepad states as a headset, in the same `local-floor` frame
 * (Y up, −Z forward, metres), so the server cannot tell the difference.
 *
 * Keys (see index.html): 1/2 pick the left/right controller, I K J L forward back left right,
 * R F up down, G squeeze (clutch), T trigger, W A S D the left thumbstick, Space A (X on the
 * left), C thumbstick press (recenter), Esc both thumbsticks (soft stop).
 */
import type { ControllerMove, GamepadState, Matrix16 } from "./protocol";

export type Side = "left" | "right";

/** Controller speed while a move key is held (m/s). */
export const MOVE_SPEED = 0.25;
/** Head turn per pixel of mouse drag (rad). */
export const LOOK_PER_PX = 0.005;
export const EYE_HEIGHT = 1.6;

const EMPTY_PAD: GamepadState = {
  trigger: false,
  triggerValue: 0,
  squeeze: false,
  squeezeValue: 0,
  touchpad: false,
  touchpadValue: [0, 0],
  thumbstick: false,
  thumbstickValue: [0, 0],
  aButton: false,
  bButton: false,
};

/** Translation-only pose, column-major. */
function translation(p: [number, number, number]): Matrix16 {
  return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, p[0], p[1], p[2], 1];
}

export class DesktopRig {
  yaw = 0;
  pitch = 0;
  active: Side = "right";
  readonly position: Record<Side, [number, number, number]> = {
    left: [-0.2, 1.25, -0.35],
    right: [0.2, 1.25, -0.35],
  };
  private readonly held = new Set<string>();

  /** A key went down or up (KeyboardEvent.code); true when the rig uses that key. */
  key(code: string, down: boolean): boolean {
    if (code === "Digit1" || code === "Digit2") {
      if (down) this.active = code === "Digit1" ? "left" : "right";
      return true;
    }
    const used = ["KeyI", "KeyK", "KeyJ", "KeyL", "KeyR", "KeyF", "KeyG", "KeyT", "KeyW", "KeyA", "KeyS", "KeyD", "Space", "KeyC", "Escape", "KeyB"];
    if (!used.includes(code)) return false;
    if (down) this.held.add(code);
    else this.held.delete(code);
    return true;
  }

  /** Drops every held key (the window lost focus: a key-up may never come). */
  releaseAll(): void {
    this.held.clear();
  }

  drag(dxPx: number, dyPx: number): void {
    this.yaw -= dxPx * LOOK_PER_PX;
    this.pitch = Math.max(-1.2, Math.min(1.2, this.pitch - dyPx * LOOK_PER_PX));
  }

  /** Moves the active controller by the held move keys over `dt` seconds. */
  step(dt: number): void {
    const d = MOVE_SPEED * Math.max(0, Math.min(dt, 0.1));
    const p = this.position[this.active];
    const h = (c: string) => (this.held.has(c) ? 1 : 0);
    p[0] += d * (h("KeyL") - h("KeyJ"));
    p[1] += d * (h("KeyR") - h("KeyF"));
    p[2] += d * (h("KeyK") - h("KeyI"));
  }

  /** The head pose: eye height, turned by yaw (about +Y) then pitch (about +X), column-major. */
  head(): Matrix16 {
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
    const cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    // R = Ry(yaw) · Rx(pitch); columns are the rotated x, y, z axes.
    return [cy, 0, -sy, 0, sy * sp, cp, cy * sp, 0, sy * cp, -sp, cy * cp, 0, 0, EYE_HEIGHT, 0, 1];
  }

  private pad(side: Side): GamepadState {
    const h = (c: string) => this.held.has(c);
    const both = h("Escape");
    const s: GamepadState = { ...EMPTY_PAD, touchpadValue: [0, 0], thumbstickValue: [0, 0] };
    if (side === "left") {
      s.thumbstickValue = [(h("KeyD") ? 1 : 0) - (h("KeyA") ? 1 : 0), (h("KeyS") ? 1 : 0) - (h("KeyW") ? 1 : 0)];
    }
    if (side === this.active) {
      s.squeeze = h("KeyG");
      s.squeezeValue = s.squeeze ? 1 : 0;
      s.trigger = h("KeyT");
      s.triggerValue = s.trigger ? 1 : 0;
      s.aButton = h("Space");
      s.bButton = h("KeyB");
      s.thumbstick = h("KeyC");
    }
    if (both) s.thumbstick = true;
    return s;
  }

  controllers(): ControllerMove {
    return {
      left: translation(this.position.left),
      right: translation(this.position.right),
      leftState: this.pad("left"),
      rightState: this.pad("right"),
    };
  }
}
