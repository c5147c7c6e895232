import { decode, encode } from "@msgpack/msgpack";
import { describe, expect, it } from "vitest";
import { decodeServer, encodeControllers, encodeHands, encodeHead, encodeInit, type GamepadState } from "./protocol";

/**
 * The server's reading of a client message, mirrored from server/src/vuer/decode.rs: the same
 * field lookups (nil/undefined = absent), the same checks on a pose (16 finite numbers, bottom
 * row 0 0 0 1 at indices 3 7 11 15, within 100 m), the same fallbacks for gamepad values
 * (analog value, else the button as 0/1) and the same 25-joint hand layout. If the client's
 * bytes pass this, they pass the Rust decoder's rules; the browser tests then show the real
 * server accepting them.
 */
type V = unknown;
const isMap = (v: V): v is Record<string, V> => typeof v === "object" && v !== null && !Array.isArray(v);
const field = (m: Record<string, V>, k: string) => (m[k] === null || m[k] === undefined ? undefined : m[k]);
const num = (v: V) => (typeof v === "number" ? v : undefined);

function pose(v: V): number[] {
  if (!Array.isArray(v)) throw new Error("pose is not an array");
  if (v.length !== 16) throw new Error(`pose has ${v.length} numbers, not 16`);
  const m = v.map((x) => {
    if (typeof x !== "number" || !Number.isFinite(x)) throw new Error("pose entry is not a finite number");
    return x;
  });
  if (Math.abs(m[3]) > 1e-3 || Math.abs(m[7]) > 1e-3 || Math.abs(m[11]) > 1e-3 || Math.abs(m[15] - 1) > 1e-3) throw new Error("pose is not an affine transform");
  if ([12, 13, 14].some((i) => Math.abs(m[i]) > 100)) throw new Error("pose is more than 100 m from the origin");
  return m;
}

function boolean(v: V): boolean {
  if (typeof v === "boolean") return v;
  if (typeof v === "string") return v === "pressed";
  if (typeof v === "number") return v > 0.5;
  return false;
}

function controllerState(v: V) {
  if (!isMap(v)) return null;
  const unit = (k: string) => Math.min(1, Math.max(0, num(field(v, k)) ?? 0));
  const analog = (value: string, button: string) => (unit(value) > 0 ? unit(value) : boolean(field(v, button)) ? 1 : 0);
  const stick = field(v, "thumbstickValue");
  return {
    trigger: analog("triggerValue", "trigger"),
    squeeze: analog("squeezeValue", "squeeze"),
    thumbstick: Array.isArray(stick) ? [num(stick[0]) ?? 0, num(stick[1]) ?? 0] : [0, 0],
    thumbstickPressed: boolean(field(v, "thumbstick")),
    a: boolean(field(v, "aButton")),
    b: boolean(field(v, "bButton")),
  };
}

function serverView(bytes: Uint8Array) {
  checkWireTypes(bytes);
  const msg = decode(bytes);
  if (!isMap(msg)) throw new Error("message is not a map");
  const etype = field(msg, "etype");
  if (typeof etype !== "string") throw new Error("message has no etype");
  const ts = num(field(msg, "ts"));
  const tsS = ts !== undefined && ts > 0 ? (ts > 1e11 ? ts / 1000 : ts) : undefined;
  const value = field(msg, "value");
  switch (etype) {
    case "INIT":
      return { etype, tsS, client: isMap(value) ? value.client : undefined };
    case "HEAD_MOVE":
      if (!isMap(value)) throw new Error("value is not a map");
      return { etype, tsS, matrix: pose(field(value, "matrix")) };
    case "CONTROLLER_MOVE": {
      if (!isMap(value)) throw new Error("value is not a map");
      const side = (s: "left" | "right") => {
        const p = field(value, s);
        const st = field(value, `${s}State`);
        if (p === undefined && (!isMap(st) || Object.keys(st).length === 0)) return null;
        return { pose: p === undefined ? null : pose(p), state: controllerState(st) };
      };
      return { etype, tsS, left: side("left"), right: side("right") };
    }
    case "HAND_MOVE": {
      if (!isMap(value)) throw new Error("value is not a map");
      const side = (s: "left" | "right") => {
        const p = field(value, s);
        if (p === undefined) return null;
        if (!Array.isArray(p) || p.length !== 400) throw new Error(`${s}: not 25 joint poses`);
        const joints = Array.from({ length: 25 }, (_, j) => pose(p.slice(j * 16, j * 16 + 16)));
        const st = field(value, `${s}State`);
        return { joints, pinch: isMap(st) ? num(field(st, "pinchValue")) : undefined };
      };
      return { etype, tsS, left: side("left"), right: side("right") };
    }
    default:
      return { etype, tsS };
  }
}

/**
 * Walks the msgpack bytes and fails on anything the client should never write: nil, ext
 * (JavaScript `undefined`), bin, float64 (we promise float32). Also proves the bytes are one
 * complete msgpack value with nothing after it, as decode.rs requires.
 */
function checkWireTypes(b: Uint8Array) {
  const dv = new DataView(b.buffer, b.byteOffset, b.byteLength);
  let i = 0;
  const value = (): void => {
    const t = b[i++];
    if (t === undefined) throw new Error("truncated");
    if (t <= 0x7f || t >= 0xe0) return; // fixint
    if (t >= 0x80 && t <= 0x8f) return items(2 * (t & 0x0f));
    if (t >= 0x90 && t <= 0x9f) return items(t & 0x0f);
    if (t >= 0xa0 && t <= 0xbf) return void (i += t & 0x1f);
    switch (t) {
      case 0xc2:
      case 0xc3:
        return;
      case 0xca:
        return void (i += 4);
      case 0xcc: case 0xd0: return void (i += 1);
      case 0xcd: case 0xd1: return void (i += 2);
      case 0xce: case 0xd2: return void (i += 4);
      case 0xcf: case 0xd3: return void (i += 8);
      case 0xd9: return void (i += 1 + b[i]);
      case 0xda: return void (i += 2 + dv.getUint16(i));
      case 0xdc: { const n = dv.getUint16(i); i += 2; return items(n); }
      case 0xde: { const n = dv.getUint16(i); i += 2; return items(2 * n); }
      default:
        throw new Error(`unexpected msgpack type 0x${t.toString(16)} at byte ${i - 1}`);
    }
  };
  const items = (n: number) => {
    for (let k = 0; k < n; k++) value();
  };
  value();
  if (i !== b.length) throw new Error(`${b.length - i} trailing bytes`);
}

const pad = (over: Partial<GamepadState> = {}): GamepadState => ({
  trigger: false, triggerValue: 0, squeeze: false, squeezeValue: 0, touchpad: false, touchpadValue: [0, 0],
  thumbstick: false, thumbstickValue: [0, 0], aButton: false, bButton: false, ...over,
});

/** A rotation about +Y by `a` and a translation, column-major, as float32 like WebXR's. */
function xrPose(a: number, t: [number, number, number]): Float32Array {
  const c = Math.cos(a), s = Math.sin(a);
  return new Float32Array([c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, t[0], t[1], t[2], 1]);
}

describe("client messages, as the server reads them", () => {
  const now = 1_765_000_000_123; // ms

  it("HEAD_MOVE carries the head pose unchanged, ts in ms", () => {
    const m = xrPose(0.3, [0.1, 1.6, -0.2]);
    const v = serverView(encodeHead(m, now));
    expect(v).toMatchObject({ etype: "HEAD_MOVE", tsS: now / 1000 });
    expect((v as { matrix: number[] }).matrix).toEqual(Array.from(m));
  });

  it("CONTROLLER_MOVE carries both poses and gamepads; an untracked side is absent", () => {
    const right = xrPose(-0.2, [0.25, 1.2, -0.4]);
    const bytes = encodeControllers(
      {
        right: Array.from(right),
        rightState: pad({ squeeze: true, squeezeValue: 0.9, triggerValue: 0.4, aButton: true }),
        leftState: pad({ thumbstickValue: [0.5, -1], thumbstick: true }),
      },
      now,
    );
    const v = serverView(bytes) as any;
    expect(v.etype).toBe("CONTROLLER_MOVE");
    expect(v.right.pose).toEqual(Array.from(right));
    expect(v.right.state).toEqual({ trigger: expect.closeTo(0.4, 6), squeeze: expect.closeTo(0.9, 6), thumbstick: [0, 0], thumbstickPressed: false, a: true, b: false });
    // The left controller lost tracking: no pose, but its stick still drives the chassis.
    expect(v.left.pose).toBeNull();
    expect(v.left.state).toMatchObject({ thumbstick: [0.5, -1], thumbstickPressed: true, squeeze: 0 });
  });

  it("a pressed button without its analog value still counts", () => {
    const v = serverView(encodeControllers({ right: Array.from(xrPose(0, [0, 1, 0])), rightState: pad({ squeeze: true, trigger: true }) })) as any;
    expect(v.right.state.squeeze).toBe(1);
    expect(v.right.state.trigger).toBe(1);
  });

  it("HAND_MOVE carries 25 joint poses per tracked hand and the pinch distance", () => {
    const joints = new Float32Array(400);
    for (let j = 0; j < 25; j++) joints.set(xrPose(0, [0.01 * j, 1.1, -0.3]), j * 16);
    const v = serverView(
      encodeHands({ left: Array.from(joints), leftState: { pinch: false, pinchValue: 0.05, squeeze: false, squeezeValue: 0 } }, now),
    ) as any;
    expect(v.left.joints).toHaveLength(25);
    expect(v.left.joints[9][12]).toBeCloseTo(0.09, 6);
    expect(v.left.pinch).toBeCloseTo(0.05, 6);
    expect(v.right).toBeNull();
  });

  it("INIT names the client", () => {
    expect(serverView(encodeInit({ pkg: "asa-client-web" }))).toMatchObject({ etype: "INIT", client: "browser" });
  });

  it("the mirror rejects what decode.rs rejects (so the checks above mean something)", () => {
    const bad = (value: unknown) => () => serverView(encode({ etype: "HEAD_MOVE", value }));
    expect(bad({ matrix: [1, 2, 3] })).toThrow(/16/);
    expect(bad({ matrix: [...Array(15).fill(0), 2] })).toThrow(/affine/);
    expect(bad({ matrix: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 500, 0, 0, 1] })).toThrow(/100 m/);
    // @msgpack/msgpack's default writes float64 and nil: the wire check catches both.
    expect(() => serverView(encode({ etype: "X", ts: 0.5 }))).toThrow(/0xcb/);
    expect(() => serverView(encode({ etype: "X", v: null }))).toThrow(/0xc0/);
  });
});

describe("server messages", () => {
  // As server/src/vuer/encode.rs writes them: float32 numbers, the JPEG as bin.
  const jpeg = new Uint8Array([0xff, 0xd8, 0xff, 0xe0, 1, 2, 3]);
  const upsert = (node: Record<string, unknown>) => encode({ ts: 1.5, etype: "UPSERT", data: { nodes: [node], to: "bgChildren" } });

  it("an ImageBackground upsert is a camera image with its placement", () => {
    const ev = decodeServer(upsert({ tag: "ImageBackground", key: "robot_camera", src: jpeg, aspect: 4 / 3, height: 1, distanceToCamera: 1.5, interpolate: true, fixed: false }));
    expect(ev.kind).toBe("images");
    if (ev.kind !== "images") return;
    expect(ev.images[0]).toMatchObject({ key: "robot_camera", aspect: 4 / 3, height: 1, distance: 1.5, layer: 0 });
    expect(Array.from(ev.images[0].jpeg)).toEqual(Array.from(jpeg));
  });

  it("stereo images carry their eye's layer", () => {
    const ev = decodeServer(upsert({ tag: "ImageBackground", key: "robot_camera_2", src: jpeg, layers: 2 }));
    expect(ev.kind === "images" && ev.images[0].layer).toBe(2);
  });

  it("the scene (SET), removals and haptics", () => {
    const set = encode({ ts: 0, etype: "SET", data: { tag: "Scene", children: [{ tag: "MotionControllers", key: "motionControllers" }], bgChildren: [] } });
    expect(decodeServer(set)).toEqual({ kind: "other", etype: "SET" });
    const remove = encode({ ts: 0, etype: "REMOVE", data: { keys: ["robot_camera", "robot_camera_1"] } });
    expect(decodeServer(remove)).toEqual({ kind: "remove", keys: ["robot_camera", "robot_camera_1"] });
    const haptic = encode({ ts: 0, etype: "HAPTIC_ACTUATOR_PULSE", data: { right: { strength: 1, duration: 80 } } });
    expect(decodeServer(haptic)).toEqual({ kind: "haptic", left: undefined, right: { strength: 1, duration: 80 } });
  });

  it("garbage is an 'other' event, not an exception", () => {
    expect(decodeServer(new Uint8Array([0xc1, 0x00]))).toEqual({ kind: "other", etype: "malformed" });
    expect(decodeServer(encode([1, 2]))).toEqual({ kind: "other", etype: "malformed" });
    // A string src is a URL to Vuer, not image bytes: ignored.
    expect(decodeServer(upsert({ tag: "ImageBackground", key: "k", src: "http://x/y.jpg" }))).toEqual({ kind: "other", etype: "UPSERT" });
  });
});
