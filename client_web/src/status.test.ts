import { describe, expect, it } from "vitest";
import { autonomyRows, countRows, formatBytes, formatElapsed, formatMs } from "./status";

describe("status formatting", () => {
  it("timers, latencies and sizes for people", () => {
    expect(formatElapsed(0)).toBe("00:00");
    expect(formatElapsed(65.9)).toBe("01:05");
    expect(formatElapsed(3723)).toBe("1:02:03");
    expect(formatElapsed(undefined)).toBe("--:--");
    expect(formatElapsed(-1)).toBe("--:--");
    expect(formatMs(860)).toBe("0.9 ms");
    expect(formatMs(35_400)).toBe("35 ms");
    expect(formatMs(undefined)).toBe("—");
    expect(formatBytes(999)).toBe("999 B");
    expect(formatBytes(1_500_000)).toBe("1.5 MB");
    expect(formatBytes(250_000_000_000)).toBe("250 GB");
  });

  it("per-config counts against the target distribution", () => {
    const rows = countRows({ left: { done: 3, target: 0.5 }, right: { done: 1, target: 0.5 }, none: {} });
    expect(rows).toEqual([
      { config: "left", done: 3, share: 0.75, target: 0.5 },
      { config: "right", done: 1, share: 0.25, target: 0.5 },
      { config: "none", done: 0, share: 0, target: null },
    ]);
    expect(countRows(undefined)).toEqual([]);
  });
});

describe("autonomyRows", () => {
  it("is empty where no policy is hosted", () => {
    expect(autonomyRows(undefined)).toEqual([]);
    expect(autonomyRows(null)).toEqual([]);
  });
  it("says what the policy is doing, and why it holds", () => {
    const rows = Object.fromEntries(
      autonomyRows({
        policy: "ws://127.0.0.1:8000/",
        engaged: true,
        interventions: 1,
        deploy: { instruction: "Search the table for the croissant.", subtask_index: 0, cognitive: 0.8, cognitive_run: 2, chunk_age_steps: 4, last_infer_ms: 12.5, requests: 9, plans: 8, refused: 0, fault: "no policy reply within 1000 ms" },
      }),
    );
    expect(rows["mode"]).toBe("HOLDING (fault)");
    expect(rows["cognitive score"]).toBe("0.80 (2 above τ)");
    expect(rows["chunk age"]).toBe("4 steps");
    expect(rows["requests / plans / refused"]).toBe("9 / 8 / 0");
    expect(rows["fault"]).toContain("no policy reply");
    expect(autonomyRows({ engaged: false })[1]).toEqual(["mode", "teleop"]);
  });
});
