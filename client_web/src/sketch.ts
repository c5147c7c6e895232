/**
 * The experimenter's top-down sketch of the next episode's scene: where each object goes
 * (`episode.placements`, drawn by the server from the scene seed), seen from above with the
 * robot at the origin facing up the page (the world's +x), its left to the left (+y). A lab
 * with a real robot sets the same scene by hand from it; the twin sets it up itself.
 */
import { escapeHtml } from "./html";

export interface Placement {
  object?: string;
  pos?: number[];
  yaw?: number;
}

/** An SVG of `placements` (empty for none). Scale: the farthest object fits, at least 1 m. */
export function sketchSvg(placements: Placement[] | null | undefined, size = 220): string {
  const items = (placements ?? []).filter(
    (p) => typeof p.object === "string" && Array.isArray(p.pos) && p.pos.length >= 2 && p.pos.every(Number.isFinite),
  );
  if (items.length === 0) return "";
  const reach = Math.max(1, ...items.map((p) => Math.hypot(p.pos![0], p.pos![1]))) * 1.15;
  const half = size / 2;
  const px = (m: number) => (m / reach) * half;
  // World (x forward, y left) to the page (up, left).
  const at = (x: number, y: number) => [half - px(y), half - px(x)];
  const round = (v: number) => Math.round(v * 10) / 10;
  const marks = items.map((p) => {
    const [cx, cy] = at(p.pos![0], p.pos![1]);
    const yaw = Number.isFinite(p.yaw) ? (p.yaw as number) : 0;
    const [hx, hy] = at(p.pos![0] + 0.12 * Math.cos(yaw) * reach, p.pos![1] + 0.12 * Math.sin(yaw) * reach);
    const label = `${p.object} (${round(p.pos![0])}, ${round(p.pos![1])}) m`;
    // Clutter the draw stands on free surface: set it too, but it is not the task's.
    const cls = p.object!.startsWith("distractor_") ? "placement distractor" : "placement";
    return (
      `<g class="${cls}"><circle cx="${round(cx)}" cy="${round(cy)}" r="5"/>` +
      `<line x1="${round(cx)}" y1="${round(cy)}" x2="${round(hx)}" y2="${round(hy)}"/>` +
      `<text x="${round(cx + 8)}" y="${round(cy + 4)}">${escapeHtml(label)}</text></g>`
    );
  });
  const robot = `<polygon class="robot" points="${half},${half - 9} ${half - 7},${half + 6} ${half + 7},${half + 6}"/>`;
  return (
    `<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 ${size} ${size}" width="${size}" height="${size}" ` +
    `role="img" aria-label="where each object goes, seen from above">` +
    `<rect class="floor" x="0" y="0" width="${size}" height="${size}"/>${robot}${marks.join("")}</svg>`
  );
}
