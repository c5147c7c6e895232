/**
 * `/api/status` as the pages read it, polled a few times a second. Every field is optional
 * here: the server grows (the episode workflow adds prompt, counts, recorder, ...), and a page
 * must keep working against an older or newer server, showing what it gets.
 */
import { apiUrl } from "./connection";

export interface EndEffector {
  position?: number[];
  quaternion?: number[];
}

export interface EpisodeStatus {
  state?: string;
  task?: string;
  config?: string | null;
  prompt?: string | null;
  /** Where each object goes for the drawn config (the scene sketch). */
  placements?: { object?: string; pos?: number[]; yaw?: number }[];
  blind?: boolean;
  recording?: boolean;
  elapsed_s?: number | null;
  subtask_index?: number | null;
  subtask_instruction?: string | null;
  subtask_marks?: number;
  soft_stop?: boolean;
  counts?: Record<string, { done?: number; target?: number }>;
  last?: { file?: string; outcome?: string } | null;
  recorder?: { dropped?: number; queued?: number; bytes_written?: number; disk_free_bytes?: number } | null;
  error?: string | null;
}

export interface ClientInfo {
  id?: number;
  role?: string;
  peer?: string;
  messages?: number;
  dropped?: number;
  frames_sent?: number;
  decode_us?: number;
  camera_to_socket_us?: number;
}

export interface Status {
  robot?: {
    name?: string;
    joint_positions?: Record<string, number>;
    end_effectors?: { left?: EndEffector; right?: EndEffector };
    head?: { yaw?: number; pitch?: number };
    chassis?: { x?: number; y?: number; theta?: number; v?: number; omega?: number };
    clutch?: [boolean, boolean];
  };
  episode?: EpisodeStatus;
  clients?: ClientInfo[];
  rates?: { control_hz?: number; camera_hz?: number; operator_input_hz?: number };
  latency_us?: {
    input_to_command_us?: number;
    input_to_command_max_us?: number;
    decode_us?: number;
    map_ik_us?: number;
    send_us?: number;
    camera_to_socket_us?: number;
  };
  task?: string;
  /** Present where `asa serve --policy` hosts a policy. */
  autonomy?: AutonomyStatus | null;
}

/** `autonomy` in /api/status: the hosted policy and the deployment loop's state. */
export interface AutonomyStatus {
  policy?: string;
  engaged?: boolean;
  last_end?: string | null;
  interventions?: number;
  deploy?: {
    step?: number;
    subtask_index?: number;
    instruction?: string;
    cognitive?: number | null;
    cognitive_run?: number;
    requests?: number;
    plans?: number;
    refused?: number;
    held_steps?: number;
    chunk_age_steps?: number | null;
    last_infer_ms?: number | null;
    policy?: { discarded_late?: number; reconnects?: number };
    finished?: boolean;
    fault?: string | null;
  } | null;
}

/** The autonomy panel's rows (label, value), or none where no policy is hosted. */
export function autonomyRows(a: AutonomyStatus | null | undefined): [string, string][] {
  if (!a) return [];
  const d = a.deploy ?? null;
  const num = (x: number | null | undefined, digits = 0) => (typeof x === "number" && Number.isFinite(x) ? x.toFixed(digits) : "—");
  const mode = a.engaged ? (d?.fault ? "HOLDING (fault)" : d?.finished ? "finished" : "AUTONOMOUS") : "teleop";
  return [
    ["policy", a.policy ?? "—"],
    ["mode", mode],
    ["instruction", d?.instruction ?? "—"],
    ["sub-task", d ? String((d.subtask_index ?? 0) + 1) : "—"],
    ["cognitive score", d?.cognitive == null ? "—" : `${num(d.cognitive, 2)} (${d.cognitive_run ?? 0} above τ)`],
    ["chunk age", d?.chunk_age_steps == null ? "—" : `${d.chunk_age_steps} steps`],
    ["inference", d?.last_infer_ms == null ? "—" : `${num(d.last_infer_ms, 1)} ms`],
    ["requests / plans / refused", d ? `${d.requests ?? 0} / ${d.plans ?? 0} / ${d.refused ?? 0}` : "—"],
    ["late replies discarded / reconnects", d ? `${d.policy?.discarded_late ?? 0} / ${d.policy?.reconnects ?? 0}` : "—"],
    ["fault", d?.fault ?? "none"],
    ["last end", a.last_end ?? "—"],
    ["interventions", String(a.interventions ?? 0)],
  ];
}

/** mm:ss (or h:mm:ss) of a non-negative number of seconds; "--:--" when unknown. */
export function formatElapsed(s: number | null | undefined): string {
  if (typeof s !== "number" || !Number.isFinite(s) || s < 0) return "--:--";
  const t = Math.floor(s);
  const h = Math.floor(t / 3600);
  const m = Math.floor((t % 3600) / 60);
  const sec = t % 60;
  const mmss = `${String(m).padStart(2, "0")}:${String(sec).padStart(2, "0")}`;
  return h > 0 ? `${h}:${mmss}` : mmss;
}

/** Microseconds as milliseconds for people: "1.2 ms", "35 ms", "—" when unknown. */
export function formatMs(us: number | undefined): string {
  if (typeof us !== "number" || !Number.isFinite(us)) return "—";
  const ms = us / 1000;
  return ms < 10 ? `${ms.toFixed(1)} ms` : `${Math.round(ms)} ms`;
}

export function formatBytes(b: number | undefined): string {
  if (typeof b !== "number" || !Number.isFinite(b)) return "—";
  const units = ["B", "kB", "MB", "GB", "TB"];
  let v = b;
  let i = 0;
  while (v >= 1000 && i < units.length - 1) {
    v /= 1000;
    i++;
  }
  return `${v < 10 && i > 0 ? v.toFixed(1) : Math.round(v)} ${units[i]}`;
}

/** The per-config counts as rows: done, the share of all done, and the target share. */
export function countRows(counts: EpisodeStatus["counts"]): { config: string; done: number; share: number; target: number | null }[] {
  if (!counts) return [];
  const entries = Object.entries(counts);
  const total = entries.reduce((n, [, c]) => n + (c.done ?? 0), 0);
  return entries.map(([config, c]) => ({
    config,
    done: c.done ?? 0,
    share: total > 0 ? (c.done ?? 0) / total : 0,
    target: typeof c.target === "number" ? c.target : null,
  }));
}

/**
 * Polls `/api/status` every `periodMs` (a request never overlaps the previous one) and hands
 * each answer, or null while the server is unreachable, with the round-trip time.
 */
export function pollStatus(page: URL, periodMs: number, onStatus: (s: Status | null, rttMs: number) => void): () => void {
  let stopped = false;
  const url = apiUrl(page, "/api/status");
  const tick = async () => {
    while (!stopped) {
      const t0 = performance.now();
      let st: Status | null = null;
      try {
        const ctl = new AbortController();
        const timer = setTimeout(() => ctl.abort(), 2000);
        const res = await fetch(url, { signal: ctl.signal, cache: "no-store" });
        clearTimeout(timer);
        if (res.ok) st = (await res.json()) as Status;
      } catch {
        st = null;
      }
      const rtt = performance.now() - t0;
      onStatus(st, rtt);
      await new Promise((r) => setTimeout(r, Math.max(0, periodMs - rtt)));
    }
  };
  void tick();
  return () => {
    stopped = true;
  };
}
