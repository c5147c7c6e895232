import { describe, expect, it } from "vitest";
import { countRows, formatBytes, formatElapsed, formatMs } from "./status";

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
