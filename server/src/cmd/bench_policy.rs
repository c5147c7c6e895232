//! `asa bench policy`: the per-request overhead of a policy client besides inference —
//! building the observation, encoding it, the socket both ways, decoding and validating the
//! reply, handing the chunk on — ours ([`asa_policy::OpenPiClient`]) against openpi-client's
//! own `WebsocketClientPolicy` (`tests/python/bench_policy.py`, in `.venv-openpi`), on the same
//! server and the same observation in the same run. The server does as little as a server
//! can, so that the figure is the client's: it reads each observation frame whole, does not
//! decode it, and answers a chunk encoded once.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Context;
use asa_policy::{ClientOptions, Message, NdArray, OpenPiClient};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use serde::Serialize;

#[derive(Debug, clap::Args)]
pub struct BenchPolicyArgs {
    /// Requests per client (after 20 warm-up requests).
    #[arg(long, default_value_t = 500)]
    pub requests: usize,
    /// The Python with openpi-client (default: `.venv-openpi/bin/python` of the source tree asa
    /// was built from; the peer's script is that tree's `tests/python/bench_policy.py`).
    #[arg(long)]
    pub python: Option<PathBuf>,
    /// Skip the Python peer (then no ratio is reported).
    #[arg(long)]
    pub skip_python: bool,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
pub struct BenchPolicyReport {
    pub requests: usize,
    pub ours_overhead_p50_us: f64,
    pub ours_overhead_p99_us: f64,
    pub python_overhead_p50_us: Option<f64>,
    pub python_overhead_p99_us: Option<f64>,
    pub speedup_p50: Option<f64>,
    /// Ours: building the observation from JPEG head frames as the deployment loop does, a
    /// new current frame each plan and the 5 history frames decoded before (the ratio leaves
    /// this out; the peer has no JPEG step).
    pub ours_observation_from_jpeg_p50_us: f64,
    /// The same with the state and prompt alone (no images): the per-request costs that do
    /// not grow with the payload.
    pub ours_state_only_p50_us: f64,
    /// The same observation's bytes, encoded beforehand, through a raw websocket to the same
    /// server and back, nothing built, encoded or decoded: what no client can go under.
    pub transport_floor_p50_us: f64,
    pub python_state_only_p50_us: Option<f64>,
    pub speedup_state_only_p50: Option<f64>,
    pub ours: serde_json::Value,
    pub python: serde_json::Value,
    pub server: &'static str,
    pub not_covered: &'static str,
}

impl std::fmt::Display for BenchPolicyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "policy client overhead per request ({} requests, 224² image + 5 history frames):", self.requests)?;
        writeln!(f, "  ours    p50 {:>8.0} µs  p99 {:>8.0} µs", self.ours_overhead_p50_us, self.ours_overhead_p99_us)?;
        if let (Some(p50), Some(p99), Some(s)) =
            (self.python_overhead_p50_us, self.python_overhead_p99_us, self.speedup_p50)
        {
            writeln!(f, "  python  p50 {p50:>8.0} µs  p99 {p99:>8.0} µs  (openpi-client)")?;
            writeln!(f, "  speedup p50 {s:.2}×")?;
        }
        writeln!(f, "  transport floor (pre-encoded bytes, raw websocket): p50 {:.0} µs", self.transport_floor_p50_us)?;
        write!(f, "  state and prompt only: ours p50 {:.0} µs", self.ours_state_only_p50_us)?;
        if let (Some(p), Some(s)) = (self.python_state_only_p50_us, self.speedup_state_only_p50) {
            write!(f, ", python p50 {p:.0} µs, {s:.2}×")?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "  ours, observation from JPEG frames (not in the ratio): p50 {:.0} µs",
            self.ours_observation_from_jpeg_p50_us
        )?;
        write!(f, "  not covered: {}", self.not_covered)
    }
}

/// The bench's server: an openpi endpoint that sends the (empty) metadata frame, then answers
/// every binary frame with `reply` without decoding it. One connection at a time.
fn serve_fixed(listener: std::net::TcpListener, reply: Vec<u8>, stop: Arc<AtomicBool>) {
    use tungstenite::Message as Ws;
    listener.set_nonblocking(true).ok();
    while !stop.load(Ordering::SeqCst) {
        let Ok((stream, _)) = listener.accept() else {
            std::thread::sleep(std::time::Duration::from_millis(5));
            continue;
        };
        stream.set_nonblocking(false).ok();
        stream.set_nodelay(true).ok();
        let Ok(mut ws) = tungstenite::accept(stream) else { continue };
        if ws.send(Ws::binary(Message::new().to_msgpack())).is_err() {
            continue;
        }
        while let Ok(m) = ws.read() {
            match m {
                Ws::Binary(_) if ws.send(Ws::binary(reply.clone())).is_err() => {
                    break;
                }
                Ws::Close(_) => break,
                _ => {}
            }
        }
    }
}

/// Our client's time per request, µs sorted, with the paper's observation (`images`) or the
/// state and prompt alone.
fn ours(url: &str, requests: usize, images: bool) -> anyhow::Result<Vec<f64>> {
    let image = pattern(224 * 224 * 3, 1);
    let history = pattern(5 * 224 * 224 * 3, 2);
    let state: Vec<f32> = (0..ACTION_DIM).map(|i| i as f32 * 0.01).collect();
    let state_history: Vec<f32> = (0..5 * ACTION_DIM).map(|i| i as f32 * 0.01).collect();
    let mut client = OpenPiClient::new(url, ClientOptions::default())?;
    client.connect()?;
    let mut times = Vec::with_capacity(requests);
    for step in 0..requests + 20 {
        let t = Instant::now();
        let mut obs = Message::new();
        if images {
            obs.insert("observation/image", NdArray::from_u8(vec![224, 224, 3], image.clone()));
            obs.insert("observation/history_images", NdArray::from_u8(vec![5, 224, 224, 3], history.clone()));
        }
        obs.insert("observation/state", NdArray::from_f32(vec![ACTION_DIM], &state));
        obs.insert("observation/state_history", NdArray::from_f32(vec![5, ACTION_DIM], &state_history));
        obs.insert("prompt", "Search the table for the croissant.");
        obs.insert("asa/step", step as i64);
        obs.insert("asa/subtask_index", 0i64);
        let r = client.infer(&obs, None)?;
        let actions: Vec<EgocentricAction> =
            r.actions.iter().map(|a| EgocentricAction(std::array::from_fn(|i| f64::from(a[i])))).collect();
        anyhow::ensure!(actions.len() == 30, "a chunk of {}", actions.len());
        if step >= 20 {
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    times.sort_by(f64::total_cmp);
    // The server takes one connection at a time: this one closes before the next comes.
    drop(client);
    Ok(times)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    asa_robot::stats::percentile(sorted, q).unwrap_or(0.0)
}

/// A deterministic pseudo-random byte pattern (what the image holds does not matter).
/// The floor under any client: the same observation's bytes, encoded once beforehand, sent
/// over a raw websocket and the reply read back undecoded (µs sorted).
fn transport_floor(url: &str, requests: usize) -> anyhow::Result<Vec<f64>> {
    use tungstenite::Message as Ws;
    let mut obs = Message::new();
    obs.insert("observation/image", NdArray::from_u8(vec![224, 224, 3], pattern(224 * 224 * 3, 1)));
    obs.insert("observation/history_images", NdArray::from_u8(vec![5, 224, 224, 3], pattern(5 * 224 * 224 * 3, 2)));
    obs.insert("observation/state", NdArray::from_f32(vec![ACTION_DIM], &[0.0; ACTION_DIM]));
    obs.insert("prompt", "Search the table for the croissant.");
    let bytes = tungstenite::Bytes::from(obs.to_msgpack());
    let (mut ws, _) = tungstenite::connect(url).context("connecting for the transport floor")?;
    ws.read().context("the metadata frame")?;
    let mut times = Vec::with_capacity(requests);
    for k in 0..requests + 20 {
        let t = Instant::now();
        ws.send(Ws::Binary(bytes.clone()))?;
        loop {
            if let Ws::Binary(_) = ws.read()? {
                break;
            }
        }
        if k >= 20 {
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    let _ = ws.close(None);
    let _ = ws.flush();
    times.sort_by(f64::total_cmp);
    Ok(times)
}

fn pattern(n: usize, seed: u64) -> Vec<u8> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect()
}

pub fn run(args: &BenchPolicyArgs) -> anyhow::Result<BenchPolicyReport> {
    anyhow::ensure!(args.requests > 0, "--requests must be at least 1");
    let mut reply = Message::new();
    let chunk: Vec<f32> = (0..30 * ACTION_DIM).map(|i| i as f32 * 1e-3).collect();
    reply.insert("actions", NdArray::from_f32(vec![30, ACTION_DIM], &chunk));
    reply.insert("cognitive", 0.1);
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let bytes = reply.to_msgpack();
    let thread = std::thread::spawn(move || serve_fixed(listener, bytes, s));

    // Ours: the same observation, built from arrays in memory each request as the Python
    // side builds its dict (ours copies the image bytes into the message; numpy references).
    let times = ours(&format!("ws://{addr}"), args.requests, true)?;
    let small = ours(&format!("ws://{addr}"), args.requests, false)?;
    let floor = transport_floor(&format!("ws://{addr}"), args.requests)?;

    // Ours as deployed: the observation built from JPEG frames (decode + resize).
    let jpeg_times = jpeg_observation_times(50)?;

    let (python_p50, python_p99, python) = if args.skip_python {
        (None, None, serde_json::json!({"skipped": true}))
    } else {
        let py = args
            .python
            .clone()
            .unwrap_or_else(|| asa_recorder::bench::workspace_root().join(".venv-openpi/bin/python"));
        let script = asa_recorder::bench::workspace_root().join("tests/python/bench_policy.py");
        let peer = |images: bool| -> anyhow::Result<serde_json::Value> {
            let out = std::process::Command::new(&py)
                .arg(&script)
                .arg(addr.port().to_string())
                .arg(args.requests.to_string())
                .arg(if images { "images" } else { "state-only" })
                .output()
                .with_context(|| {
                    format!(
                        "running {} {} (scripts/setup.sh venv makes it; or set --python)",
                        py.display(),
                        script.display()
                    )
                })?;
            anyhow::ensure!(out.status.success(), "the Python peer failed: {}", String::from_utf8_lossy(&out.stderr));
            serde_json::from_slice(&out.stdout).context("the Python peer's report")
        };
        let r = peer(true)?;
        let small = peer(false)?;
        // Both sides send the same payload in each row, or the ratio means nothing.
        for (report, want) in [(&r, "images"), (&small, "state-only")] {
            anyhow::ensure!(
                report["payload"] == want,
                "the Python peer sent {} where this row sends {want}: {}",
                report["payload"],
                script.display()
            );
        }
        (
            r["p50_us"].as_f64(),
            r["p99_us"].as_f64(),
            serde_json::json!({"python": py, "script": script, "report": r, "state_only": small,
            "timing": "per request: dict of the arrays, WebsocketClientPolicy.infer, np.asarray(actions)"}),
        )
    };
    stop.store(true, Ordering::SeqCst);
    let _ = thread.join();
    let p50 = percentile(&times, 0.5);
    let small_p50 = percentile(&small, 0.5);
    let python_small_p50 = python["state_only"]["p50_us"].as_f64();
    Ok(BenchPolicyReport {
        requests: args.requests,
        ours_overhead_p50_us: p50,
        ours_overhead_p99_us: percentile(&times, 0.99),
        speedup_p50: python_p50.map(|p| p / p50),
        python_overhead_p50_us: python_p50,
        python_overhead_p99_us: python_p99,
        ours_observation_from_jpeg_p50_us: jpeg_times,
        ours_state_only_p50_us: small_p50,
        transport_floor_p50_us: percentile(&floor, 0.5),
        python_state_only_p50_us: python_small_p50,
        speedup_state_only_p50: python_small_p50.map(|p| p / small_p50),
        ours: serde_json::json!({
            "client": "asa_policy::OpenPiClient (tungstenite, sync), request id and observation time added",
            "timing": "per request: the message built from the arrays (bytes copied), infer (encode, send, wait, receive, decode, validate: shape and finiteness), the chunk as 29-D actions",
        }),
        python,
        server: "a minimal openpi endpoint on 127.0.0.1 (tungstenite): metadata frame, then each observation frame read whole and answered with a [30, 29] chunk encoded once, without decoding it; the same for both clients, one client at a time",
        not_covered: "inference itself (none here); a network beyond loopback; ours validates every reply (shape, NaN) and openpi-client does not; the JPEG decode of the frames is reported apart",
    })
}

/// Median µs to build the observation from six 640×480 JPEG head frames.
fn jpeg_observation_times(n: usize) -> anyhow::Result<f64> {
    use asa_deploy::deployment::PlanRequest;
    use asa_robot::robot::CameraFrame;
    let rgb = pattern(640 * 480 * 3, 3);
    let mut jpeg = Vec::new();
    jpeg_encoder::Encoder::new(&mut jpeg, 80)
        .encode(&rgb, 640, 480, jpeg_encoder::ColorType::Rgb)
        .context("encoding a test frame")?;
    let jpeg = Arc::new(jpeg);
    let frame = |k: u64| CameraFrame { jpeg: jpeg.clone(), width: 640, height: 480, capture_time_ns: k, sequence: k };
    let mut cache = asa_image::FrameCache::default();
    let mut times = Vec::new();
    for k in 0..n as u64 + 5 {
        // Plan k: history frames k..k+5 (seen before), the current one k+5 new.
        let request = PlanRequest {
            step: k,
            time_ns: k,
            instruction: "Search the table for the croissant.",
            subtask_index: 0,
            frames: (k..k + 6).map(frame).collect(),
            proprio: vec![[0.0; ACTION_DIM]; 6],
            joints: [0.0; asa_robot::robot::NUM_JOINTS],
        };
        let t = Instant::now();
        asa_policy::deploy::observation_cached(&request, &Default::default(), Default::default(), &mut cache)
            .map_err(anyhow::Error::msg)?;
        if k >= 5 {
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(percentile(&times, 0.5))
}
