//! The experimenter's actions as an HTTP API (the experimenter page uses it; scripts can
//! drive it): `POST /api/episode/{next,ready,start,mark,end}` and `POST /api/soft_stop`.
//!
//! Every reply carries the `episode` object of `/api/status`, so a caller sees the state it
//! caused. A step the current phase does not allow is `409` with `{"error", "episode"}`; a
//! malformed body is `400`. Starting and ending touch the disk only off the shared lock.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::json;

use asa_recorder::{EpisodeWriter, Outcome};

use super::control::{ProbeSample, percentile};
use super::{Access, AppState, auth};
use crate::episode::FlowError;

/// Body of `/api/episode/end`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EndBody {
    outcome: String,
    /// Draw the next prompt at once (default true: the protocol goes on).
    #[serde(default = "yes")]
    next: bool,
}

/// Body of `/api/soft_stop` (optional): `{"stop": false}` resumes.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SoftStopBody {
    #[serde(default = "yes")]
    stop: bool,
}

fn yes() -> bool {
    true
}

fn now_ns() -> u64 {
    asa_recorder::layout::now_ns()
}

fn view_of(state: &AppState) -> serde_json::Value {
    match state.flow.lock() {
        Ok(f) => serde_json::to_value(f.view()).unwrap_or_default(),
        Err(_) => json!(null),
    }
}

fn reply(state: &AppState, result: Result<(), FlowError>) -> Response {
    let episode = view_of(state);
    match result {
        Ok(()) => Json(episode).into_response(),
        Err(e @ FlowError::NotNow { .. }) => {
            (StatusCode::CONFLICT, Json(json!({"error": e.to_string(), "episode": episode}))).into_response()
        }
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, Json(json!({"error": e.to_string(), "episode": episode})))
            .into_response(),
    }
}

/// The token check of every API call, answered in JSON.
fn authorized(state: &AppState, q: &Access, headers: &HeaderMap) -> Result<(), Response> {
    auth::check(&state.token, q.token.as_deref(), headers)
        .map_err(|code| (code, Json(json!({"error": "a valid ?token= is required"}))).into_response())
}

fn bad_request(msg: String) -> Response {
    (StatusCode::BAD_REQUEST, Json(json!({"error": msg}))).into_response()
}

fn internal() -> Response {
    (StatusCode::INTERNAL_SERVER_ERROR, Json(json!({"error": "the episode state is poisoned (a thread panicked)"})))
        .into_response()
}

/// Parses an optional JSON body; an empty body is the default.
fn body<T: for<'de> Deserialize<'de> + Default>(bytes: &[u8]) -> Result<T, String> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Ok(T::default());
    }
    serde_json::from_slice(bytes).map_err(|e| format!("bad JSON body: {e}"))
}

pub async fn episode_action(
    State(state): State<Arc<AppState>>,
    Path(action): Path<String>,
    Query(q): Query<Access>,
    headers: HeaderMap,
    bytes: Bytes,
) -> Response {
    if let Err(refused) = authorized(&state, &q, &headers) {
        return refused;
    }
    let result = match action.as_str() {
        "next" => state.flow.lock().map(|mut f| f.next(now_ns())),
        "ready" => state.flow.lock().map(|mut f| f.ready(now_ns())),
        "mark" => state.flow.lock().map(|mut f| f.mark(now_ns(), true)),
        "start" => return start(&state).await,
        "end" => {
            let parsed = if bytes.iter().all(u8::is_ascii_whitespace) {
                Err("end needs a body: {\"outcome\": \"success\" | \"failure\" | \"discard\"}".to_owned())
            } else {
                serde_json::from_slice::<EndBody>(&bytes).map_err(|e| format!("bad JSON body: {e}"))
            };
            let b = match parsed {
                Ok(b) => b,
                Err(e) => return bad_request(e),
            };
            let outcome = match b.outcome.parse::<Outcome>() {
                Ok(o) => o,
                Err(e) => return bad_request(e),
            };
            return end(&state, outcome, b.next).await;
        }
        other => {
            return (
                StatusCode::NOT_FOUND,
                Json(json!({"error": format!("no episode action {other:?} (next, ready, start, mark, end)")})),
            )
                .into_response();
        }
    };
    match result {
        Ok(r) => reply(&state, r),
        Err(_) => internal(),
    }
}

/// Creates the episode file off the lock, then grants the view and starts recording.
async fn start(state: &Arc<AppState>) -> Response {
    let begun = match state.flow.lock() {
        Ok(mut f) => f.begin_start(now_ns()).map(|m| (m, f.options().writer.clone())),
        Err(_) => return internal(),
    };
    let (meta, opts) = match begun {
        Ok(x) => x,
        Err(e) => return reply(state, Err(e)),
    };
    let data = state.data.clone();
    let m2 = meta.clone();
    let created =
        tokio::task::spawn_blocking(move || EpisodeWriter::create(&data, &m2, &opts).map_err(|e| e.to_string()))
            .await
            .unwrap_or_else(|e| Err(format!("the writer task failed: {e}")));
    let result = match state.flow.lock() {
        Ok(mut f) => f.finish_start(created, meta, now_ns()),
        Err(_) => return internal(),
    };
    reply(state, result)
}

/// Ends the episode now; the footer and rename happen in the background.
async fn end(state: &Arc<AppState>, outcome: Outcome, next: bool) -> Response {
    let ended = match state.flow.lock() {
        Ok(mut f) => f.end(outcome, now_ns(), next),
        Err(_) => return internal(),
    };
    let (writer, meta) = match ended {
        Ok(x) => x,
        Err(e) => return reply(state, Err(e)),
    };
    // Handing the finish to the writer thread may wait for room in its queue: not here.
    let pending = match tokio::task::spawn_blocking(move || writer.finish_in_background(meta)).await {
        Ok(p) => p,
        Err(e) => return reply(state, Err(FlowError::Recorder(format!("the finish task failed: {e}")))),
    };
    match state.flow.lock() {
        Ok(mut f) => f.finishing(pending),
        Err(_) => return internal(),
    }
    reply(state, Ok(()))
}

/// Soft stop from the experimenter page: everything holds where it is.
pub async fn soft_stop(
    State(state): State<Arc<AppState>>,
    Query(q): Query<Access>,
    headers: HeaderMap,
    bytes: Bytes,
) -> Response {
    if let Err(refused) = authorized(&state, &q, &headers) {
        return refused;
    }
    let b: SoftStopBody = match body(&bytes) {
        Ok(b) => b,
        Err(e) => return bad_request(e),
    };
    state.requests.soft_stop.store(if b.stop { 1 } else { 2 }, Ordering::SeqCst);
    Json(json!({"soft_stop": b.stop})).into_response()
}

/// What the control loop has to pick up from the API.
#[derive(Debug, Default)]
pub struct Requests {
    /// 0 nothing, 1 stop, 2 resume.
    pub soft_stop: std::sync::atomic::AtomicU8,
    /// 0 nothing, 1 start, 2 stop, 3 resume (autonomous mode).
    pub autonomy: std::sync::atomic::AtomicU8,
}

/// `POST /api/autonomy/{start,stop,resume}`: the policy takes the robot from where it stands,
/// gives it back (teleop holds it at the last command), or plans again after a fault. Refused
/// when `asa serve` hosts no policy (`--policy`).
pub async fn autonomy_action(
    State(state): State<Arc<AppState>>,
    Path(action): Path<String>,
    Query(q): Query<Access>,
    headers: HeaderMap,
) -> Response {
    if let Err(refused) = authorized(&state, &q, &headers) {
        return refused;
    }
    if !state.autonomy_hosted {
        return (
            StatusCode::CONFLICT,
            Json(json!({"error": "no policy is hosted: start asa serve with --policy ws://HOST:PORT"})),
        )
            .into_response();
    }
    let code = match action.as_str() {
        "start" => 1,
        "stop" => 2,
        "resume" => 3,
        other => return bad_request(format!("unknown autonomy action {other:?} (start, stop or resume)")),
    };
    state.requests.autonomy.store(code, Ordering::SeqCst);
    Json(json!({"autonomy": action})).into_response()
}

/// `GET /api/latency`: send → command of every input a client stamped with `probe`
/// (CLOCK_MONOTONIC ns at send) — the end-to-end figure `asa bench teleop` reports — and the
/// server's share (socket read → command).
pub async fn latency(State(state): State<Arc<AppState>>, Query(q): Query<Access>, headers: HeaderMap) -> Response {
    if let Err(refused) = authorized(&state, &q, &headers) {
        return refused;
    }
    // Copied under the lock, sorted outside it: the control loop pushes probes on the input
    // path and must not wait for three sorts of up to 2^18 samples.
    let (samples, total) = match state.probes.lock() {
        Ok(p) => (p.samples().to_vec(), p.total),
        Err(_) => return internal(),
    };
    let sorted_us = |ns: fn(&ProbeSample) -> u64| {
        let mut v: Vec<f64> = samples.iter().map(|s| ns(s) as f64 / 1e3).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let e2e = sorted_us(|s| s.send_to_command);
    let server = sorted_us(|s| s.read_to_command);
    let hop = sorted_us(|s| s.read_to_loop);
    Json(json!({
        "probes": total,
        "held": e2e.len(),
        "p50_us": percentile(&e2e, 0.5),
        "p99_us": percentile(&e2e, 0.99),
        "max_us": e2e.last(),
        "server_p50_us": percentile(&server, 0.5),
        "server_p99_us": percentile(&server, 0.99),
        "handoff_p50_us": percentile(&hop, 0.5),
        "handoff_p99_us": percentile(&hop, 0.99),
        "operator_messages": state.operator_totals.messages.load(Ordering::Relaxed),
        "operator_dropped": state.operator_totals.dropped.load(Ordering::Relaxed),
    }))
    .into_response()
}
