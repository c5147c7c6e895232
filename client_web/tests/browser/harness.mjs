// Test harness for the browser tests: a real `asa serve` (no TLS, loopback, a low camera rate),
// Debian's Chromium driven by playwright-core, and IWER emulating a Meta Quest 3 inside the
// page. On two cores without a GPU the emulated XR loop runs at ~5 fps, so everything here
// waits on observed state (the server's /api/status, the page's `__asa` counters) with a
// deadline, never on a number of frames or a fixed sleep.
import { spawn } from "node:child_process";
import fs from "node:fs";
import http from "node:http";
import net from "node:net";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { createRequire } from "node:module";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
export const clientDir = path.resolve(here, "../..");
export const repoDir = path.resolve(clientDir, "..");
export const artifactsDir = path.join(repoDir, "artifacts", "browser");
/** The official Vuer client of a `vuer` version, extracted from its PyPI wheel by `scripts/setup.sh vuer`. */
export const vuerClientDir = (version) => path.join(clientDir, ".cache", `vuer-${version}`, "client_build");

const require = createRequire(import.meta.url);

/** The `asa` binary: $ASA_BIN, else $CARGO_TARGET_DIR/debug/asa, else the repo's target/debug/asa. */
export function asaBinary() {
  const candidates = [
    process.env.ASA_BIN,
    process.env.CARGO_TARGET_DIR && path.resolve(repoDir, process.env.CARGO_TARGET_DIR, "debug", "asa"),
    path.join(repoDir, "target", "debug", "asa"),
  ].filter(Boolean);
  const found = candidates.find((p) => fs.existsSync(p));
  if (!found) throw new Error(`no asa binary (looked at ${candidates.join(", ")}); run: cargo build --locked -p asa-server --bin asa`);
  return found;
}

export function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once("error", reject);
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/**
 * Polls `probe` until it returns a truthy value, which is returned; fails after `ms` with
 * `what` and the last value seen (so a failure says how far things got).
 */
export async function waitFor(what, probe, ms = 20000, everyMs = 100) {
  const deadline = Date.now() + ms;
  let last;
  for (;;) {
    try {
      last = await probe();
      if (last) return last;
    } catch (e) {
      last = e instanceof Error ? e.message : e;
    }
    if (Date.now() > deadline) throw new Error(`timed out after ${ms} ms waiting for ${what}; last: ${JSON.stringify(last)?.slice(0, 600)}`);
    await sleep(everyMs);
  }
}

/** Servers still running; killed when this process exits, however it exits. */
const running = new Set();
process.on("exit", () => {
  for (const p of running) p.kill("SIGKILL");
});

/** A running `asa serve`. */
export class Server {
  /** `cameraFps` 0 renders no camera at all (the cheapest server, for pose-only tests). */
  static async start({ cameraFps = 2 } = {}) {
    const port = await freePort();
    const token = `browser-test-${Math.random().toString(16).slice(2, 10)}`;
    const data = fs.mkdtempSync(path.join(os.tmpdir(), "asa-browser-"));
    const runtime = process.env.XDG_RUNTIME_DIR ?? path.join(os.tmpdir(), `asa-runtime-${process.getuid?.() ?? 0}`);
    fs.mkdirSync(runtime, { recursive: true, mode: 0o700 });
    const args = ["serve", "--no-tls", "--bind", "127.0.0.1", "--port", String(port), "--token", token, "--camera-fps", String(cameraFps), "--data", data, "--log", process.env.ASA_LOG ?? "warn"];
    const proc = spawn(asaBinary(), args, { stdio: ["ignore", "pipe", "pipe"], env: { ...process.env, XDG_RUNTIME_DIR: runtime } });
    running.add(proc);
    proc.once("exit", () => running.delete(proc));
    const s = new Server(proc, port, token, data);
    proc.stdout.on("data", (d) => (s.log += d));
    proc.stderr.on("data", (d) => (s.log += d));
    await waitFor("asa serve to answer /api/status", async () => {
      if (proc.exitCode !== null) throw new Error(`asa serve exited (${proc.exitCode}): ${s.log}`);
      return (await s.status().catch(() => null)) !== null;
    }, 90000, 200);
    return s;
  }

  constructor(proc, port, token, data) {
    this.proc = proc;
    this.port = port;
    this.token = token;
    this.data = data;
    this.log = "";
    this.base = `http://127.0.0.1:${port}`;
  }

  url(p) {
    return `${this.base}${p}${p.includes("?") ? "&" : "?"}token=${encodeURIComponent(this.token)}`;
  }

  async status() {
    const res = await fetch(this.url("/api/status"));
    if (!res.ok) throw new Error(`/api/status: ${res.status}`);
    return res.json();
  }

  /**
   * Waits until `pred(status)` holds; returns that status. On a time-out the error shows
   * `show(last status)` (by default the robot's clutch, right hand and input rate).
   */
  async waitStatus(what, pred, ms = 20000, show = summary) {
    let last = null;
    try {
      return await waitFor(what, async () => {
        const st = await this.status();
        last = st;
        return pred(st) ? st : false;
      }, ms, 150);
    } catch (e) {
      throw new Error(`${e.message}\n  last status: ${last ? show(last) : "none"}\n  server log: ${this.log.slice(-1500)}`);
    }
  }

  async stop() {
    if (this.proc.exitCode === null) {
      this.proc.kill("SIGINT");
      await Promise.race([new Promise((r) => this.proc.once("exit", r)), sleep(3000)]);
      if (this.proc.exitCode === null) this.proc.kill("SIGKILL");
    }
    fs.rmSync(this.data, { recursive: true, force: true });
  }
}

/** Debian's Chromium with WebGL 2 in software (SwiftShader); see shared/design/browser-testing.md. */
export function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--enable-webgl", "--autoplay-policy=no-user-gesture-required"],
  });
}

const iwerSource = fs.readFileSync(require.resolve("iwer/build/iwer.min.js"), "utf8");

/**
 * A page whose navigator.xr is IWER's emulated Meta Quest 3, installed before any page script
 * runs (Chromium has a navigator.xr of its own, hence forceInstall). `window.xrDevice` is the
 * emulated headset: move its controllers and press their buttons from the test.
 */
export async function xrPage(browser, { viewport = { width: 640, height: 400 } } = {}) {
  const context = await browser.newContext({ viewport });
  await context.addInitScript({
    content: `${iwerSource}
;(() => {
  const device = new IWER.XRDevice(IWER.metaQuest3);
  device.installRuntime({ forceInstall: true });
  window.xrDevice = device;
})();`,
  });
  const page = await context.newPage();
  page.errors = [];
  page.on("pageerror", (e) => page.errors.push(String(e)));
  page.on("console", (m) => {
    if (m.type() === "error") page.errors.push(m.text());
  });
  return page;
}

/**
 * Stands in for the CDN the official clients fetch controller profiles from on entering VR
 * (offline here): a profile list naming the emulated Quest 3's controllers, their layout with
 * the trigger alone, and no 3D models (a 404, which the clients handle). The 0.0.32rc7 client
 * takes its whole page down when the list itself cannot be fetched.
 */
export async function offlineControllerProfiles(page) {
  const layout = (side) => ({
    selectComponentId: "xr-standard-trigger",
    components: { "xr-standard-trigger": { type: "trigger", gamepadIndices: { button: 0 }, rootNodeName: "xr_standard_trigger", visualResponses: {} } },
    gamepadMapping: "xr-standard",
    rootNodeName: `quest_${side}`,
    assetPath: `${side}.glb`,
  });
  await page.route("https://cdn.jsdelivr.net/npm/@webxr-input-profiles/**", (route) => {
    const url = route.request().url();
    if (url.endsWith("/profilesList.json")) return route.fulfill({ json: { "meta-quest-touch-plus": { path: "meta-quest-touch-plus/profile.json" } } });
    if (url.endsWith("/meta-quest-touch-plus/profile.json")) {
      return route.fulfill({ json: { profileId: "meta-quest-touch-plus", fallbackProfileIds: [], layouts: { left: layout("left"), right: layout("right") } } });
    }
    return route.fulfill({ status: 404, body: "" });
  });
}

/** A static file server for the official Vuer client: its asset paths are absolute, so it must be served from a root. */
export function staticServer(dir) {
  const types = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".json": "application/json", ".svg": "image/svg+xml", ".png": "image/png", ".ico": "image/x-icon", ".wasm": "application/wasm", ".txt": "text/plain", ".xml": "text/xml" };
  const root = path.resolve(dir);
  const server = http.createServer((req, res) => {
    const url = new URL(req.url ?? "/", "http://x");
    let file = path.resolve(root, "." + decodeURIComponent(url.pathname));
    if (!file.startsWith(root)) {
      res.writeHead(403).end();
      return;
    }
    if (!fs.existsSync(file) || fs.statSync(file).isDirectory()) file = path.join(root, "index.html");
    res.writeHead(200, { "content-type": types[path.extname(file)] ?? "application/octet-stream" });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, "127.0.0.1", () => resolve({ server, port: server.address().port })));
}

function summary(st) {
  const op = st.clients?.find((c) => c.role === "operator");
  return JSON.stringify({
    clutch: st.robot?.clutch,
    right: st.robot?.end_effectors?.right?.position?.map((x) => +x.toFixed(4)),
    input_hz: st.rates?.operator_input_hz,
    control_hz: st.rates?.control_hz,
    operator: op && { messages: op.messages, dropped: op.dropped },
    episode: st.episode,
  });
}

export function sub(a, b) {
  return a.map((x, i) => x - b[i]);
}

export function fmt(v) {
  return `[${v.map((x) => x.toFixed(3)).join(", ")}]`;
}

/** Whether each component of `v` is within `tol` of `want`. */
export function near(v, want, tol) {
  return v.every((x, i) => Math.abs(x - want[i]) <= tol);
}

export function saveArtifact(name, bytes) {
  fs.mkdirSync(artifactsDir, { recursive: true });
  const p = path.join(artifactsDir, name);
  fs.writeFileSync(p, bytes);
  return p;
}
