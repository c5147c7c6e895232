import { describe, expect, it } from "vitest";
import { hudModel, hudText } from "./hud";
import type { Status } from "./status";

const running: Status = {
  robot: { clutch: [false, true] },
  episode: {
    state: "running", elapsed_s: 83.6, recording: true, subtask_index: 1, subtask_instruction: "Grasp the croissant",
    prompt: "Place the croissant on the LEFT side of the table", config: "left", subtask_marks: 1,
  },
  latency_us: { input_to_command_us: 1234, camera_to_socket_us: 41000 },
};

describe("the operator's HUD", () => {
  it("shows connection, latency in ms, state, timer, recording, instruction and clutches", () => {
    const m = hudModel({ conn: "open", status: running, rttMs: 3.2, cameraFps: 29.6 });
    expect(m).toMatchObject({ state: "RUNNING", timer: "01:23", recording: true, instruction: "Grasp the croissant", clutch: [false, true], linkOk: true, blind: false });
    expect(m.link).toBe("connected · in→cmd 1.2 ms · cam→net 41 ms · rtt 3 ms · cam 30 fps");
    expect(hudText(m)).toContain("clutch L off R on");
  });

  it("never shows the set-up the operator must not know (blind protocol)", () => {
    const text = hudText(hudModel({ conn: "open", status: running, rttMs: 1, cameraFps: 0 }));
    expect(text).not.toContain("LEFT");
    expect(text).not.toContain("left side");
  });

  it("says when the view is blanked, the link is down or nothing is known", () => {
    const blind = hudModel({ conn: "open", status: { episode: { state: "prompt", blind: true } }, rttMs: 1, cameraFps: 0 });
    expect(blind.blind).toBe(true);
    expect(hudText(blind)).toContain("BLIND");
    const down = hudModel({ conn: "closed", status: null, rttMs: null, cameraFps: 0 });
    expect(down).toMatchObject({ linkOk: false, state: "UNKNOWN", timer: "--:--", clutch: [false, false] });
    expect(down.link).toContain("reconnecting");
  });

  it("falls back to the sub-task number while running without an instruction", () => {
    const m = hudModel({ conn: "open", status: { episode: { state: "running", subtask_index: 2 } }, rttMs: 1, cameraFps: 0 });
    expect(m.instruction).toBe("sub-task 3");
  });
});
