/**
 * The Vuer wire protocol as ASA's server speaks it (see server/src/vuer/{decode,encode}.rs and
 * shared/design/vuer-protocol.md): msgpack maps `{ts, etype, key, value}` from the client,
 * `{ts, etype, data}` scene operations from the server.
 *
 * Floats go out as float32: every pose comes from WebXR as a Float32Array, so nothing is lost,
 * and a frame with both hands stays near 4 kB instead of 7. `ts` is Date.now() in
 * milliseconds, an integer, so it is written as an int and keeps its precision (the server
 * treats ts > 1e11 as ms and uses it for latency telemetry only).
 */
import { Decoder, Encoder } from "@msgpack/msgpack";

/** A pose as 16 numbers, column-major (translation at 12, 13, 14), WebXR `local-floor`. */
export type Matrix16 = number[];

/** One controller's buttons and axes in Vuer's names (xr-standard gamepad mapping). */
export interface GamepadState {
  trigger: boolean;
  triggerValue: number;
  squeeze: boolean;
  squeezeValue: number;
  touchpad: boolean;
  touchpadValue: [number, number];
  /** Thumbstick pressed. */
  thumbstick: boolean;
  /** −1..1; pushing forward gives y = −1. */
  thumbstickValue: [number, number];
  /** A on the right controller, X on the left. */
  aButton: boolean;
  /** B on the right controller, Y on the left. */
  bButton: boolean;
}

export interface ControllerMove {
  left?: Matrix16;
  right?: Matrix16;
  leftState?: GamepadState;
  rightState?: GamepadState;
}

export interface HandState {
  pinch: boolean;
  /** Thumb tip to index tip (m). */
  pinchValue: number;
  squeeze: boolean;
  squeezeValue: number;
}

/** 25 joint poses per hand (WebXR joint order), 400 numbers. */
export interface HandMove {
  left?: number[];
  right?: number[];
  leftState?: HandState;
  rightState?: HandState;
}

/** Scene keys the server uses (server/src/vuer/encode.rs). */
export const KEY_CONTROLLERS = "motionControllers";
export const KEY_HANDS = "hands";
export const KEY_HEAD = "head_tracking";

const encoder = new Encoder({ forceFloat32: true, ignoreUndefined: true });
const decoder = new Decoder();

function event(etype: string, key: string | undefined, value: unknown, ts: number): Uint8Array {
  const msg: Record<string, unknown> = { ts: Math.round(ts), etype };
  if (key !== undefined) msg.key = key;
  if (value !== undefined) msg.value = value;
  return encoder.encode(msg);
}

export function encodeInit(info: Record<string, string | number>, ts = Date.now()): Uint8Array {
  return event("INIT", undefined, { client: "browser", ...info }, ts);
}

export function encodeHead(matrix: ArrayLike<number>, ts = Date.now()): Uint8Array {
  return event("HEAD_MOVE", KEY_HEAD, { matrix: Array.from(matrix) }, ts);
}

export function encodeControllers(value: ControllerMove, ts = Date.now()): Uint8Array {
  return event("CONTROLLER_MOVE", KEY_CONTROLLERS, value, ts);
}

export function encodeHands(value: HandMove, ts = Date.now()): Uint8Array {
  return event("HAND_MOVE", KEY_HANDS, value, ts);
}

/** A camera image for one eye (`layer` 1 = left, 2 = right) or both (`layer` 0). */
export interface CameraImage {
  key: string;
  jpeg: Uint8Array;
  aspect: number;
  /** Plane height (m) at `distance` (m) in front of the eyes. */
  height: number;
  distance: number;
  layer: 0 | 1 | 2;
}

export interface Pulse {
  strength: number;
  /** ms */
  duration: number;
}

/** What a server message means to a page. */
export type ServerEvent =
  | { kind: "images"; images: CameraImage[] }
  | { kind: "remove"; keys: string[] }
  | { kind: "haptic"; left?: Pulse; right?: Pulse }
  | { kind: "other"; etype: string };

type Obj = Record<string, unknown>;
const isObj = (v: unknown): v is Obj => typeof v === "object" && v !== null && !Array.isArray(v) && !(v instanceof Uint8Array);
const num = (v: unknown, fallback: number): number => (typeof v === "number" && Number.isFinite(v) ? v : fallback);

/** An ImageBackground element, or null for any other element or one without image bytes. */
function cameraImage(node: unknown): CameraImage | null {
  if (!isObj(node) || node.tag !== "ImageBackground" || !(node.src instanceof Uint8Array)) return null;
  const layers = node.layers;
  return {
    key: typeof node.key === "string" ? node.key : "",
    jpeg: node.src,
    aspect: num(node.aspect, 4 / 3),
    height: num(node.height, 1),
    distance: num(node.distanceToCamera, 1.5),
    layer: layers === 1 || layers === 2 ? layers : 0,
  };
}

/** All ImageBackground elements anywhere in a scene tree (SET carries the whole scene). */
function imagesIn(node: unknown, out: CameraImage[], depth = 0): void {
  if (depth > 8) return;
  if (Array.isArray(node)) {
    for (const n of node) imagesIn(n, out, depth + 1);
    return;
  }
  if (!isObj(node)) return;
  const img = cameraImage(node);
  if (img) out.push(img);
  for (const k of ["children", "bgChildren", "rawChildren"]) imagesIn(node[k], out, depth + 1);
}

function pulse(v: unknown): Pulse | undefined {
  return isObj(v) ? { strength: num(v.strength, 0), duration: num(v.duration, 0) } : undefined;
}

/**
 * Decodes one binary frame from the server. A malformed frame is an `other` event, never an
 * exception: one bad message must not end the page's session.
 */
export function decodeServer(bytes: Uint8Array): ServerEvent {
  let msg: unknown;
  try {
    msg = decoder.decode(bytes);
  } catch {
    return { kind: "other", etype: "malformed" };
  }
  if (!isObj(msg) || typeof msg.etype !== "string") return { kind: "other", etype: "malformed" };
  const data = msg.data;
  switch (msg.etype) {
    case "SET":
    case "ADD":
    case "UPSERT":
    case "UPDATE": {
      const images: CameraImage[] = [];
      imagesIn(msg.etype === "SET" ? data : isObj(data) ? data.nodes : undefined, images);
      return images.length > 0 ? { kind: "images", images } : { kind: "other", etype: msg.etype };
    }
    case "REMOVE": {
      const keys = isObj(data) && Array.isArray(data.keys) ? data.keys.filter((k): k is string => typeof k === "string") : [];
      return { kind: "remove", keys };
    }
    case "HAPTIC_ACTUATOR_PULSE":
      return isObj(data) ? { kind: "haptic", left: pulse(data.left), right: pulse(data.right) } : { kind: "other", etype: msg.etype };
    default:
      return { kind: "other", etype: msg.etype };
  }
}
