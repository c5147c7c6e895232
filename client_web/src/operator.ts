/**
 * The operator page (served at `/?token=…`): on a Quest 3 it enters `immersive-vr` in
 * `local-floor` space and streams the head, both controllers with their gamepads, and the hands
 * when they are tracked, once per XR frame (the headset's 72–120 Hz); it shows the robot's head
 * camera as a head-locked plane (one per eye when the server sends a stereo pair) and a HUD.
 * While the episode keeps the operator blind the view is blank but for the HUD. Without WebXR
 * the mouse and keyboard stand in for the headset (desktop.ts).
 */
import * as THREE from "three";
import { NewestOnly, RateMeter } from "./camera";
import { Link, socketUrl, type ConnState } from "./connection";
import { DesktopRig } from "./desktop";
import { hudModel, hudText, paintHud } from "./hud";
import {
  decodeServer,
  encodeControllers,
  encodeHands,
  encodeHead,
  encodeInit,
  type CameraImage,
  type ControllerMove,
  type HandMove,
  type Pulse,
} from "./protocol";
import { pollStatus, type Status } from "./status";
import { gamepadState, handState, HAND_JOINTS } from "./xrinput";

const page = new URL(location.href);
const $ = (id: string) => document.getElementById(id);

/**
 * What the page did, for the browser tests and for debugging from the console
 * (`__asa` in devtools). Counters only; nothing here is read back by the page.
 */
const debug = {
  conn: "connecting" as ConnState,
  xr: false,
  desktop: false,
  sent: { head: 0, controllers: 0, hands: 0, dropped: 0 },
  camera: { received: 0, shown: 0, skipped: 0, stereo: false, visible: false },
  xrFrames: 0,
  /** Gaps between frames longer than the server's 250 ms deadman (each releases the clutches). */
  longGaps: 0,
  hud: "",
  status: null as Status | null,
};
(window as unknown as { __asa: typeof debug }).__asa = debug;

// ---------------------------------------------------------------------------------------- scene

const renderer = new THREE.WebGLRenderer({ antialias: false, alpha: false });
renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.xr.enabled = true;
renderer.xr.setReferenceSpaceType("local-floor");
document.body.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x000000);
const camera = new THREE.PerspectiveCamera(70, window.innerWidth / window.innerHeight, 0.05, 50);
// The desktop view shows a stereo pair's left image (layer 1), like the left eye would.
camera.layers.enable(1);
scene.add(camera);

window.addEventListener("resize", () => {
  if (renderer.xr.isPresenting) return;
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});

/** The camera image: head-locked planes, layer 0 for both eyes, 1 and 2 for one eye each. */
class CameraPlanes {
  readonly group = new THREE.Group();
  private readonly meshes: THREE.Mesh<THREE.PlaneGeometry, THREE.MeshBasicMaterial>[] = [];
  private readonly queues: NewestOnly<CameraImage>[] = [];
  private readonly keys: (string | null)[] = [null, null, null];
  private stereo = false;
  readonly meter = new RateMeter();

  constructor(parent: THREE.Object3D) {
    for (const layer of [0, 1, 2] as const) {
      const tex = new THREE.Texture();
      tex.colorSpace = THREE.SRGBColorSpace;
      tex.flipY = false; // the bitmap is decoded upside down already (ImageBitmap cannot be flipped on upload)
      const mat = new THREE.MeshBasicMaterial({ map: tex, toneMapped: false });
      const mesh = new THREE.Mesh(new THREE.PlaneGeometry(1, 1), mat);
      mesh.layers.set(layer);
      mesh.visible = false;
      this.group.add(mesh);
      this.meshes.push(mesh);
      this.queues.push(new NewestOnly((img) => this.show(layer, img)));
    }
    parent.add(this.group);
  }

  push(images: CameraImage[]): void {
    for (const img of images) {
      debug.camera.received++;
      this.keys[img.layer] = img.key;
      this.stereo = img.layer !== 0;
      debug.camera.stereo = this.stereo;
      this.queues[img.layer].push(img);
    }
    debug.camera.skipped = this.queues.reduce((n, q) => n + q.skipped, 0);
  }

  private async show(layer: 0 | 1 | 2, img: CameraImage): Promise<void> {
    const bitmap = await createImageBitmap(new Blob([img.jpeg as BlobPart], { type: "image/jpeg" }), {
      imageOrientation: "flipY",
    });
    const mesh = this.meshes[layer];
    const tex = mesh.material.map;
    if (!tex) return;
    const old = tex.image as ImageBitmap | null;
    tex.image = bitmap;
    tex.needsUpdate = true;
    if (old && "close" in old) old.close();
    mesh.scale.set(img.height * img.aspect, img.height, 1);
    mesh.position.set(0, 0, -img.distance);
    this.refresh();
    debug.camera.shown++;
    this.meter.tick();
  }

  private refresh(): void {
    this.meshes.forEach((m, layer) => {
      const hasImage = m.material.map?.image != null && this.keys[layer] !== null;
      m.visible = hasImage && (layer === 0 ? !this.stereo : this.stereo);
    });
    debug.camera.visible = this.group.visible && this.meshes.some((m) => m.visible);
  }

  remove(keys: string[]): void {
    this.keys.forEach((k, layer) => {
      if (k !== null && keys.includes(k)) this.keys[layer] = null;
    });
    this.refresh();
  }
}

const planes = new CameraPlanes(camera);

/** The HUD: a canvas painted at the status rate, shown just below the camera image. */
const hudCanvas = document.createElement("canvas");
hudCanvas.width = 1024;
hudCanvas.height = 320;
hudCanvas.id = "hud-canvas";
hudCanvas.style.display = "none"; // in the DOM only so that it can be read back (tests, debugging)
document.body.appendChild(hudCanvas);
const hudCtx = hudCanvas.getContext("2d");
const hudTexture = new THREE.CanvasTexture(hudCanvas);
hudTexture.colorSpace = THREE.SRGBColorSpace;
const hudMesh = new THREE.Mesh(
  new THREE.PlaneGeometry(0.64, 0.2),
  new THREE.MeshBasicMaterial({ map: hudTexture, transparent: true, depthTest: false, toneMapped: false }),
);
hudMesh.position.set(0, -0.4, -1.0);
hudMesh.rotation.x = 0.35; // tilted towards the eyes
hudMesh.renderOrder = 10;
camera.add(hudMesh);

/** Small markers where the controllers are (the CDN's controller models are not needed). */
function marker(color: number): THREE.Mesh {
  const m = new THREE.Mesh(new THREE.BoxGeometry(0.03, 0.03, 0.1), new THREE.MeshBasicMaterial({ color }));
  m.position.z = -0.05;
  return m;
}
for (const i of [0, 1]) renderer.xr.getController(i).add(marker(i === 0 ? 0x4aa3ff : 0xffa34a));
scene.add(renderer.xr.getController(0), renderer.xr.getController(1));
const deskMarkers = { left: marker(0x4aa3ff), right: marker(0xffa34a) };
scene.add(deskMarkers.left, deskMarkers.right);

// ------------------------------------------------------------------------------- server links

let status: Status | null = null;
let connState: ConnState = "connecting";
let rttMs: number | null = null;
let lastHud = "";

function pulse(side: "left" | "right", p: Pulse | undefined) {
  const session = renderer.xr.getSession();
  if (!p || !session) return;
  for (const src of session.inputSources) {
    if (src.handedness !== side) continue;
    const act = src.gamepad?.hapticActuators?.[0] as { pulse?: (s: number, d: number) => Promise<boolean> } | undefined;
    void act?.pulse?.(p.strength, p.duration)?.catch(() => undefined);
  }
}

const link = new Link(socketUrl(page, "operator"), {
  onOpen: (l) => l.send(encodeInit({ pkg: "asa-client-web", pkgVersion: "0.1.0", userAgent: navigator.userAgent })),
  onState: (s) => {
    // Called from the constructor too, before `link` is assigned: keep the state here.
    connState = s;
    debug.conn = s;
    const conn = $("conn");
    if (conn) conn.textContent = s === "open" ? "connected" : s === "refused" ? "refused: is another operator connected?" : `${s}…`;
    updateHud();
  },
  onMessage: (bytes) => {
    const ev = decodeServer(bytes);
    if (ev.kind === "images") planes.push(ev.images);
    else if (ev.kind === "remove") planes.remove(ev.keys);
    else if (ev.kind === "haptic") {
      pulse("left", ev.left);
      pulse("right", ev.right);
    }
  },
});

pollStatus(page, 300, (s, rtt) => {
  status = s;
  debug.status = s;
  rttMs = s ? rtt : null;
  updateHud();
});

function updateHud() {
  const model = hudModel({ conn: connState, status, rttMs, cameraFps: planes.meter.rate() });
  // Blind protocol: nothing of the robot's view while the experimenter sets the scene up.
  planes.group.visible = !model.blind;
  debug.camera.visible = planes.group.visible && debug.camera.shown > 0;
  const text = hudText(model);
  debug.hud = text;
  if (text === lastHud || !hudCtx) return;
  lastHud = text;
  paintHud(hudCtx, model);
  hudTexture.needsUpdate = true;
}

// ------------------------------------------------------------------------------------ streaming

function send(bytes: Uint8Array, what: "head" | "controllers" | "hands") {
  if (link.send(bytes)) debug.sent[what]++;
  else debug.sent.dropped++;
}

const handBuffers = { left: new Float32Array(400), right: new Float32Array(400) };
const pinching = { left: false, right: false };

/** One XR frame's worth of input: head, controllers with gamepads, tracked hands. */
function streamXr(frame: XRFrame) {
  const ref = renderer.xr.getReferenceSpace();
  if (!ref) return;
  debug.xrFrames++;
  const now = Date.now();
  const viewer = frame.getViewerPose(ref);
  if (viewer) send(encodeHead(viewer.transform.matrix, now), "head");
  const controllers: ControllerMove = {};
  const hands: HandMove = {};
  let anyController = false;
  let anyHand = false;
  for (const src of frame.session.inputSources) {
    const side = src.handedness;
    if (side !== "left" && side !== "right") continue;
    if (src.hand) {
      const buf = handBuffers[side];
      if (jointPoses(frame, src.hand, ref, buf)) {
        const state = handState(buf, pinching[side]);
        pinching[side] = state.pinch;
        hands[side] = Array.from(buf);
        hands[side === "left" ? "leftState" : "rightState"] = state;
        anyHand = true;
      }
    } else if (src.gamepad) {
      const pose = frame.getPose(src.targetRaySpace, ref);
      if (pose) controllers[side] = Array.from(pose.transform.matrix);
      controllers[side === "left" ? "leftState" : "rightState"] = gamepadState(src.gamepad);
      anyController = true;
    }
  }
  if (anyController) send(encodeControllers(controllers, now), "controllers");
  if (anyHand) send(encodeHands(hands, now), "hands");
}

/** All 25 joint poses into `out`; false when any joint is not tracked this frame. */
function jointPoses(frame: XRFrame, hand: XRHand, ref: XRReferenceSpace, out: Float32Array): boolean {
  const spaces: XRJointSpace[] = [];
  for (const name of HAND_JOINTS) {
    const s = hand.get(name);
    if (!s) return false;
    spaces.push(s);
  }
  // fillPoses is in the hand-input spec but not in every typing of XRFrame.
  const fill = (frame as XRFrame & { fillPoses?: (s: XRSpace[], b: XRSpace, o: Float32Array) => boolean }).fillPoses;
  if (typeof fill === "function") return fill.call(frame, spaces, ref, out);
  for (let i = 0; i < spaces.length; i++) {
    const p = frame.getJointPose?.(spaces[i], ref);
    if (!p) return false;
    out.set(p.transform.matrix, i * 16);
  }
  return true;
}

// --------------------------------------------------------------------------------- desktop mode

const rig = new DesktopRig();
(debug as typeof debug & { rig: DesktopRig }).rig = rig;
let desktopOn = false;

function setDesktop(on: boolean) {
  desktopOn = on;
  debug.desktop = on;
  const b = $("desktop-control");
  if (b) b.textContent = on ? "Release control (desktop)" : "Take control (desktop)";
  if (!on) rig.releaseAll();
}
$("desktop-control")?.addEventListener("click", (e) => {
  setDesktop(!desktopOn);
  (e.target as HTMLElement).blur(); // keys go to the rig, not the button
});

let drag: { x: number; y: number } | null = null;
renderer.domElement.addEventListener("pointerdown", (e) => {
  drag = { x: e.clientX, y: e.clientY };
  renderer.domElement.setPointerCapture(e.pointerId);
});
renderer.domElement.addEventListener("pointermove", (e) => {
  if (!drag) return;
  rig.drag(e.clientX - drag.x, e.clientY - drag.y);
  drag = { x: e.clientX, y: e.clientY };
});
renderer.domElement.addEventListener("pointerup", () => (drag = null));
window.addEventListener("keydown", (e) => {
  if (desktopOn && !e.repeat && rig.key(e.code, true)) e.preventDefault();
});
window.addEventListener("keyup", (e) => {
  if (rig.key(e.code, false)) e.preventDefault();
});
window.addEventListener("blur", () => rig.releaseAll());

let lastFrameMs = performance.now();
function streamDesktop(nowMs: number) {
  rig.step((nowMs - lastFrameMs) / 1000);
  const now = Date.now();
  send(encodeHead(rig.head(), now), "head");
  send(encodeControllers(rig.controllers(), now), "controllers");
}

function placeDesktopCamera() {
  camera.position.set(0, 1.6, 0);
  camera.rotation.set(rig.pitch, rig.yaw, 0, "YXZ");
  deskMarkers.left.position.fromArray(rig.position.left);
  deskMarkers.right.position.fromArray(rig.position.right);
}

// ----------------------------------------------------------------------------------------- XR

async function setupXr() {
  const button = $("enter-vr") as HTMLButtonElement | null;
  const note = $("xr-note");
  const xr = navigator.xr;
  if (!xr || !button) {
    if (note) note.textContent = window.isSecureContext ? "No WebXR here: desktop mode." : "WebXR needs https (or localhost): desktop mode.";
    return;
  }
  const ok = await xr.isSessionSupported("immersive-vr").catch(() => false);
  if (!ok) {
    if (note) note.textContent = "This browser has no immersive VR: desktop mode.";
    return;
  }
  button.hidden = false;
  button.addEventListener("click", async () => {
    try {
      const session = await xr.requestSession("immersive-vr", {
        requiredFeatures: ["local-floor"],
        optionalFeatures: ["hand-tracking"],
      });
      setDesktop(false);
      session.addEventListener("end", () => {
        debug.xr = false;
        button.textContent = "Enter VR";
      });
      await renderer.xr.setSession(session);
      debug.xr = true;
      deskMarkers.left.visible = deskMarkers.right.visible = false;
    } catch (err) {
      if (note) note.textContent = `Could not enter VR: ${err instanceof Error ? err.message : String(err)}`;
    }
  });
}
void setupXr();

renderer.setAnimationLoop((time, frame) => {
  if ((frame || desktopOn) && time - lastFrameMs > 250) debug.longGaps++;
  if (frame) {
    streamXr(frame);
  } else {
    placeDesktopCamera();
    deskMarkers.left.visible = deskMarkers.right.visible = desktopOn;
    if (desktopOn) streamDesktop(time);
  }
  lastFrameMs = time;
  debug.sent.dropped = Math.max(debug.sent.dropped, link.dropped);
  renderer.render(scene, camera);
});
