import { describe, expect, it } from "vitest";
import { NewestOnly, RateMeter } from "./camera";

describe("NewestOnly", () => {
  it("decodes the newest frame after the one in flight and skips the rest", async () => {
    const done: number[] = [];
    let release: () => void = () => undefined;
    const q = new NewestOnly<number>(
      (n) =>
        new Promise<void>((r) => {
          release = () => {
            done.push(n);
            r();
          };
        }),
    );
    q.push(1);
    q.push(2);
    q.push(3);
    q.push(4);
    release();
    await new Promise((r) => setTimeout(r, 0));
    release();
    await new Promise((r) => setTimeout(r, 0));
    expect(done).toEqual([1, 4]);
    expect(q.skipped).toBe(2);
  });
});

describe("RateMeter", () => {
  it("counts the last second", () => {
    const m = new RateMeter();
    for (const t of [0, 100, 200, 1150]) m.tick(t);
    expect(m.rate(1150)).toBe(2);
    expect(m.rate(5000)).toBe(0);
  });
});
