// The browser tests: ASA's pages and the official Vuer client against a real `asa serve`, in
// headless Chromium with an emulated Meta Quest 3 (IWER). Run by `npm run test:browser`
// (and so by `make test`). Screenshots go to artifacts/browser/.
//
// Mapping checked (DESIGN.md, server/src/teleop/mapping.rs): with squeeze held, a controller
// moved 10 cm forward (WebXR −z) moves the end-effector +10 cm along the robot's x, and 5 cm up
// (+y) moves it +5 cm along z, in the base frame.
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import { after, before, describe, test } from "node:test";
import { Server, asaBinary, fmt, launchBrowser, near, offlineControllerProfiles, saveArtifact, staticServer, sub, vuerClientDir, waitFor, xrPage } from "./harness.mjs";

/** How close the end-effector must come to the commanded displacement (m). */
const TOL = 0.015;
const MOVE = [0.1, 0, 0.05]; // expected EE displacement in the base frame

let server;
let browser;

before(async () => {
  [server, browser] = await Promise.all([Server.start(), launchBrowser()]);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

const rightEe = (st) => st.robot.end_effectors.right.position;
const operators = (st) => st.clients.filter((c) => c.role === "operator");

/**
 * The operator's drill on the emulated headset: squeeze the right grip, move the controller
 * 10 cm forward and 5 cm up, and see the right end-effector follow; release. Returns the
 * displacement seen.
 */
async function clutchAndMove(server, page) {
  await page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("squeeze", 1));
  await server.waitStatus("the right clutch to engage", (st) => st.robot.clutch[1] === true);
  // Engaging holds the hand where it is; that pose, once the arm has settled, is the origin.
  const p0 = await settledEe(server);
  // One step, and the clutch held no longer than needed: a stall of the emulated XR loop past
  // the server's 250 ms deadman releases the clutch, and each re-engage costs the arm's
  // gravity sag (see the report on this branch), so a long clutched drill on a loaded
  // machine drifts.
  await page.evaluate(([dy, dz]) => {
    const p = window.xrDevice.controllers.right.position;
    p.set(p.x, p.y + dy, p.z + dz);
  }, [MOVE[2], -MOVE[0]]);
  const moved = await server.waitStatus(
    `the right end-effector to move by ${fmt(MOVE)} from ${fmt(p0)}`,
    (st) => st.robot.clutch[1] && near(sub(rightEe(st), p0), MOVE, TOL),
    30000,
  );
  await page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("squeeze", 0));
  await server.waitStatus("the right clutch to release", (st) => st.robot.clutch[1] === false);
  // Released: the hand holds (no drift back, no follow).
  await page.evaluate(() => {
    const p = window.xrDevice.controllers.right.position;
    p.set(p.x, p.y, p.z + 0.1);
  });
  const held = await settledEe(server);
  assert.ok(near(sub(held, p0), MOVE, TOL), `the released hand did not hold: ${fmt(sub(held, p0))}`);
  return sub(rightEe(moved), p0);
}

/**
 * Runs a clutch drill; if it fails, releases the clutch and runs it once more, saying why.
 * Known cause of a one-off failure on a loaded two-core machine: a stall past the 250 ms
 * deadman re-engages the clutch at the arm's measured (gravity-sagged) pose, which drops the
 * hand ~2 cm per stall. A wrong mapping fails both tries.
 */
async function withOneRetry(server, name, release, drill) {
  try {
    return await drill();
  } catch (e) {
    console.log(`# ${name}: first try failed, trying once more: ${String(e.message).split("\n").slice(0, 2).join(" / ")}`);
    await release();
    await server.waitStatus("the right clutch to release", (st) => st.robot.clutch[1] === false);
    return drill();
  }
}

const releaseXr = (page) => () => page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("squeeze", 0));

/** The right end-effector once it has moved less than 2 mm over 0.4 s. */
async function settledEe(server) {
  let prev = rightEe(await server.status());
  return waitFor("the right end-effector to settle", async () => {
    await new Promise((r) => setTimeout(r, 400));
    const now = rightEe(await server.status());
    const still = near(sub(now, prev), [0, 0, 0], 0.002);
    prev = now;
    return still ? now : false;
  }, 10000, 0);
}

describe("ASA's operator page on an emulated Quest 3", () => {
  let page;

  test("the pages and their assets need the token", async () => {
    for (const p of ["/", "/experimenter", "/observer", "/api/status"]) {
      assert.equal((await fetch(`${server.base}${p}`)).status, 401, p);
      assert.equal((await fetch(`${server.base}${p}?token=wrong-token`)).status, 403, p);
    }
    const html = await (await fetch(server.url("/"))).text();
    const asset = html.match(/\/assets\/[^"]+\.js/)?.[0];
    assert.ok(asset, "the operator page names its script");
    assert.equal((await fetch(`${server.base}${asset}`)).status, 401, "an asset without token or cookie");
    assert.equal((await fetch(server.url(asset))).status, 200);
  });

  test("enters VR and streams head, controllers and gamepads", async () => {
    page = await xrPage(browser);
    await page.goto(server.url("/"));
    await waitFor("the operator socket to open", () => page.evaluate(() => window.__asa?.conn === "open"));
    await page.locator("#enter-vr").click({ timeout: 10000 });
    await waitFor("XR frames to stream poses", () => page.evaluate(() => window.__asa.xr && window.__asa.sent.controllers > 3 && window.__asa.sent.head > 3));
    const st = await server.waitStatus("operator input at the server", (s) => s.rates.operator_input_hz > 0 && operators(s).some((c) => c.messages > 3));
    const op = operators(st)[0];
    assert.equal(op.dropped, 0, "the server dropped none of the page's messages as malformed");
  });

  test("with squeeze held the right end-effector follows the controller", async () => {
    const d = await withOneRetry(server, "ASA client", releaseXr(page), () => clutchAndMove(server, page));
    const gaps = await page.evaluate(() => window.__asa.longGaps);
    console.log(`# ASA client: end-effector moved ${fmt(d)} for ${fmt(MOVE)} (${gaps} frame gaps > 250 ms so far)`);
  });

  test("the HUD shows the clutch, and A marks a sub-task", async () => {
    await page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("squeeze", 1));
    await waitFor("the HUD to show the right clutch on", () => page.evaluate(() => window.__asa.hud.includes("R on")));
    await page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("squeeze", 0));
    await waitFor("the HUD to show the right clutch off", () => page.evaluate(() => window.__asa.hud.includes("R off")));

    const before = (await server.status()).episode.subtask_marks;
    await page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("a-button", 1));
    await server.waitStatus("a sub-task mark", (st) => st.episode.subtask_marks === before + 1);
    // One press, one mark: holding A for more frames does not repeat it.
    const sent = await page.evaluate(() => window.__asa.sent.controllers);
    await waitFor("more frames with A held", () => page.evaluate((n) => window.__asa.sent.controllers >= n + 10, sent));
    await server.waitStatus("the server to take those frames", () => true);
    assert.equal((await server.status()).episode.subtask_marks, before + 1);
    await page.evaluate(() => window.xrDevice.controllers.right.updateButtonValue("a-button", 0));
  });

  test("the camera plane shows the robot's frames; HUD screenshot saved", async () => {
    const cam = await waitFor("two camera frames on the plane", () =>
      page.evaluate(() => (window.__asa.camera.shown >= 2 && window.__asa.camera.visible ? window.__asa.camera : false)),
    );
    assert.equal(cam.stereo, false, "the server sends one image for both eyes");
    const hud = await page.evaluate(() => window.__asa.hud);
    assert.match(hud, /connected/);
    assert.match(hud, /in→cmd [\d.]+ ms/, "the HUD shows latency in ms");
    assert.match(hud, /IDLE|PROMPT|READY|RUNNING/, "the HUD shows the episode state");
    const view = saveArtifact("operator-xr-view.png", await page.screenshot());
    const png = await page.evaluate(() => document.getElementById("hud-canvas").toDataURL("image/png"));
    const file = saveArtifact("operator-hud.png", Buffer.from(png.split(",")[1], "base64"));
    assert.ok(fs.statSync(file).size > 2000 && fs.statSync(view).size > 2000);
    console.log(`# screenshots: ${view}, ${file}`);
    assert.deepEqual(page.errors.filter((e) => !/favicon|status of 404/.test(e)), [], "no page errors");
  });

  test("tracked hands stream as HAND_MOVE, are recorded, and become the operator's 29-D frames", async () => {
    const post = async (action, body) => {
      const res = await fetch(server.url(`/api/episode/${action}`), { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body ?? {}) });
      assert.equal(res.status, 200, `${action}: ${await res.text()}`);
    };
    // An episode around the hands: drawn, set up by the twin, confirmed, recording.
    await post("next");
    await server.waitStatus("the scene set up", (st) => st.episode.state === "prompt" && st.episode.set_up_done);
    await post("ready");
    await post("start");
    await server.waitStatus("recording", (st) => st.episode.state === "running" && st.episode.recording);
    const before = operators(await server.status())[0];
    await page.evaluate(() => (window.xrDevice.primaryInputMode = "hand"));
    await waitFor("hand frames from the page", () => page.evaluate(() => window.__asa.sent.hands > 10));
    const st = await server.waitStatus("the tracked hands at the server", (s) => operators(s)[0]?.hand_messages > before.hand_messages + 20, 30000);
    assert.equal(operators(st)[0].dropped, before.dropped, "the server dropped none of the 25-joint hand messages");
    await post("mark"); // the first sub-task ends: the second runs until the end
    await server.waitStatus("more hands after the mark", (s) => operators(s)[0]?.hand_messages > operators(st)[0].hand_messages + 10, 30000);
    await post("end", { outcome: "success", next: false });
    const done = await server.waitStatus("the episode file finished", (s) => s.episode.last?.finished && s.episode.last?.file);
    await page.evaluate(() => (window.xrDevice.primaryInputMode = "controller"));
    const file = done.episode.last.file;
    const run = (args) => JSON.parse(execFileSync(asaBinary(), args, { encoding: "utf8" }));
    const info = run(["episodes", "inspect", "--json", file]);
    const count = (topic) => info.topics.find((t) => t.topic === topic)?.count ?? 0;
    assert.ok(count("/operator/left_hand") > 5 && count("/operator/right_hand") > 5, JSON.stringify(info.topics));
    const frames = run(["episodes", "operator", "--json", file]);
    assert.ok(frames.kept > 5, `operator frames: ${frames.kept} kept, ${frames.dropped} dropped`);
    const a = frames.frames.find((f) => f.action).action;
    assert.equal(a.length, 29);
    assert.ok(a.every(Number.isFinite) && a[27] >= 0 && a[27] <= 1 && a[28] >= 0 && a[28] <= 1, JSON.stringify(a));
    // As training data: a 10 Hz grid, each frame with its sub-task's instruction, both
    // sub-tasks present and their last frames labelled complete.
    const grid = run(["episodes", "operator", "--grid", "10", "--json", file]);
    assert.equal(grid.fps, 10);
    assert.ok(grid.kept > 3, `grid frames: ${grid.kept} kept, ${grid.dropped} dropped`);
    assert.deepEqual([...new Set(grid.frames.map((f) => f.subtask_index))], [0, 1], "both sub-tasks, in order");
    assert.ok(grid.frames.every((f, i) => Math.abs(f.timestamp - i / 10) < 1e-9 && f.instruction.length > 0));
    assert.equal(grid.frames.at(-1).cognitive_label, 1, "the last frame before the end is labelled");
    console.log(`# hands: ${count("/operator/left_hand")} + ${count("/operator/right_hand")} recorded, ${frames.kept} operator frames in 29-D (${frames.dropped} dropped); ${grid.frames.length} frames on the 10 Hz grid`);
  });

  test("the view blanks while the episode keeps the operator blind", async () => {
    // The episode workflow's `episode.blind` (the documented /api/status contract), added to
    // the real server's answers on their way to the page.
    let blind = true;
    await page.route("**/api/status*", async (route) => {
      const res = await route.fetch();
      const st = await res.json();
      st.episode = { ...st.episode, state: "prompt", blind, prompt: "Place the croissant on the LEFT side of the table" };
      await route.fulfill({ response: res, json: st });
    });
    await waitFor("the camera plane to hide", () => page.evaluate(() => !window.__asa.camera.visible && window.__asa.hud.includes("BLIND")));
    const hud = await page.evaluate(() => window.__asa.hud);
    assert.doesNotMatch(hud, /LEFT|croissant/, "the HUD never shows the set-up to the operator");
    saveArtifact("operator-blind.png", await page.screenshot());
    blind = false;
    await waitFor("the camera plane to come back", () => page.evaluate(() => window.__asa.camera.visible));
    await page.unrouteAll({ behavior: "ignoreErrors" });
    await page.context().close();
    await server.waitStatus("the operator seat to be free", (st) => operators(st).length === 0);
  });

  test("without WebXR, mouse and keyboard stand in for the headset", async () => {
    const context = await browser.newContext({ viewport: { width: 640, height: 400 } });
    const page = await context.newPage();
    try {
      await page.goto(server.url("/"));
      await waitFor("the operator socket to open", () => page.evaluate(() => window.__asa?.conn === "open"));
      assert.equal(await page.locator("#enter-vr").isVisible(), false, "no Enter VR without immersive-vr");
      await page.locator("#desktop-control").click();
      await server.waitStatus("desktop poses at the server", (st) => st.rates.operator_input_hz > 0 && operators(st).length === 1);
      const drill = async () => {
        await page.keyboard.down("KeyG");
        await server.waitStatus("the right clutch to engage", (st) => st.robot.clutch[1] === true);
        const p0 = await settledEe(server);
        // Hold I (forward, 0.25 m/s) until the page's stand-in controller has moved 6 cm.
        const z0 = await page.evaluate(() => window.__asa.rig.position.right[2]);
        await page.keyboard.down("KeyI");
        await waitFor("the desktop controller to move 6 cm", () => page.evaluate((z) => z - window.__asa.rig.position.right[2] >= 0.06, z0));
        await page.keyboard.up("KeyI");
        const want = [z0 - (await page.evaluate(() => window.__asa.rig.position.right[2])), 0, 0];
        const moved = await server.waitStatus(`the hand to follow ${fmt(want)}`, (st) => near(sub(rightEe(st), p0), want, TOL));
        await page.keyboard.up("KeyG");
        await server.waitStatus("the right clutch to release", (st) => st.robot.clutch[1] === false);
        return [sub(rightEe(moved), p0), want];
      };
      const [d, want] = await withOneRetry(server, "desktop", async () => {
        await page.keyboard.up("KeyI");
        await page.keyboard.up("KeyG");
      }, drill);
      console.log(`# desktop: end-effector moved ${fmt(d)} for ${fmt(want)}`);
    } finally {
      await context.close();
    }
    await server.waitStatus("the operator seat to be free", (st) => operators(st).length === 0);
  });
});

/**
 * Serves the official client of `version` from its own root against a fresh `asa serve`
 * without a camera, in a small window (the official client is heavy — React, a texture upload
 * per camera frame — and on two cores its XR loop must still beat the server's 250 ms deadman),
 * waits for it to take the operator seat and get its scene, checks the scene was made for
 * `scene`, and clicks its `enter` button. `hint` is what its socket URL adds; `prepare` runs on
 * the page before it loads.
 */
async function openOfficialClient(t, { version, enter, scene, hint = "", prepare = async () => {} }) {
  const dir = vuerClientDir(version);
  assert.ok(fs.existsSync(`${dir}/index.html`), `no Vuer client at ${dir}: run scripts/setup.sh vuer`);
  const server = await Server.start({ cameraFps: 0 });
  t.after(() => server.stop());
  const { server: files, port } = await staticServer(dir);
  t.after(() => files.close());
  const page = await xrPage(browser, { viewport: { width: 320, height: 240 } });
  t.after(() => page.context().close());
  await prepare(page);
  const ws = encodeURIComponent(`ws://127.0.0.1:${server.port}/?token=${server.token}${hint}`);
  await page.goto(`http://127.0.0.1:${port}/?ws=${ws}`);
  // Without ?role= the first client takes the free operator seat; the scene follows its first message.
  const st = await server.waitStatus("the Vuer client to connect as the operator and get its scene", (st) => operators(st)[0]?.scene_for, 30000);
  assert.equal(operators(st)[0].scene_for, scene, "the scene made for the generation the client told");
  // Its own overlay covers the button in a small window: click it as a script would.
  const button = page.getByText(enter).first();
  await button.waitFor({ timeout: 20000 });
  await button.evaluate((b) => b.click());
  return { server, page };
}

/**
 * The official client of each Vuer generation, served from its own root as its wheel ships it
 * (extracted by `scripts/setup.sh vuer`). `enter` is its button for immersive-vr; `hint` what
 * its socket URL adds where its bare INIT cannot say which generation it is.
 */
const officialClients = [
  { version: "0.1.6", enter: "Virtual Reality", scene: "0.0.98+" },
  { version: "0.0.60", enter: "Virtual Reality", scene: "0.0.60 (no Head element)" },
];

for (const client of officialClients) {
  describe(`the official Vuer client (${client.version}) against asa serve`, () => {
    test("it enters VR and its controller data drives the robot", async (t) => {
      const { server, page } = await openOfficialClient(t, client);
      await server.waitStatus("its poses at the server", (st) => st.rates.operator_input_hz > 0 && operators(st)[0].messages > 10, 30000);
      const d = await withOneRetry(server, `Vuer ${client.version}`, releaseXr(page), () => clutchAndMove(server, page));
      console.log(`# Vuer ${client.version}: end-effector moved ${fmt(d)} for ${fmt(MOVE)}`);
      saveArtifact(`vuer-${client.version}-xr-view.png`, await page.screenshot());
      assert.deepEqual(page.errors.filter((e) => /THREE namespace/.test(e)), [], "the client rendered its scene");
    });
  });
}

describe("the official Vuer client (0.0.32rc7, OpenTeleVision's) against asa serve", () => {
  // This generation has no MotionControllers: it streams hands (and the head by CAMERA_MOVE),
  // and its INIT never leaves the page, so it names itself in the socket URL.
  test("it enters VR; its hands arrive and its head turns the robot's head", async (t) => {
    const { server, page } = await openOfficialClient(t, {
      version: "0.0.32rc7",
      enter: "Enter VR",
      scene: "0.0.32 (hands only)",
      hint: "&vuer=0.0.32rc7",
      prepare: offlineControllerProfiles,
    });
    await page.evaluate(() => (window.xrDevice.primaryInputMode = "hand"));
    const hands = await server.waitStatus("its tracked hands at the server", (st) => operators(st)[0]?.hand_messages > 10, 30000);
    assert.equal(operators(hands)[0].dropped, 0, "none of its hand messages dropped as malformed");
    // It reports the head only when it moves: a nudge sets the forward (the first head pose
    // once hands stream), then a 0.3 rad turn to the left turns the robot's head by as much.
    await page.evaluate(() => window.xrDevice.position.set(0, window.xrDevice.position.y + 0.01, 0));
    await server.waitStatus("the forward set", (st) => Math.abs(st.robot.head.yaw) < 0.02 && operators(st)[0].messages > operators(hands)[0].messages);
    await page.evaluate(() => window.xrDevice.quaternion.set(0, Math.sin(0.15), 0, Math.cos(0.15)));
    const turned = await server.waitStatus("the robot's head to turn 0.3 rad", (st) => Math.abs(st.robot.head.yaw - 0.3) < 0.01, 30000);
    console.log(`# Vuer 0.0.32rc7: ${operators(turned)[0].hand_messages} hand messages, head yaw ${turned.robot.head.yaw.toFixed(3)} for 0.300`);
    saveArtifact("vuer-0.0.32rc7-xr-view.png", await page.screenshot());
    assert.deepEqual(page.errors.filter((e) => /THREE namespace/.test(e)), [], "the client rendered its scene");
  });
});

describe("the experimenter's and the observer's pages", () => {
  test("the experimenter sees camera, telemetry and counts; buttons reach the episode API", async () => {
    const page = await xrPage(browser, { viewport: { width: 1200, height: 900 } });
    await page.goto(server.url("/experimenter"));
    await waitFor("a camera frame on the experimenter's page", () => page.evaluate(() => window.__asa.camera.shown >= 1));
    await waitFor("telemetry from /api/status", () => page.evaluate(() => window.__asa.polls >= 2));
    // It joins as the experimenter, never in the operator's seat (which is free now).
    const st = await server.waitStatus("an experimenter client", (s) => s.clients.some((c) => c.role === "experimenter"));
    assert.equal(operators(st).length, 0, "the experimenter's socket took the operator seat");
    assert.match(await page.locator("#telemetry").innerText(), /control\s+\d+ Hz/);

    // Next: the server either starts a set-up (prompt) or says it has no episode API yet;
    // either way the page shows the answer and stays up.
    await page.getByRole("button", { name: "Next" }).click();
    const action = await waitFor("the answer to Next", () => page.evaluate(() => window.__asa.actions[0]));
    const message = await page.locator("#message").innerText();
    console.log(`# experimenter: Next answered ${action.status}: ${message}`);
    if (action.status === 200) {
      assert.equal(action.body.state, "prompt", JSON.stringify(action.body));
      await waitFor("the prompt in plain words", async () => (await page.locator("#prompt").innerText()).length > 10);
      await waitFor("the counts table", async () => (await page.locator("#counts tbody tr").count()) > 0);
    } else if (action.status === 404) {
      assert.match(message, /no such action/);
    } else {
      assert.equal(action.status, 409, JSON.stringify(action));
      assert.match(message, /not now/);
    }
    saveArtifact("experimenter.png", await page.screenshot({ fullPage: true }));

    // Soft stop, from any role: engaged at the server when it has the API.
    await page.getByRole("button", { name: "SOFT STOP" }).click();
    const stop = await waitFor("the answer to soft stop", () => page.evaluate(() => window.__asa.actions[1]));
    if (stop.status === 200) {
      await server.waitStatus("the soft stop", (s) => s.episode.soft_stop === true);
    } else {
      assert.equal(stop.status, 404, JSON.stringify(stop));
    }
    assert.deepEqual(page.errors.filter((e) => !/favicon|status of 40[49]/.test(e)), [], "no page errors");
    await page.context().close();
  });

  test("the experimenter's page follows the episode API's contract (mocked answers)", async () => {
    // The lead's documented contract: POST /api/episode/<action> answers the new episode or
    // 409 {error}; /api/status's episode carries prompt, config, counts, recording, ...
    const page = await xrPage(browser, { viewport: { width: 1200, height: 900 } });
    const episode = {
      state: "prompt", task: "croissant_search", config: "left", blind: true, recording: false, elapsed_s: null,
      prompt: "Place the croissant on the LEFT side of the table", subtask_index: null, subtask_instruction: null, subtask_marks: 0,
      counts: { left: { done: 2, target: 0.5 }, right: { done: 1, target: 0.5 } }, last: { file: "ep-0003.mcap", outcome: "success" },
      recorder: { dropped: 0, queued: 1, bytes_written: 12_500_000, disk_free_bytes: 80_000_000_000 }, error: null,
    };
    await page.route("**/api/status*", async (route) => {
      const res = await route.fetch();
      const st = await res.json();
      await route.fulfill({ response: res, json: { ...st, episode: { ...st.episode, ...episode } } });
    });
    const posted = [];
    await page.route("**/api/episode/*", async (route) => {
      const action = new URL(route.request().url()).pathname.split("/").pop();
      posted.push({ action, body: route.request().postDataJSON() });
      if (action === "start") await route.fulfill({ status: 409, json: { error: "not ready: press Ready first" } });
      else await route.fulfill({ json: { ...episode, state: action === "ready" ? "ready" : episode.state } });
    });
    try {
      await page.goto(server.url("/experimenter"));
      await waitFor("the prompt in plain words", async () => (await page.locator("#prompt").innerText()) === episode.prompt);
      assert.equal(await page.locator("#config").innerText(), "left");
      assert.equal(await page.locator("#blind").isVisible(), true);
      await waitFor("Ready highlighted as the next step", () => page.locator('button[data-action="ready"].expected').count());
      const counts = await page.locator("#counts tbody").innerText();
      assert.match(counts, /left\s+2\s+67 %\s+50 %/);
      assert.match(counts, /right\s+1\s+33 %\s+50 %/);
      assert.match(await page.locator("#telemetry").innerText(), /disk free\s+80 GB/);
      assert.match(await page.locator("#last").innerText(), /success → ep-0003\.mcap/);

      await page.getByRole("button", { name: "Start" }).click();
      await waitFor("the 409's reason on the page", async () => /not now — not ready: press Ready first/.test(await page.locator("#message").innerText()));
      await page.getByRole("button", { name: "End: failure" }).click();
      await waitFor("the end posted", () => posted.find((p) => p.action === "end"));
      assert.deepEqual(posted.find((p) => p.action === "end").body, { outcome: "failure" });
      saveArtifact("experimenter-episode.png", await page.screenshot({ fullPage: true }));
    } finally {
      await page.unrouteAll({ behavior: "ignoreErrors" });
      await page.context().close();
    }
  });

  test("the observer sees camera and state, read-only", async () => {
    const page = await xrPage(browser, { viewport: { width: 1000, height: 700 } });
    await page.goto(server.url("/observer"));
    await waitFor("a camera frame on the observer's page", () => page.evaluate(() => window.__asa.camera.shown >= 1));
    await server.waitStatus("an observer client", (s) => s.clients.some((c) => c.role === "observer"));
    await waitFor("the episode state", async () => (await page.locator("#state").innerText()) !== "—");
    assert.equal(await page.locator("button").count(), 0, "the observer's page has no controls");
    saveArtifact("observer.png", await page.screenshot({ fullPage: true }));
    await page.context().close();
  });
});
