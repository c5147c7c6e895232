//! `asa serve`: the teleop server. HTTPS and WSS on one port (Vuer's convention: the page and
//! the websocket both at `/`), token-protected, driving the robot through the `Robot`
//! interface (the in-process MuJoCo twin by default).

mod api;
pub(crate) mod auth;
mod autonomy;
pub(crate) mod control;
pub mod cpu_latency;
pub(crate) mod pages;
mod session;
mod status;
mod tls;

use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};

use anyhow::Context as _;
use asa_robot::scene::RandomizationLevel;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{ConnectInfo, Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use tokio::sync::{broadcast, watch};

use asa_robot::robot::{CameraFrame, Robot};
use asa_sim::sim_robot::{SimRobot, SimRobotOptions};

use crate::episode::{EpisodeFlow, FlowOptions};
use session::{ClientEntry, Counters, Role};
pub use status::Status;

/// Options of `asa serve` (see `asa serve --help`).
pub struct ServeOptions {
    pub bind: IpAddr,
    pub port: u16,
    pub token: Option<String>,
    /// How widely the twin draws each episode's scene.
    pub randomization: RandomizationLevel,
    /// Make a new token (kept in the data directory) in place of the kept one.
    pub new_token: bool,
    pub data: PathBuf,
    pub task: String,
    pub cert: Option<(PathBuf, PathBuf)>,
    pub no_tls: bool,
    pub camera_fps: f64,
    /// Frames per second of each wrist camera (0 = off); see `asa serve --help`.
    pub wrist_camera_fps: f64,
    pub robot: RobotChoice,
    /// Seed of the episodes' permuted-block draws (default: from the clock; always recorded).
    pub episode_seed: Option<u64>,
    /// The operator's name, recorded in each episode.
    pub operator: String,
    /// Real-time (FIFO) scheduling for the control loop and the socket threads, where the
    /// system allows it (default on).
    pub realtime: bool,
    /// The CPU wake-up latency to ask the kernel for while serving (µs; `None`: no request).
    /// See [`cpu_latency`].
    pub cpu_latency_us: Option<i32>,
    /// A policy hosted for autonomous mode (its address and the loaded policy with its
    /// deployment).
    pub autonomy: Option<(String, crate::policy_spec::Hosted)>,
}

/// Which robot `asa serve` drives.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotChoice {
    /// The MuJoCo twin in this process (the default).
    Sim,
    /// Any robot on the zenoh link (`asa sim` elsewhere, or a bridged Monte02).
    Zenoh { connect: String, namespace: String },
}

/// What the handlers share.
pub struct AppState {
    token: String,
    control: control::Control,
    probes: Arc<Mutex<control::Probes>>,
    frames: watch::Receiver<Option<CameraFrame>>,
    events: broadcast::Sender<crate::teleop::mapping::TeleopEvent>,
    status: Arc<RwLock<Status>>,
    clients: Mutex<Vec<ClientEntry>>,
    next_id: AtomicU64,
    /// The blind protocol's state (shared with the control loop).
    flow: Arc<Mutex<EpisodeFlow>>,
    /// Set while the operator must not see the scene; read for every camera frame.
    blind: Arc<AtomicBool>,
    requests: Arc<api::Requests>,
    /// Whether a policy is hosted (`--policy`): the autonomy API refuses otherwise.
    autonomy_hosted: bool,
    data: PathBuf,
    /// Messages read from whoever held the operator seat, and those dropped (malformed or a
    /// full control queue), over the server's life: a session's own counters go with it.
    operator_totals: session::Counters,
}

impl AppState {
    fn remove_client(&self, id: u64) {
        if let Ok(mut c) = self.clients.lock() {
            c.retain(|e| e.id != id);
        }
    }
}

#[derive(Debug, Deserialize)]
struct Access {
    token: Option<String>,
    role: Option<String>,
    /// `takeover=1` with `role=operator`: take the seat from the connected operator.
    takeover: Option<String>,
    /// The Vuer client's version, for a client that cannot tell it itself (OpenTeleVision's
    /// 0.0.32rc7: `?ws=…&vuer=0.0.32rc7`); see `vuer::generation`.
    vuer: Option<String>,
}

async fn root(
    State(state): State<Arc<AppState>>,
    Query(q): Query<Access>,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    headers: HeaderMap,
    ws: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Response {
    if let Err(code) = auth::check(&state.token, q.token.as_deref(), &headers) {
        return (code, "a valid ?token= is required (printed by `asa serve`)\n").into_response();
    }
    let Ok(ws) = ws else { return pages::page(&pages::dist_dir(), pages::Page::Operator, &state.token).await };
    let requested = match q.role.as_deref().map(Role::parse) {
        Some(None) => {
            return (StatusCode::BAD_REQUEST, "role must be operator, experimenter or observer\n").into_response();
        }
        Some(Some(r)) => Some(r),
        None => None,
    };
    let mut took_over = false;
    let (id, role, counters) = {
        let Ok(mut clients) = state.clients.lock() else { return StatusCode::INTERNAL_SERVER_ERROR.into_response() };
        let has_operator = clients.iter().any(|c| c.role.get() == Role::Operator);
        let takeover = q.takeover.as_deref().is_some_and(|v| matches!(v, "1" | "true" | "yes"));
        // Without a role (the official Vuer client cannot send one): operator if the seat is free.
        let role = match requested {
            Some(Role::Operator) if has_operator && takeover => {
                for c in clients.iter().filter(|c| c.role.get() == Role::Operator) {
                    c.role.set(Role::Observer);
                }
                took_over = true;
                tracing::warn!(%peer, "operator seat taken over explicitly");
                Role::Operator
            }
            Some(Role::Operator) if has_operator => {
                return (
                    StatusCode::CONFLICT,
                    "an operator is already connected; add &takeover=1 to take control explicitly\n",
                )
                    .into_response();
            }
            Some(r) => r,
            None if has_operator => Role::Observer,
            None => Role::Operator,
        };
        let id = state.next_id.fetch_add(1, Ordering::Relaxed);
        let counters = Arc::new(Counters::default());
        let cell = Arc::new(session::RoleCell::new(role));
        clients.push(ClientEntry { id, role: cell.clone(), peer, counters: counters.clone() });
        (id, cell, counters)
    };
    if took_over {
        // Whatever the previous operator was doing stops before the new one's first message.
        session::send_reliably(&state.control, control::Input::now(control::InputEvent::OperatorGone)).await;
    }
    tracing::info!(client = id, role = role.get().as_str(), %peer, "websocket connected");
    let state2 = state.clone();
    let hint = q.vuer;
    ws.max_message_size(crate::vuer::decode::MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| session::run(socket, state2, role, id, counters, hint))
}

async fn api_status(State(state): State<Arc<AppState>>, Query(q): Query<Access>, headers: HeaderMap) -> Response {
    if let Err(code) = auth::check(&state.token, q.token.as_deref(), &headers) {
        return code.into_response();
    }
    let mut st = match state.status.read() {
        Ok(s) => s.clone(),
        Err(_) => return StatusCode::INTERNAL_SERVER_ERROR.into_response(),
    };
    st.episode = state.flow.lock().ok().map(|f| f.view());
    if let Ok(clients) = state.clients.lock() {
        st.clients = clients
            .iter()
            .map(|c| status::ClientInfo {
                id: c.id,
                decode_us: c.counters.decode_ns.load(Ordering::Relaxed) as f64 / 1e3,
                camera_to_socket_us: c.counters.camera_to_socket_us.load(Ordering::Relaxed) as f64,
                role: c.role.get().as_str().into(),
                peer: c.peer.to_string(),
                messages: c.counters.messages.load(Ordering::Relaxed),
                dropped: c.counters.dropped.load(Ordering::Relaxed),
                frames_sent: c.counters.frames_sent.load(Ordering::Relaxed),
                hand_messages: c.counters.hands.load(Ordering::Relaxed),
                scene_for: c.counters.scene.lock().ok().and_then(|g| g.map(|g| g.to_string())),
            })
            .collect();
        if let Some(op) = clients.iter().find(|c| c.role.get() == Role::Operator) {
            st.latency_us.decode_us = op.counters.decode_ns.load(Ordering::Relaxed) as f64 / 1e3;
            st.latency_us.camera_to_socket_us = op.counters.camera_to_socket_us.load(Ordering::Relaxed) as f64;
        }
    }
    Json(st).into_response()
}

/// Starts the robot, the control loop and the server; returns when the process is asked to
/// stop (Ctrl-C).
pub fn run(mut opts: ServeOptions) -> anyhow::Result<()> {
    // ring is the one crypto provider built in (aws-lc-rs would need a C toolchain build).
    #[allow(deprecated)]
    let _ = rustls::crypto::ring::default_provider().install_default();
    if opts.no_tls && !opts.bind.is_loopback() {
        anyhow::bail!("--no-tls is allowed only on a loopback address (WebXR needs https elsewhere)");
    }
    let catalog = asa_robot::tasks::TaskCatalog::builtin()?;
    catalog.task(&opts.task)?;
    std::fs::create_dir_all(&opts.data).with_context(|| format!("creating {}", opts.data.display()))?;
    let token = auth::stored_token(&opts.data, opts.token.as_deref(), opts.new_token)?;

    let (robot, twin_level) = start_robot(&opts)?;
    recover_crashed_episodes(&opts.data);
    let mut task = catalog.task(&opts.task)?.clone();
    task.randomization = twin_level.unwrap_or(opts.randomization);
    let autonomy = host_policy(opts.autonomy.take(), &task)?;
    let flow = episode_flow(&opts, task, robot.name())?;
    let (state, running) = start_control(robot, flow, autonomy, token.clone(), &opts)?;
    let app = routes(state, &token, &opts.data);
    serve_until_stopped(app, &opts, &token, running)
}

/// Starts the robot `opts` names: the twin in this process, or one on the zenoh link once its
/// first state arrives; with the randomization level a twin on the link draws its scenes at
/// (episodes must record the scene it set up, not one drawn here).
fn start_robot(opts: &ServeOptions) -> anyhow::Result<(Box<dyn Robot>, Option<RandomizationLevel>)> {
    Ok(match &opts.robot {
        RobotChoice::Sim => {
            let mut r = SimRobot::new(SimRobotOptions {
                task: opts.task.clone(),
                randomization: opts.randomization,
                camera_fps: opts.camera_fps,
                wrist_camera_fps: opts.wrist_camera_fps,
                ..Default::default()
            })?;
            r.connect().context("starting the simulated robot")?;
            (Box::new(r), None)
        }
        RobotChoice::Zenoh { connect, namespace } => {
            let mut r = asa_link::robot::ZenohRobot::new(asa_link::Endpoint::Connect(connect.clone()), namespace)
                .with_wrist_cameras(opts.wrist_camera_fps > 0.0);
            r.connect().with_context(|| format!("connecting to the robot at {connect}"))?;
            r.wait_for_state(std::time::Duration::from_secs(20)).with_context(|| {
                format!("waiting for the robot at {connect} (is `asa sim --listen {connect}` running?)")
            })?;
            let level = r.scene_randomization(std::time::Duration::from_secs(1)).ok().flatten();
            let level = level.and_then(|l| l.parse::<RandomizationLevel>().ok());
            if let Some(l) = level.filter(|l| *l != opts.randomization) {
                tracing::warn!("the twin at {connect} draws its scenes {l}: episodes record that, not --randomization");
            }
            (Box::new(r), level)
        }
    })
}

/// Partial files left by a crash are made whole before anything new is written.
fn recover_crashed_episodes(data: &Path) {
    for report in asa_recorder::recover_all(data) {
        match report {
            Ok(r) => tracing::warn!("recovered a crashed episode: {r}"),
            Err(e) => tracing::error!("could not recover a crashed episode: {e}"),
        }
    }
}

/// The policy `--policy` hosts for autonomous mode, ready for `task`'s sub-tasks.
fn host_policy(
    hosted: Option<(String, crate::policy_spec::Hosted)>,
    task: &asa_robot::tasks::Task,
) -> anyhow::Result<Option<autonomy::Autonomy>> {
    let Some((spec, hosted)) = hosted else { return Ok(None) };
    tracing::info!(
        policy = %spec,
        deployed = %hosted.deployed,
        "hosting a policy for autonomous mode (POST /api/autonomy/start)"
    );
    Ok(Some(autonomy::Autonomy::new(hosted.policy, task.subtasks.clone(), hosted.deployed)?))
}

/// The blind protocol's episode flow for `task` on the robot named `robot`.
fn episode_flow(opts: &ServeOptions, task: asa_robot::tasks::Task, robot: &str) -> anyhow::Result<EpisodeFlow> {
    let mut flow_opts = FlowOptions::new(opts.data.clone(), task, robot.to_owned());
    if let Some(seed) = opts.episode_seed {
        flow_opts.seed = seed;
        flow_opts.seed_given = true;
    }
    flow_opts.operator = opts.operator.clone();
    Ok(EpisodeFlow::new(flow_opts)?)
}

/// What `run` holds while it serves and settles when the server stops.
struct Running {
    /// Joined once the server has stopped, to report how the loop ended.
    control_thread: std::thread::JoinHandle<anyhow::Result<()>>,
    /// Stops the control loop.
    stop: Arc<AtomicBool>,
    /// Held until `run` returns: the kernel drops the request with the file.
    cpu_latency: Option<cpu_latency::CpuLatencyRequest>,
}

/// Starts the control loop on `robot` and builds the state the handlers share with it.
fn start_control(
    robot: Box<dyn Robot>,
    flow: EpisodeFlow,
    autonomy: Option<autonomy::Autonomy>,
    token: String,
    opts: &ServeOptions,
) -> anyhow::Result<(Arc<AppState>, Running)> {
    let autonomy_hosted = autonomy.is_some();
    let blind = flow.blind_flag();
    let flow = Arc::new(Mutex::new(flow));
    let requests = Arc::new(api::Requests::default());
    let (input_tx, input_rx) = std::sync::mpsc::sync_channel(1024);
    let probes = Arc::new(Mutex::new(control::Probes::default()));
    let (frame_tx, frame_rx) = watch::channel(None);
    let (event_tx, _) = broadcast::channel(64);
    let cpu_latency = hold_cpu_latency(opts.cpu_latency_us);
    let status = Arc::new(RwLock::new(Status {
        tuning: status::Tuning {
            cpu_latency_request_us: cpu_latency.as_ref().map(|r| r.max_us()),
            ..Default::default()
        },
        ..Default::default()
    }));
    let stop = Arc::new(AtomicBool::new(false));
    let links = control::Links {
        inputs: input_rx,
        status: status.clone(),
        frames: frame_tx,
        events: event_tx.clone(),
        flow: flow.clone(),
        requests: requests.clone(),
        probes: probes.clone(),
        stop: stop.clone(),
        task: opts.task.clone(),
        realtime: opts.realtime,
        autonomy,
    };
    let (control, control_thread) = control::spawn(robot, links, input_tx)?;
    let state = Arc::new(AppState {
        token,
        control,
        probes,
        frames: frame_rx,
        events: event_tx,
        status,
        clients: Mutex::new(Vec::new()),
        next_id: AtomicU64::new(1),
        flow,
        blind,
        requests,
        autonomy_hosted,
        data: opts.data.clone(),
        operator_totals: session::Counters::default(),
    });
    Ok((state, Running { control_thread, stop, cpu_latency }))
}

/// The CPU wake-up latency request `--cpu-latency-us` asks for, where the system grants it.
fn hold_cpu_latency(us: Option<i32>) -> Option<cpu_latency::CpuLatencyRequest> {
    us.and_then(|us| match cpu_latency::CpuLatencyRequest::hold(us) {
        Ok(r) => {
            tracing::info!("holding a CPU wake-up latency request of {us} µs");
            Some(r)
        }
        Err(e) => {
            tracing::info!("no CPU latency request ({}: {e}); latency is the system's default", cpu_latency::DEVICE);
            None
        }
    })
}

/// The server's routes: the operator's socket and page, the API, the other pages, review.
fn routes(state: Arc<AppState>, token: &str, data: &Path) -> Router {
    Router::new()
        .route("/", get(root))
        .route("/api/status", get(api_status))
        .route("/api/episode/{action}", post(api::episode_action))
        .route("/api/autonomy/{action}", post(api::autonomy_action))
        .route("/api/soft_stop", post(api::soft_stop))
        .route("/api/latency", get(api::latency))
        .merge(pages::router(token.to_owned(), pages::dist_dir()))
        .merge(crate::review::router(crate::review::Review::new(data.to_path_buf(), token.to_owned(), true)))
        .with_state(state)
}

/// Serves `app` until Ctrl-C, then stops the control loop and waits for it.
fn serve_until_stopped(app: Router, opts: &ServeOptions, token: &str, running: Running) -> anyhow::Result<()> {
    // Declared before the runtime, so the CPU latency request outlives it, as in one function.
    let Running { control_thread, stop, cpu_latency: _cpu_latency } = running;
    let realtime = opts.realtime;
    // The socket side of the input path gets real-time priority too (below the control loop):
    // its work per message is a read and a decode; the camera hand-off is a copy per client.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .on_thread_start(move || {
            if realtime {
                control::realtime_priority(10);
            }
        })
        .enable_all()
        .build()?;
    let listen = Listen {
        bind: opts.bind,
        port: opts.port,
        no_tls: opts.no_tls,
        cert: opts.cert.clone(),
        data: opts.data.clone(),
        hosts: certificate_hosts(opts.bind),
    };
    let result =
        runtime.block_on(listen.serve(app, |http, ws, host, port, tls| print_urls(http, ws, host, port, token, tls)));
    stop.store(true, Ordering::SeqCst);
    if let Ok(Err(e)) = control_thread.join() {
        tracing::error!("control loop: {e:#}");
    }
    result
}

/// Where and how a server listens: the part `asa serve` and `asa review` share.
pub struct Listen {
    pub bind: IpAddr,
    pub port: u16,
    pub no_tls: bool,
    pub cert: Option<(PathBuf, PathBuf)>,
    /// Where a self-signed certificate is kept when no --cert is given.
    pub data: PathBuf,
    pub hosts: Vec<String>,
}

impl Listen {
    /// Serves `app` until Ctrl-C; `announce(http, ws, host, port, tls)` prints the URLs once
    /// the certificate is ready.
    pub async fn serve(self, app: Router, announce: impl FnOnce(&str, &str, &str, u16, &str)) -> anyhow::Result<()> {
        let addr = SocketAddr::new(self.bind, self.port);
        let handle = axum_server::Handle::new();
        let h2 = handle.clone();
        tokio::spawn(async move {
            let _ = tokio::signal::ctrl_c().await;
            h2.graceful_shutdown(Some(std::time::Duration::from_secs(1)));
        });
        let service = app.into_make_service_with_connect_info::<SocketAddr>();
        let host = if self.bind.is_unspecified() { "localhost".to_owned() } else { self.bind.to_string() };
        if self.no_tls {
            announce("http", "ws", &host, self.port, "no TLS (loopback only)");
            axum_server::bind(addr).handle(handle).serve(service).await
        } else {
            let pair = match &self.cert {
                Some((c, k)) => tls::load(c, k)?,
                None => tls::load_or_create(&self.data, &self.hosts)?,
            };
            let config = axum_server::tls_rustls::RustlsConfig::from_pem(pair.cert_pem, pair.key_pem)
                .await
                .context("loading the TLS certificate")?;
            announce("https", "wss", &host, self.port, &pair.source);
            axum_server::bind_rustls(addr, config).handle(handle).serve(service).await
        }
        .with_context(|| format!("serving on {addr}"))
    }
}

pub fn certificate_hosts(bind: IpAddr) -> Vec<String> {
    let mut hosts = vec!["localhost".to_owned(), "127.0.0.1".to_owned()];
    if !bind.is_unspecified() && !bind.is_loopback() {
        hosts.push(bind.to_string());
    }
    if let Ok(h) = std::fs::read_to_string("/etc/hostname") {
        let h = h.trim();
        if !h.is_empty() {
            hosts.push(h.to_owned());
        }
    }
    hosts
}

fn print_urls(http: &str, ws: &str, host: &str, port: u16, token: &str, tls: &str) {
    let base = format!("{http}://{host}:{port}");
    let socket = format!("{ws}://{host}:{port}/?token={token}");
    let encoded: String = socket
        .bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => (b as char).to_string(),
            _ => format!("%{b:02X}"),
        })
        .collect();
    println!("ASA is serving ({tls}).");
    println!("  operator (ASA client):   {base}/?token={token}");
    println!("  operator (Vuer client):  https://vuer.ai/?ws={encoded}");
    println!("  experimenter:            {base}/experimenter?token={token}");
    println!("  observer:                {base}/observer?token={token}");
    println!("  episode review:          {base}/review?token={token}");
    println!("  status API:              {base}/api/status?token={token}");
    println!("Stop with Ctrl-C.");
}
