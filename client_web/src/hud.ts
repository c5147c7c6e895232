/**
 * The operator's heads-up display: what the operator must know without taking the headset
 * off. The text is decided by `hudModel` (pure, tested) and painted on a canvas that the
 * operator page shows as a head-locked plane, in VR and on the desktop alike.
 *
 * Blind protocol: the HUD never shows the episode's prompt or config (the operator must not
 * learn the set-up); only the current sub-task instruction.
 */
import type { ConnState } from "./connection";
import { formatElapsed, formatMs, type Status } from "./status";

export interface HudInput {
  conn: ConnState;
  status: Status | null;
  /** Round trip of the last /api/status request (ms). */
  rttMs: number | null;
  /** Camera frames per second arriving at this page. */
  cameraFps: number;
}

export interface HudModel {
  /** Top line: connection and latencies. */
  link: string;
  linkOk: boolean;
  /** Episode state, upper case, and the timer. */
  state: string;
  timer: string;
  recording: boolean;
  instruction: string;
  clutch: [boolean, boolean];
  softStop: boolean;
  blind: boolean;
}

const CONN_TEXT: Record<ConnState, string> = {
  connecting: "connecting…",
  open: "connected",
  closed: "reconnecting…",
  refused: "refused (token? another operator?)",
};

export function hudModel(h: HudInput): HudModel {
  const ep = h.status?.episode;
  const lat = h.status?.latency_us;
  const parts = [CONN_TEXT[h.conn]];
  if (h.status === null && h.conn === "open") parts.push("no status");
  if (lat) parts.push(`in→cmd ${formatMs(lat.input_to_command_us)}`, `cam→net ${formatMs(lat.camera_to_socket_us)}`);
  if (h.rttMs !== null) parts.push(`rtt ${Math.round(h.rttMs)} ms`);
  parts.push(`cam ${h.cameraFps.toFixed(0)} fps`);
  const instruction =
    ep?.subtask_instruction ??
    (ep?.state === "running" ? `sub-task ${(ep.subtask_index ?? 0) + 1}` : ep?.state === "idle" || !ep?.state ? "waiting for the experimenter" : "");
  return {
    link: parts.join(" · "),
    linkOk: h.conn === "open" && h.status !== null,
    state: (ep?.state ?? "unknown").toUpperCase(),
    timer: formatElapsed(ep?.elapsed_s),
    recording: ep?.recording === true,
    instruction,
    clutch: h.status?.robot?.clutch ?? [false, false],
    softStop: ep?.soft_stop === true,
    blind: ep?.blind === true,
  };
}

/** The HUD as plain text, for tests and logs. */
export function hudText(m: HudModel): string {
  return [
    m.link,
    `${m.state} ${m.timer}${m.recording ? " REC" : ""}${m.softStop ? " SOFT-STOP" : ""}${m.blind ? " BLIND" : ""}`,
    m.instruction,
    `clutch L ${m.clutch[0] ? "on" : "off"} R ${m.clutch[1] ? "on" : "off"}`,
  ].join("\n");
}

/** Paints the model on a 1024×320 canvas (dark panel, readable at arm's length in VR). */
export function paintHud(ctx: CanvasRenderingContext2D, m: HudModel): void {
  const { width: w, height: h } = ctx.canvas;
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = "rgba(10, 14, 20, 0.82)";
  roundRect(ctx, 0, 0, w, h, 28);
  ctx.fill();
  ctx.textBaseline = "middle";
  ctx.font = "28px sans-serif";
  ctx.fillStyle = m.linkOk ? "#8fd18f" : "#ff8a6a";
  ctx.fillText(`${m.linkOk ? "●" : "○"} ${m.link}`, 32, 40, w - 64);

  ctx.font = "bold 56px sans-serif";
  ctx.fillStyle = "#ffffff";
  ctx.fillText(m.state, 32, 112);
  ctx.font = "56px monospace";
  ctx.fillText(m.timer, 520, 112);
  if (m.recording) {
    ctx.fillStyle = "#ff4040";
    ctx.font = "bold 48px sans-serif";
    ctx.fillText("● REC", 800, 112);
  }
  ctx.font = "40px sans-serif";
  ctx.fillStyle = "#ffe08a";
  ctx.fillText(m.instruction, 32, 184, w - 64);

  ctx.font = "36px sans-serif";
  const clutch = (label: string, on: boolean, x: number) => {
    ctx.fillStyle = on ? "#47c76b" : "#3a4250";
    roundRect(ctx, x, 232, 200, 60, 14);
    ctx.fill();
    ctx.fillStyle = "#ffffff";
    ctx.fillText(`${label} ${on ? "clutch" : "hold"}`, x + 18, 262);
  };
  clutch("L", m.clutch[0], 32);
  clutch("R", m.clutch[1], 252);
  if (m.softStop) {
    ctx.fillStyle = "#ff4040";
    ctx.font = "bold 44px sans-serif";
    ctx.fillText("SOFT STOP", 500, 262);
  } else if (m.blind) {
    ctx.fillStyle = "#9aa4b2";
    ctx.font = "bold 44px sans-serif";
    ctx.fillText("VIEW BLANKED", 500, 262);
  }
}

function roundRect(ctx: CanvasRenderingContext2D, x: number, y: number, w: number, h: number, r: number) {
  ctx.beginPath();
  ctx.moveTo(x + r, y);
  ctx.arcTo(x + w, y, x + w, y + h, r);
  ctx.arcTo(x + w, y + h, x, y + h, r);
  ctx.arcTo(x, y + h, x, y, r);
  ctx.arcTo(x, y, x + w, y, r);
  ctx.closePath();
}
