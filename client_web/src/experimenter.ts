/**
 * The experimenter's page (`/experimenter?token=…`): the set-up to make in plain words, the
 * episode buttons, the counts per config against the target distribution, the live camera,
 * the soft stop and the telemetry.
 *
 * The server decides what is allowed: a button that does not fit the episode's state gets a
 * 409 and its reason is shown. The button the protocol expects next is highlighted.
 */
import { apiUrl } from "./connection";
import { sketchSvg } from "./sketch";
import { debug, escapeHtml, renderEpisode, renderTelemetry, startCamera, startStatus, text } from "./panels";
import { autonomyRows, countRows, type EpisodeStatus, type Status } from "./status";

const page = new URL(location.href);

/** What the protocol expects next in each state (highlight only; the server enforces). */
export const NEXT_ACTION: Record<string, string[]> = {
  idle: ["next"],
  prompt: ["ready"],
  ready: ["start"],
  running: ["end:success", "end:failure", "mark"],
};

const actions = debug as typeof debug & { actions: { action: string; status: number; body: unknown }[] };
actions.actions = [];

/** POSTs one episode action; shows the server's answer (the new episode, or why not). */
async function post(action: string, body?: unknown): Promise<void> {
  const path =
    action === "soft_stop" ? "/api/soft_stop" : action.startsWith("autonomy:") ? `/api/autonomy/${action.slice(9)}` : `/api/episode/${action}`;
  const label = body && typeof body === "object" && "outcome" in body ? `${action} (${String((body as { outcome: string }).outcome)})` : action;
  text("message", `${label}…`);
  let status = 0;
  let answer: unknown = null;
  try {
    const res = await fetch(apiUrl(page, path), {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify(body ?? {}),
    });
    status = res.status;
    answer = await res.json().catch(() => null);
  } catch (e) {
    answer = { error: e instanceof Error ? e.message : String(e) };
  }
  actions.actions.push({ action: label, status, body: answer });
  const err = answer && typeof answer === "object" && "error" in answer ? String((answer as { error: unknown }).error) : null;
  if (status >= 200 && status < 300) {
    text("message", `${label}: done`);
    const ep = answer as EpisodeStatus | null;
    if (ep && typeof ep === "object" && typeof ep.state === "string") render({ ...(last ?? {}), episode: { ...(last?.episode ?? {}), ...ep } }, lastRtt);
  } else if (status === 404) {
    text("message", `${label}: this server has no such action (episode workflow not available)`);
  } else if (status === 409) {
    text("message", `${label}: not now — ${err ?? "not allowed in this state"}`);
  } else {
    text("message", `${label}: failed (${status || "no answer"})${err ? ` — ${err}` : ""}`);
  }
  $msg()?.classList.toggle("bad", !(status >= 200 && status < 300));
}

const $msg = () => document.getElementById("message");

for (const b of document.querySelectorAll<HTMLButtonElement>("#buttons button")) {
  b.addEventListener("click", () => {
    const action = b.dataset.action ?? "";
    void post(action, b.dataset.outcome ? { outcome: b.dataset.outcome } : undefined);
  });
}
document.getElementById("soft-stop")?.addEventListener("click", () => void post("soft_stop"));
for (const b of document.querySelectorAll<HTMLButtonElement>("#autonomy-buttons button")) {
  b.addEventListener("click", () => void post(`autonomy:${b.dataset.autonomy ?? ""}`));
}

function renderAutonomy(st: Status | null) {
  const card = document.getElementById("autonomy-card");
  const rows = autonomyRows(st?.autonomy);
  if (card) card.hidden = rows.length === 0;
  const table = document.getElementById("autonomy");
  if (!table) return;
  const html = rows.map(([k, v]) => `<tr><th>${escapeHtml(k)}</th><td>${escapeHtml(v)}</td></tr>`).join("");
  if (table.innerHTML !== html) table.innerHTML = html;
}

let last: Status | null = null;
let lastRtt: number | null = null;

function renderCounts(ep: EpisodeStatus | undefined) {
  const body = document.querySelector("#counts tbody");
  if (!body) return;
  const rows = countRows(ep?.counts);
  const pct = (x: number | null) => (x === null ? "—" : `${Math.round(x * 100)} %`);
  const html =
    rows.length === 0
      ? `<tr><td colspan="4" class="muted">no counts reported</td></tr>`
      : rows
          .map((r) => {
            const current = ep?.config === r.config ? ' class="current"' : "";
            return `<tr${current}><td>${escapeHtml(r.config)}</td><td>${r.done}</td><td>${pct(r.share)}</td><td>${pct(r.target)}</td></tr>`;
          })
          .join("");
  if (body.innerHTML !== html) body.innerHTML = html;
}

function renderClients(st: Status | null) {
  const body = document.querySelector("#clients tbody");
  if (!body) return;
  const html = (st?.clients ?? [])
    .map((c) => `<tr><td>${c.id ?? ""}</td><td>${escapeHtml(c.role ?? "")}</td><td>${escapeHtml(c.peer ?? "")}</td><td>${c.messages ?? ""}</td><td>${c.dropped ?? ""}</td><td>${c.frames_sent ?? ""}</td></tr>`)
    .join("");
  if (body.innerHTML !== html) body.innerHTML = html;
}

function render(st: Status | null, rtt: number | null) {
  last = st;
  lastRtt = rtt;
  renderEpisode(st, { emptyPrompt: "No episode yet. Press Next for the next set-up." });
  renderCounts(st?.episode);
  const sketch = document.getElementById("sketch");
  const svg = sketchSvg(st?.episode?.placements);
  if (sketch && sketch.innerHTML !== svg) sketch.innerHTML = svg;
  renderTelemetry(st, rtt);
  renderClients(st);
  renderAutonomy(st);
  const expected = NEXT_ACTION[st?.episode?.state ?? ""] ?? [];
  for (const b of document.querySelectorAll<HTMLButtonElement>("#buttons button")) {
    const id = b.dataset.outcome ? `${b.dataset.action}:${b.dataset.outcome}` : (b.dataset.action ?? "");
    b.classList.toggle("expected", expected.includes(id));
  }
  const stop = document.getElementById("soft-stop");
  stop?.classList.toggle("engaged", st?.episode?.soft_stop === true);
}

startCamera(page, "experimenter");
startStatus(page, render);
