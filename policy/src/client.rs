//! The openpi client: one websocket to a policy server, one request in flight per call.
//!
//! What it adds over `openpi_client.WebsocketClientPolicy`, for a robot control loop:
//! - a reply timeout, and a reply that arrives after its request timed out is discarded,
//!   never returned (executing a stale chunk late is worse than executing none). Replies on
//!   one socket are FIFO, so the client counts outstanding requests and drops that many
//!   replies; when the server echoes [`REQUEST_ID_KEY`] the id decides instead;
//! - reconnects with exponential back-off, failing fast ([`PolicyError::BackingOff`]) while
//!   inside the back-off window so the loop never blocks on a dead server;
//! - replies validated ([`Reply::from_message`]) before they are returned.
//!
//! The client is synchronous and owns no thread, so keep-alive pings are answered only
//! inside calls. A server that drops idle clients (the Python `websockets` default: 20 s
//! ping + 20 s timeout) will have closed the socket after a long pause; the next call
//! notices the close before sending and reconnects within the call.

use std::io::{self, Read, Write};
use std::net::{Shutdown, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use rmpv::Value;
use tracing::{debug, info, warn};
use tungstenite::protocol::{CloseFrame, WebSocketConfig};
use tungstenite::{Error as WsError, HandshakeError, Message as WsMessage, WebSocket};

use crate::error::PolicyError;
use crate::message::{Field, Message};
use crate::reply::{OBSERVATION_TIME_KEY, REQUEST_ID_KEY, Reply};
use crate::{DEFAULT_PORT, MAX_MESSAGE_BYTES};

/// When this many requests in a row time out, the server is taken to be stuck: the client
/// reconnects rather than queue ever more stale requests on the same socket.
pub const MAX_OUTSTANDING: u64 = 4;

/// Client timing and shape settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ClientOptions {
    /// TCP connect + websocket handshake + metadata frame, together (default 2 s). Name
    /// resolution is the system's and not bounded by it: use an IP address on the robot.
    pub connect_timeout: Duration,
    /// How long [`OpenPiClient::infer`] waits for its reply (default 1 s; a 30-step chunk at
    /// 30 Hz executing 10 steps leaves 333 ms per plan, and 0.5–1 s over a network is normal).
    pub reply_timeout: Duration,
    /// First back-off window after a failure (default 100 ms).
    pub backoff_min: Duration,
    /// Longest back-off window; each failed reconnect doubles the window up to this (default 2 s).
    pub backoff_max: Duration,
    /// The action width replies must have (default 29: ASA's unified 29-D action space).
    pub action_dim: usize,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            connect_timeout: Duration::from_secs(2),
            reply_timeout: Duration::from_secs(1),
            backoff_min: Duration::from_millis(100),
            backoff_max: Duration::from_secs(2),
            action_dim: asa_robot::action_space::ACTION_DIM,
        }
    }
}

/// Counters for monitoring pages and logs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ClientStats {
    /// Observations sent.
    pub requests: u64,
    /// Valid replies returned.
    pub replies: u64,
    /// Replies that came after their request had timed out, dropped unread.
    pub discarded_late: u64,
    /// Calls that failed (anything but [`PolicyError::BackingOff`], which only repeats an
    /// earlier failure).
    pub errors: u64,
    /// Successful connects after the first one.
    pub reconnects: u64,
    /// The last failure, as text.
    pub last_error: Option<String>,
}

/// A client for one openpi policy server.
pub struct OpenPiClient {
    /// `ws://host:port/path`, normalised.
    url: String,
    /// The host as resolvable (IPv6 without brackets).
    host: String,
    port: u16,
    opts: ClientOptions,
    ws: Option<WebSocket<TcpStream>>,
    metadata: Option<Message>,
    next_id: i64,
    /// Requests on the current socket that timed out and whose replies are still to come.
    outstanding: u64,
    /// The window the next failure opens.
    backoff: Duration,
    /// No reconnect before this.
    retry_at: Option<Instant>,
    connected_once: bool,
    stats: ClientStats,
}

impl std::fmt::Debug for OpenPiClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpenPiClient")
            .field("url", &self.url)
            .field("connected", &self.ws.is_some())
            .field("outstanding", &self.outstanding)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl OpenPiClient {
    /// A client for `ws://host[:port][/path]` (port 8000 if omitted). Does not connect yet:
    /// the first [`OpenPiClient::connect`] or [`OpenPiClient::infer`] does, so a client can be
    /// made before its server is up.
    pub fn new(url: &str, opts: ClientOptions) -> Result<Self, PolicyError> {
        let (host, url_host, port, path) = parse_url(url)?;
        let backoff = opts.backoff_min;
        Ok(OpenPiClient {
            url: format!("ws://{url_host}:{port}{path}"),
            host,
            port,
            opts,
            ws: None,
            metadata: None,
            next_id: 0,
            outstanding: 0,
            backoff,
            retry_at: None,
            connected_once: false,
            stats: ClientStats::default(),
        })
    }

    /// Connects now (ignoring any back-off window: the caller asked explicitly) and returns
    /// the server's metadata frame. Already connected: returns the current metadata.
    pub fn connect(&mut self) -> Result<&Message, PolicyError> {
        if self.ws.is_none()
            && let Err(e) = self.open()
        {
            self.note_error(&e);
            return Err(e);
        }
        Ok(self.metadata.get_or_insert_with(Message::new))
    }

    /// The metadata frame of the current (or last) connection.
    pub fn metadata(&self) -> Option<&Message> {
        self.metadata.as_ref()
    }

    /// The normalised URL.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Whether a connection is open (it may still turn out to be dead on the next call).
    pub fn is_connected(&self) -> bool {
        self.ws.is_some()
    }

    /// Sends `obs` with [`REQUEST_ID_KEY`] set to a per-client counter (and
    /// [`OBSERVATION_TIME_KEY`] if given) and waits up to `reply_timeout` for its reply.
    ///
    /// A reply that comes after its request timed out is discarded and counted, never
    /// returned, whether or not the server echoes the id: replies on one socket are FIFO, so
    /// the client counts outstanding requests. On a socket failure the call fails and the
    /// next one reconnects, with exponential back-off; inside the back-off window calls fail
    /// fast with [`PolicyError::BackingOff`]. A text frame (openpi's error report) gives
    /// [`PolicyError::Server`] and the connection is dropped.
    pub fn infer(&mut self, obs: &Message, observation_time_ns: Option<u64>) -> Result<Reply, PolicyError> {
        let result = self.infer_inner(obs, observation_time_ns);
        if let Err(e) = &result
            && !matches!(e, PolicyError::BackingOff { .. })
        {
            self.note_error(e);
        }
        result
    }

    /// The counters so far.
    pub fn stats(&self) -> &ClientStats {
        &self.stats
    }

    fn note_error(&mut self, e: &PolicyError) {
        self.stats.errors += 1;
        self.stats.last_error = Some(e.to_string());
    }

    fn infer_inner(&mut self, obs: &Message, observation_time_ns: Option<u64>) -> Result<Reply, PolicyError> {
        self.poll_idle();
        self.ensure_connected()?;
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1);
        let bytes = encode_request(obs, id, observation_time_ns);

        let start = Instant::now();
        let deadline = start + self.opts.reply_timeout;
        let sent = match self.ws.as_mut() {
            Some(ws) => ws
                .get_ref()
                .set_write_timeout(Some(self.opts.reply_timeout.max(Duration::from_millis(1))))
                .map_err(WsError::Io)
                .and_then(|()| ws.send(WsMessage::binary(bytes))),
            None => Err(WsError::AlreadyClosed),
        };
        if let Err(e) = sent {
            self.drop_connection();
            return Err(ws_error("sending the observation", e));
        }
        self.stats.requests += 1;

        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(self.timed_out(start));
            }
            let read = match self.ws.as_mut() {
                Some(ws) => {
                    ws.get_ref().set_read_timeout(Some(deadline - now)).map_err(WsError::Io).and_then(|()| ws.read())
                }
                None => Err(WsError::AlreadyClosed),
            };
            match read {
                Ok(WsMessage::Binary(frame)) => {
                    let decoded = Message::from_msgpack(&frame);
                    let echoed = decoded.as_ref().ok().and_then(|m| match m.get(REQUEST_ID_KEY) {
                        Some(Field::Int(i)) => Some(*i),
                        _ => None,
                    });
                    let stale = match echoed {
                        Some(e) => e < id,
                        None => self.outstanding > 0,
                    };
                    if stale {
                        self.outstanding = self.outstanding.saturating_sub(1);
                        self.stats.discarded_late += 1;
                        debug!(request = id, echoed, "discarded a late policy reply");
                        continue;
                    }
                    if let Some(e) = echoed
                        && e > id
                    {
                        self.drop_connection();
                        return Err(PolicyError::Closed(format!(
                            "server replied for request {e} while request {id} was the newest"
                        )));
                    }
                    // Ours: everything sent before it has been answered or skipped.
                    self.outstanding = 0;
                    let reply = Reply::from_message(decoded?, self.opts.action_dim)?;
                    self.stats.replies += 1;
                    return Ok(reply);
                }
                Ok(WsMessage::Text(text)) => {
                    self.drop_connection();
                    return Err(PolicyError::Server(text.to_string()));
                }
                Ok(WsMessage::Close(frame)) => {
                    self.drop_connection();
                    return Err(PolicyError::Closed(describe_close(frame)));
                }
                Ok(_) => continue,
                Err(WsError::Io(e)) if is_timeout(&e) => return Err(self.timed_out(start)),
                Err(e) => {
                    self.drop_connection();
                    return Err(ws_error("waiting for the reply", e));
                }
            }
        }
    }

    /// Handles what arrived while no call was waiting: answers pings, drops late replies, and
    /// notices a close (server restart, keep-alive timeout after an idle spell, an error
    /// frame for a timed-out request) so this call reconnects at once instead of failing.
    fn poll_idle(&mut self) {
        let Some(ws) = self.ws.as_mut() else { return };
        let mut gone = ws.get_ref().set_nonblocking(true).err().map(|e| e.to_string());
        while gone.is_none() {
            match ws.read() {
                Ok(WsMessage::Binary(_)) => {
                    self.outstanding = self.outstanding.saturating_sub(1);
                    self.stats.discarded_late += 1;
                    debug!(url = %self.url, "discarded a late policy reply");
                }
                Ok(WsMessage::Text(text)) => gone = Some(format!("server error after a timed-out request: {text}")),
                Ok(WsMessage::Close(frame)) => gone = Some(describe_close(frame)),
                Ok(_) => {}
                Err(WsError::Io(e)) if e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) => gone = Some(e.to_string()),
            }
        }
        if gone.is_none() {
            gone = ws.get_ref().set_nonblocking(false).err().map(|e| e.to_string());
        }
        if let Some(why) = gone {
            info!(url = %self.url, %why, "policy connection closed while idle; reconnecting");
            // Not a failure of the server's current state: no back-off window.
            self.ws = None;
            self.outstanding = 0;
        }
    }

    fn timed_out(&mut self, start: Instant) -> PolicyError {
        self.outstanding += 1;
        if self.outstanding >= MAX_OUTSTANDING {
            warn!(url = %self.url, outstanding = self.outstanding, "policy server is not answering; reconnecting");
            self.drop_connection();
        }
        PolicyError::Timeout { waited_ms: start.elapsed().as_millis() as u64 }
    }

    fn ensure_connected(&mut self) -> Result<(), PolicyError> {
        if self.ws.is_some() {
            return Ok(());
        }
        if let Some(at) = self.retry_at {
            let now = Instant::now();
            if now < at {
                let left = at - now;
                return Err(PolicyError::BackingOff { retry_in_ms: left.as_micros().div_ceil(1000) as u64 });
            }
        }
        self.open()
    }

    /// One connect attempt; on failure the back-off window opens (and widens).
    fn open(&mut self) -> Result<(), PolicyError> {
        match self.handshake() {
            Ok((ws, metadata)) => {
                if self.connected_once {
                    self.stats.reconnects += 1;
                }
                info!(url = %self.url, reconnect = self.connected_once, "connected to the policy server");
                self.connected_once = true;
                self.ws = Some(ws);
                self.metadata = Some(metadata);
                self.outstanding = 0;
                self.backoff = self.opts.backoff_min;
                self.retry_at = None;
                Ok(())
            }
            Err(e) => {
                self.open_backoff_window();
                Err(e)
            }
        }
    }

    fn open_backoff_window(&mut self) {
        self.retry_at = Some(Instant::now() + self.backoff);
        self.backoff = (self.backoff * 2).min(self.opts.backoff_max).max(self.opts.backoff_min);
    }

    /// Forgets a broken connection; the next call reconnects after the back-off window.
    fn drop_connection(&mut self) {
        if self.ws.take().is_some() {
            self.outstanding = 0;
            self.open_backoff_window();
        }
    }

    fn handshake(&self) -> Result<(WebSocket<TcpStream>, Message), PolicyError> {
        let deadline = Instant::now() + self.opts.connect_timeout;
        let stream = connect_tcp(&self.host, self.port, self.opts.connect_timeout)?;
        let left = |what: &str| {
            let now = Instant::now();
            if now >= deadline {
                Err(PolicyError::Connect(format!("{}: {what} timed out", self.url)))
            } else {
                Ok(deadline - now)
            }
        };
        let io = |e: io::Error| PolicyError::Connect(format!("{}: {e}", self.url));
        stream.set_nodelay(true).map_err(io)?;
        let t = left("websocket handshake")?;
        stream.set_read_timeout(Some(t)).map_err(io)?;
        stream.set_write_timeout(Some(t)).map_err(io)?;
        let (mut ws, _response) = tungstenite::client::client_with_config(self.url.as_str(), stream, Some(ws_config()))
            .map_err(|e| {
                PolicyError::Connect(match e {
                    HandshakeError::Interrupted(_) => format!("{}: websocket handshake timed out", self.url),
                    HandshakeError::Failure(WsError::Http(resp)) => {
                        format!("{}: server answered HTTP {} to the websocket upgrade", self.url, resp.status())
                    }
                    HandshakeError::Failure(e) => format!("{}: websocket handshake: {e}", self.url),
                })
            })?;
        loop {
            let t = left("waiting for the metadata frame")?;
            ws.get_ref().set_read_timeout(Some(t)).map_err(io)?;
            match ws.read() {
                Ok(WsMessage::Binary(frame)) => return Ok((ws, Message::from_msgpack(&frame)?)),
                Ok(WsMessage::Text(text)) => return Err(PolicyError::Server(text.to_string())),
                Ok(WsMessage::Close(frame)) => return Err(PolicyError::Closed(describe_close(frame))),
                Ok(_) => continue,
                Err(WsError::Io(e)) if is_timeout(&e) => {
                    return Err(PolicyError::Connect(format!("{}: no metadata frame after the handshake", self.url)));
                }
                Err(e) => return Err(PolicyError::Connect(format!("{}: reading the metadata frame: {e}", self.url))),
            }
        }
    }
}

impl Drop for OpenPiClient {
    /// Says goodbye with a close frame, so the server logs a clean disconnect; bounded so a
    /// dead peer cannot stall the drop.
    fn drop(&mut self) {
        if let Some(mut ws) = self.ws.take() {
            let _ = ws.get_ref().set_write_timeout(Some(Duration::from_millis(100)));
            let _ = ws.close(None);
            let _ = ws.flush();
        }
    }
}

/// The request bytes: `obs` plus the id (and observation time), without copying `obs` twice.
fn encode_request(obs: &Message, id: i64, observation_time_ns: Option<u64>) -> Vec<u8> {
    let mut entries = match obs.to_value() {
        Value::Map(entries) => entries,
        _ => Vec::new(),
    };
    entries.retain(|(k, _)| !matches!(k.as_str(), Some(REQUEST_ID_KEY | OBSERVATION_TIME_KEY)));
    entries.push((Value::from(REQUEST_ID_KEY), Value::from(id)));
    if let Some(t) = observation_time_ns {
        entries.push((Value::from(OBSERVATION_TIME_KEY), Value::from(t)));
    }
    let mut out = Vec::new();
    let written = rmpv::encode::write_value(&mut out, &Value::Map(entries));
    debug_assert!(written.is_ok(), "{written:?}");
    out
}

fn ws_config() -> WebSocketConfig {
    WebSocketConfig::default().max_message_size(Some(MAX_MESSAGE_BYTES)).max_frame_size(Some(MAX_MESSAGE_BYTES))
}

pub(crate) fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}

pub(crate) fn describe_close(frame: Option<CloseFrame>) -> String {
    match frame {
        Some(f) => format!("server closed the connection with code {} ({})", u16::from(f.code), f.reason),
        None => "server closed the connection".to_string(),
    }
}

fn ws_error(context: &str, e: WsError) -> PolicyError {
    match e {
        WsError::ConnectionClosed | WsError::AlreadyClosed => {
            PolicyError::Closed(format!("{context}: connection closed"))
        }
        other => PolicyError::Closed(format!("{context}: {other}")),
    }
}

/// Splits `ws://host[:port][/path]` into (resolvable host, host as written, port, path).
fn parse_url(url: &str) -> Result<(String, String, u16, String), PolicyError> {
    let bad = |why: &str| PolicyError::Url(format!("{url:?}: {why}"));
    let rest = match url.strip_prefix("ws://") {
        Some(rest) => rest,
        None if url.starts_with("wss://") => return Err(bad("wss:// (TLS) is not supported; use ws://")),
        None => return Err(bad("expected ws://host:port[/path]")),
    };
    let (authority, path) = match rest.find('/') {
        Some(i) => (&rest[..i], rest[i..].to_string()),
        None => (rest, "/".to_string()),
    };
    if authority.contains('@') {
        return Err(bad("credentials in the URL are not supported"));
    }
    let (host, url_host, port) = if let Some(v6) = authority.strip_prefix('[') {
        let (addr, after) = v6.split_once(']').ok_or_else(|| bad("unterminated [IPv6] host"))?;
        let port = match after {
            "" => None,
            p => Some(p.strip_prefix(':').ok_or_else(|| bad("junk after the [IPv6] host"))?),
        };
        (addr.to_string(), format!("[{addr}]"), port)
    } else {
        match authority.split_once(':') {
            Some((h, p)) => (h.to_string(), h.to_string(), Some(p)),
            None => (authority.to_string(), authority.to_string(), None),
        }
    };
    if host.is_empty() {
        return Err(bad("no host"));
    }
    let port = match port {
        None => DEFAULT_PORT,
        Some(p) => match p.parse::<u16>() {
            Ok(p) if p != 0 => p,
            _ => return Err(bad("port must be 1-65535")),
        },
    };
    Ok((host, url_host, port, path))
}

/// TCP connect to the first address of `host` that answers within `timeout` overall.
fn connect_tcp(host: &str, port: u16, timeout: Duration) -> Result<TcpStream, PolicyError> {
    let deadline = Instant::now() + timeout;
    let addrs = (host, port)
        .to_socket_addrs()
        .map_err(|e| PolicyError::Connect(format!("cannot resolve {host}:{port}: {e}")))?;
    let mut last = None;
    for addr in addrs {
        let now = Instant::now();
        if now >= deadline {
            break;
        }
        match TcpStream::connect_timeout(&addr, deadline - now) {
            Ok(s) => return Ok(s),
            Err(e) => last = Some(format!("{addr}: {e}")),
        }
    }
    Err(PolicyError::Connect(last.unwrap_or_else(|| format!("{host}:{port}: no address reachable in time"))))
}

/// Checks a policy server with `GET /healthz` (openpi answers it on the websocket port):
/// `Ok` on HTTP 200. For readiness probes before a session starts. Takes `host:port`
/// (a `ws://` or `http://` prefix and any path are ignored).
pub fn healthz(host_port: &str, timeout: Duration) -> Result<(), PolicyError> {
    let hp = host_port.strip_prefix("ws://").or_else(|| host_port.strip_prefix("http://")).unwrap_or(host_port);
    let hp = hp.split('/').next().unwrap_or(hp);
    let (host, _, port, _) = parse_url(&format!("ws://{hp}"))?;
    let mut stream = connect_tcp(&host, port, timeout)?;
    let io = |e: io::Error| PolicyError::Connect(format!("GET /healthz on {hp}: {e}"));
    stream.set_read_timeout(Some(timeout)).map_err(io)?;
    stream.set_write_timeout(Some(timeout)).map_err(io)?;
    stream
        .write_all(format!("GET /healthz HTTP/1.1\r\nHost: {hp}\r\nConnection: close\r\n\r\n").as_bytes())
        .map_err(io)?;
    let mut head = Vec::new();
    let mut buf = [0u8; 512];
    while !head.windows(2).any(|w| w == b"\r\n") && head.len() < 4096 {
        match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => head.extend_from_slice(&buf[..n]),
            Err(e) => return Err(io(e)),
        }
    }
    let _ = stream.shutdown(Shutdown::Both);
    let text = String::from_utf8_lossy(&head);
    let status_line = text.lines().next().unwrap_or("").trim();
    let mut parts = status_line.split_whitespace();
    match (parts.next(), parts.next()) {
        (Some(v), Some("200")) if v.starts_with("HTTP/") => Ok(()),
        _ if status_line.is_empty() => Err(PolicyError::Connect(format!("GET /healthz on {hp}: no answer"))),
        _ => Err(PolicyError::Connect(format!("GET /healthz on {hp} answered {status_line:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use std::net::{SocketAddr, TcpListener};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::thread::{self, JoinHandle};

    use super::*;
    use crate::numpy::NdArray;
    use crate::reply::COGNITIVE_KEY;
    use crate::server::{Handler, PolicyServer};

    /// Replies `actions[i][j] = step + i + j/100` for `asa/step`, echoes the step, sleeps
    /// `asa/sleep_ms`, fails on `asa/fail`, and reports what it saw of the image and state.
    struct TestPolicy;

    impl Handler for TestPolicy {
        fn metadata(&self) -> Message {
            let mut m = Message::new();
            m.insert("policy", "test");
            m.insert("action_dim", 29i64);
            m
        }

        fn infer(&mut self, obs: &Message) -> Result<Message, String> {
            if let Some(Field::Int(ms)) = obs.get("asa/sleep_ms") {
                thread::sleep(Duration::from_millis(*ms as u64));
            }
            if obs.get("asa/fail").is_some() {
                return Err("Traceback (most recent call last):\nValueError: asked to fail".into());
            }
            let step = match obs.get("asa/step") {
                Some(Field::Int(s)) => *s,
                _ => -1,
            };
            let mut reply = Message::new();
            let actions: Vec<f32> =
                (0..30 * 29).map(|k| step as f32 + (k / 29) as f32 + (k % 29) as f32 / 100.0).collect();
            reply.insert("actions", NdArray::from_f32(vec![30, 29], &actions));
            reply.insert("asa/step", step);
            reply.insert(COGNITIVE_KEY, 0.5);
            if let Some(Field::Array(img)) = obs.get("observation/image") {
                reply.insert("image_shape", format!("{:?}", img.shape));
                reply.insert("image_sum", img.data.iter().map(|&b| i64::from(b)).sum::<i64>());
            }
            if let Some(Field::Array(state)) = obs.get("observation/state") {
                reply.insert("state_sum", f64::from(state.to_f32().map_err(|e| e.to_string())?.iter().sum::<f32>()));
            }
            if let Some(t) = obs.get(OBSERVATION_TIME_KEY) {
                reply.insert("seen_time", t.clone());
            }
            Ok(reply)
        }
    }

    struct Running {
        addr: SocketAddr,
        stop: Arc<AtomicBool>,
        thread: Option<JoinHandle<Result<(), PolicyError>>>,
    }

    impl Running {
        fn start(addr: &str) -> Running {
            let server = PolicyServer::bind(addr).expect("bind");
            let addr = server.local_addr();
            let stop = Arc::new(AtomicBool::new(false));
            let s = stop.clone();
            let thread = Some(thread::spawn(move || server.serve(|| TestPolicy, s)));
            Running { addr, stop, thread }
        }

        fn url(&self) -> String {
            format!("ws://{}", self.addr)
        }

        fn stop(&mut self) {
            self.stop.store(true, Ordering::Release);
            if let Some(t) = self.thread.take() {
                t.join().expect("server thread").expect("serve");
            }
        }
    }

    impl Drop for Running {
        fn drop(&mut self) {
            self.stop();
        }
    }

    fn step_obs(step: i64) -> Message {
        let mut obs = Message::new();
        obs.insert("asa/step", step);
        obs
    }

    fn opts(reply_ms: u64) -> ClientOptions {
        ClientOptions { reply_timeout: Duration::from_millis(reply_ms), ..ClientOptions::default() }
    }

    #[test]
    fn url_parsing() {
        assert_eq!(
            parse_url("ws://localhost:8000").expect("ok"),
            ("localhost".into(), "localhost".into(), 8000, "/".into())
        );
        assert_eq!(parse_url("ws://10.0.0.2/pi0?x=1").expect("ok").2, 8000);
        assert_eq!(parse_url("ws://10.0.0.2/pi0?x=1").expect("ok").3, "/pi0?x=1");
        assert_eq!(parse_url("ws://[::1]:9000/").expect("ok"), ("::1".into(), "[::1]".into(), 9000, "/".into()));
        for bad in
            ["wss://h:1", "http://h:1", "ws://:80", "ws://h:0", "ws://h:x", "ws://[::1", "ws://u@h:1", "ws://h:70000"]
        {
            assert!(matches!(OpenPiClient::new(bad, ClientOptions::default()), Err(PolicyError::Url(_))), "{bad}");
        }
        let e = OpenPiClient::new("wss://h", ClientOptions::default()).expect_err("tls");
        assert!(e.to_string().contains("TLS"), "{e}");
    }

    #[test]
    fn metadata_then_round_trip() {
        let server = Running::start("127.0.0.1:0");
        let mut client = OpenPiClient::new(&server.url(), opts(2000)).expect("client");
        assert!(client.metadata().is_none(), "new() does not connect");
        let meta = client.connect().expect("connect").clone();
        assert_eq!(meta.get("policy"), Some(&Field::Text("test".into())));
        assert_eq!(meta.get("action_dim"), Some(&Field::Int(29)));

        let image: Vec<u8> = (0..224 * 224 * 3).map(|i| (i % 251) as u8).collect();
        let image_sum: i64 = image.iter().map(|&b| i64::from(b)).sum();
        let state: Vec<f32> = (0..29).map(|i| i as f32 * 0.25).collect();
        let mut obs = step_obs(5);
        obs.insert("observation/image", NdArray::from_u8(vec![224, 224, 3], image));
        obs.insert("observation/state", NdArray::from_f32(vec![1, 29], &state));
        obs.insert("prompt", "pick up the cup");
        let reply = client.infer(&obs, Some(1_700_000_000_123_456_789)).expect("reply");
        assert_eq!(reply.horizon(), 30);
        assert_eq!(reply.actions[0].len(), 29);
        assert_eq!(reply.actions[2][3], 5.0 + 2.0 + 0.03);
        assert_eq!(reply.cognitive, Some(0.5));
        assert_eq!(reply.request_id, Some(0), "the server echoes the id");
        assert!(reply.infer_ms.is_some_and(|ms| ms >= 0.0), "server_timing.infer_ms: {:?}", reply.infer_ms);
        assert_eq!(reply.raw.get("image_shape"), Some(&Field::Text("[224, 224, 3]".into())));
        assert_eq!(reply.raw.get("image_sum"), Some(&Field::Int(image_sum)));
        assert_eq!(reply.raw.get("state_sum").and_then(Field::as_f64), Some(f64::from(state.iter().sum::<f32>())));
        assert_eq!(reply.raw.get("seen_time"), Some(&Field::Int(1_700_000_000_123_456_789)));

        let second = client.infer(&step_obs(6), None).expect("reply");
        assert_eq!(second.request_id, Some(1));
        assert_eq!(second.raw.get("asa/step"), Some(&Field::Int(6)));
        assert_eq!(
            client.stats(),
            &ClientStats { requests: 2, replies: 2, ..ClientStats::default() },
            "{:?}",
            client.stats()
        );
    }

    #[test]
    fn healthz_answers_200() {
        let server = Running::start("127.0.0.1:0");
        healthz(&server.addr.to_string(), Duration::from_secs(2)).expect("healthz");
        healthz(&format!("ws://{}/", server.addr), Duration::from_secs(2)).expect("healthz with a ws:// prefix");
        // The websocket still works after health checks.
        let mut client = OpenPiClient::new(&server.url(), opts(2000)).expect("client");
        client.infer(&step_obs(1), None).expect("reply");
    }

    #[test]
    fn healthz_reports_failures() {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        let addr = listener.local_addr().expect("addr");
        let t = thread::spawn(move || {
            let (mut s, _) = listener.accept().expect("accept");
            let mut buf = [0u8; 1024];
            let _ = s.read(&mut buf);
            s.write_all(b"HTTP/1.1 503 Service Unavailable\r\nContent-Length: 0\r\n\r\n").expect("write");
        });
        let err = healthz(&addr.to_string(), Duration::from_secs(2)).expect_err("503");
        assert!(err.to_string().contains("503"), "{err}");
        t.join().expect("thread");
        // Nothing listening any more.
        assert!(matches!(healthz(&addr.to_string(), Duration::from_secs(1)), Err(PolicyError::Connect(_))));
    }

    #[test]
    fn a_late_reply_is_discarded_and_the_next_request_gets_its_own() {
        let server = Running::start("127.0.0.1:0");
        let mut client = OpenPiClient::new(&server.url(), opts(300)).expect("client");
        let mut slow = step_obs(1);
        slow.insert("asa/sleep_ms", 600i64);
        let err = client.infer(&slow, None).expect_err("times out");
        assert!(matches!(err, PolicyError::Timeout { waited_ms } if waited_ms >= 300), "{err:?}");
        // Let the late reply arrive in the socket before the next request.
        thread::sleep(Duration::from_millis(500));
        let reply = client.infer(&step_obs(2), None).expect("fresh reply");
        assert_eq!(reply.raw.get("asa/step"), Some(&Field::Int(2)), "the reply to step 2, not the late step 1");
        assert_eq!(reply.actions[0][0], 2.0);
        let stats = client.stats();
        assert_eq!((stats.discarded_late, stats.replies, stats.errors, stats.reconnects), (1, 1, 1, 0), "{stats:?}");
        assert!(stats.last_error.as_deref().is_some_and(|e| e.contains("no policy reply")), "{stats:?}");
    }

    /// A stock openpi server does not echo the id: FIFO counting must still drop the late
    /// reply, also when it arrives while the next request is waiting.
    #[test]
    fn late_reply_without_echo_is_discarded_by_count() {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        let addr = listener.local_addr().expect("addr");
        let server = thread::spawn(move || {
            let (stream, _) = listener.accept().expect("accept");
            let mut ws = tungstenite::accept(stream).expect("handshake");
            ws.send(WsMessage::binary(Message::new().to_msgpack())).expect("metadata");
            for _ in 0..2 {
                let Ok(WsMessage::Binary(b)) = ws.read() else { return };
                let mut obs = Message::from_msgpack(&b).expect("obs");
                if let Some(Field::Int(ms)) = obs.get("asa/sleep_ms") {
                    thread::sleep(Duration::from_millis(*ms as u64));
                }
                let step = match obs.remove("asa/step") {
                    Some(Field::Int(s)) => s,
                    _ => -1,
                };
                let mut reply = Message::new();
                reply.insert("actions", NdArray::from_f32(vec![1, 2], &[step as f32, 0.0]));
                ws.send(WsMessage::binary(reply.to_msgpack())).expect("reply");
            }
            let _ = ws.close(None);
            while ws.read().is_ok() {}
        });
        let mut client =
            OpenPiClient::new(&format!("ws://{addr}"), ClientOptions { action_dim: 2, ..opts(400) }).expect("client");
        let mut slow = step_obs(1);
        slow.insert("asa/sleep_ms", 500i64);
        assert!(matches!(client.infer(&slow, None), Err(PolicyError::Timeout { .. })));
        // Sent at ~400 ms; the late reply lands at ~500 ms, inside this call's wait.
        let reply = client.infer(&step_obs(2), None).expect("own reply");
        assert_eq!(reply.actions, vec![vec![2.0, 0.0]]);
        assert_eq!(reply.request_id, None);
        assert_eq!(client.stats().discarded_late, 1);
        drop(client);
        server.join().expect("server thread");
    }

    #[test]
    fn handler_error_is_a_server_error_with_its_text() {
        let server = Running::start("127.0.0.1:0");
        let mut client = OpenPiClient::new(&server.url(), opts(2000)).expect("client");
        let mut bad = step_obs(1);
        bad.insert("asa/fail", 1i64);
        match client.infer(&bad, None) {
            Err(PolicyError::Server(text)) => assert!(text.contains("ValueError: asked to fail"), "{text}"),
            other => panic!("expected a server error, got {other:?}"),
        }
        assert!(!client.is_connected(), "the connection is dropped after an error frame");
        assert!(matches!(client.infer(&step_obs(2), None), Err(PolicyError::BackingOff { .. })));
        thread::sleep(Duration::from_millis(150));
        let reply = client.infer(&step_obs(3), None).expect("reconnected");
        assert_eq!(reply.raw.get("asa/step"), Some(&Field::Int(3)));
        assert_eq!(client.stats().reconnects, 1);
        assert_eq!(client.stats().errors, 1, "BackingOff is not counted again");
    }

    #[test]
    fn reconnects_after_the_server_restarts() {
        let mut server = Running::start("127.0.0.1:0");
        let addr = server.addr;
        let mut client = OpenPiClient::new(&server.url(), opts(500)).expect("client");
        client.infer(&step_obs(1), None).expect("first reply");
        server.stop();

        // The close is noticed before sending; the immediate reconnect is refused.
        let err = client.infer(&step_obs(2), None).expect_err("server is gone");
        assert!(matches!(err, PolicyError::Connect(_)), "{err:?}");
        let err = client.infer(&step_obs(2), None).expect_err("inside the back-off window");
        assert!(matches!(err, PolicyError::BackingOff { retry_in_ms } if retry_in_ms <= 100), "{err:?}");
        thread::sleep(Duration::from_millis(120));
        let err = client.infer(&step_obs(2), None).expect_err("nothing listening");
        assert!(matches!(err, PolicyError::Connect(_)), "{err:?}");
        // The window doubled after the failed reconnect.
        let err = client.infer(&step_obs(2), None).expect_err("backing off");
        assert!(matches!(err, PolicyError::BackingOff { retry_in_ms } if retry_in_ms > 100), "{err:?}");

        let _restarted = Running::start(&addr.to_string());
        let deadline = Instant::now() + Duration::from_secs(5);
        let reply = loop {
            match client.infer(&step_obs(3), None) {
                Ok(r) => break r,
                Err(PolicyError::BackingOff { .. } | PolicyError::Connect(_)) if Instant::now() < deadline => {
                    thread::sleep(Duration::from_millis(20))
                }
                Err(e) => panic!("no reconnect: {e}"),
            }
        };
        assert_eq!(reply.raw.get("asa/step"), Some(&Field::Int(3)));
        assert_eq!(client.stats().reconnects, 1);
        assert!(client.metadata().is_some());
    }

    /// A server that went away and came back while the client was idle (between episodes)
    /// costs no failed call: the close is noticed before sending and the call reconnects.
    #[test]
    fn a_close_while_idle_reconnects_within_the_call() {
        let mut server = Running::start("127.0.0.1:0");
        let addr = server.addr;
        let mut client = OpenPiClient::new(&server.url(), opts(2000)).expect("client");
        client.infer(&step_obs(1), None).expect("first reply");
        server.stop();
        let _restarted = Running::start(&addr.to_string());
        let reply = client.infer(&step_obs(2), None).expect("reconnected within the call");
        assert_eq!(reply.raw.get("asa/step"), Some(&Field::Int(2)));
        assert_eq!(reply.request_id, Some(1));
        let stats = client.stats();
        assert_eq!((stats.reconnects, stats.errors), (1, 0), "{stats:?}");
    }

    #[test]
    fn connect_failure_is_reported_and_backs_off() {
        let port = TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port();
        let mut client = OpenPiClient::new(&format!("ws://127.0.0.1:{port}"), opts(100)).expect("client");
        assert!(matches!(client.connect(), Err(PolicyError::Connect(_))));
        assert!(matches!(client.infer(&step_obs(0), None), Err(PolicyError::BackingOff { .. })));
        assert_eq!(client.stats().errors, 1);
    }

    #[test]
    fn a_bad_reply_is_an_error_and_keeps_the_connection() {
        let server = Running::start("127.0.0.1:0");
        let mut client =
            OpenPiClient::new(&server.url(), ClientOptions { action_dim: 7, ..opts(2000) }).expect("client");
        let err = client.infer(&step_obs(1), None).expect_err("29 wide, 7 expected");
        assert!(err.to_string().contains("expected [horizon >= 1, 7]"), "{err}");
        assert!(client.is_connected());
    }
}
