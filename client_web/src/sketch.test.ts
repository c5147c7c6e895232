import { describe, expect, it } from "vitest";
import { sketchSvg } from "./sketch";

describe("the scene sketch", () => {
  it("draws each object where it goes, the robot at the centre facing up", () => {
    const svg = sketchSvg([
      { object: "croissant", pos: [0.38, 0.62, 0.775], yaw: 1.57 },
      { object: "plate", pos: [0.5, -0.1, 0.75], yaw: 0 },
    ]);
    expect(svg).toContain("<svg");
    expect(svg).toContain("croissant (0.4, 0.6) m");
    expect(svg).toContain("plate (0.5, -0.1) m");
    // The croissant on the robot's left (+y) is left of the centre, ahead of it (+x) above.
    const circle = /<circle cx="([\d.]+)" cy="([\d.]+)"/.exec(svg);
    expect(circle).not.toBeNull();
    expect(Number(circle![1])).toBeLessThan(110);
    expect(Number(circle![2])).toBeLessThan(110);
  });

  it("marks the distractors apart from the task's objects", () => {
    const svg = sketchSvg([
      { object: "croissant", pos: [0.45, 0.7, 0.775], yaw: 0.3 },
      { object: "distractor_box", pos: [0.8, -0.4, 0.78], yaw: 1 },
    ]);
    expect(svg).toContain('<g class="placement distractor"><circle');
    expect(svg).toContain("distractor_box (0.8, -0.4) m");
    expect(svg.match(/class="placement"/g)?.length).toBe(1);
  });

  it("draws nothing without placements and skips what is not one", () => {
    expect(sketchSvg([])).toBe("");
    expect(sketchSvg(null)).toBe("");
    expect(sketchSvg([{ object: "x" }, { pos: [1, 2] }])).toBe("");
    expect(sketchSvg([{ object: "<b>", pos: [1, 0] }])).toContain("&lt;b&gt;");
  });
});
