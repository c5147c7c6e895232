//! A minimal openpi-protocol server: what `asa policy serve` runs, and the reference peer
//! for tests and demos. Real openpi clients (`WebsocketClientPolicy`) talk to it unchanged.
//!
//! Per connection: the metadata frame, then one reply per observation frame, each with
//! `server_timing.infer_ms` and, when the request carries [`REQUEST_ID_KEY`], that id echoed.
//! A handler error is sent as a text frame and the connection closed with 1011, as openpi
//! does. `GET /healthz` on the same port answers 200.

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::panic::{self, AssertUnwindSafe};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use tracing::{debug, info, warn};
use tungstenite::protocol::frame::coding::CloseCode;
use tungstenite::protocol::{CloseFrame, WebSocketConfig};
use tungstenite::{Error as WsError, HandshakeError, Message as WsMessage, WebSocket};

use crate::MAX_MESSAGE_BYTES;
use crate::client::is_timeout;
use crate::error::PolicyError;
use crate::message::{Field, Message};
use crate::reply::{INFER_MS_KEY, REQUEST_ID_KEY, SERVER_TIMING_KEY};

/// How often idle loops look at the stop flag.
const POLL: Duration = Duration::from_millis(20);
/// How long a client may take to send its HTTP request line and finish the handshake.
const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(5);
/// A request line longer than this is not one we serve.
const MAX_REQUEST_LINE: usize = 8192;
/// A reply write that blocks this long means the client is gone or stuck.
const WRITE_TIMEOUT: Duration = Duration::from_secs(5);
/// openpi's close reason after an error frame.
const ERROR_REASON: &str = "Internal server error. Traceback included in previous frame.";

/// A policy behind the server. Each connection gets its own (from the `make` closure given to
/// [`PolicyServer::serve`]), so per-episode state never leaks between clients.
pub trait Handler: Send {
    /// The metadata frame sent on connect (openpi servers often send `{}`).
    fn metadata(&self) -> Message;
    /// One observation to one reply (must contain `actions`). `Err(text)` is sent to the
    /// client as the error frame (a traceback, in openpi) and ends the connection.
    fn infer(&mut self, obs: &Message) -> Result<Message, String>;
}

/// A bound, not yet serving, policy server.
#[derive(Debug)]
pub struct PolicyServer {
    listener: TcpListener,
    addr: SocketAddr,
}

impl PolicyServer {
    /// Binds `addr` (e.g. `0.0.0.0:8000`, or `127.0.0.1:0` for a free port in tests).
    pub fn bind(addr: &str) -> Result<Self, PolicyError> {
        let with_addr = |e: io::Error| PolicyError::Io(io::Error::new(e.kind(), format!("binding {addr}: {e}")));
        let listener = TcpListener::bind(addr).map_err(with_addr)?;
        // Non-blocking so the accept loop can notice the stop flag.
        listener.set_nonblocking(true).map_err(with_addr)?;
        let addr = listener.local_addr().map_err(with_addr)?;
        Ok(PolicyServer { listener, addr })
    }

    /// The bound address (the real port when bound to port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Serves until `stop` is set, then closes every connection (close code 1001) and
    /// returns once their threads have ended, so the port can be bound again at once.
    ///
    /// One thread per connection, each with its own handler from `make()`. `GET /healthz`
    /// gets 200 "OK"; any other request goes through the websocket handshake. A handler
    /// `Err` (or panic) is sent as a text frame and the connection closed with 1011. The
    /// request's [`REQUEST_ID_KEY`] is echoed into the reply, and `server_timing.infer_ms`
    /// added.
    pub fn serve<H: Handler + 'static>(
        self,
        make: impl Fn() -> H + Send + Sync + 'static,
        stop: Arc<AtomicBool>,
    ) -> Result<(), PolicyError> {
        let make = Arc::new(make);
        let mut connections: Vec<JoinHandle<()>> = Vec::new();
        info!(addr = %self.addr, "policy server listening");
        while !stop.load(Ordering::Acquire) {
            match self.listener.accept() {
                Ok((stream, peer)) => {
                    let make = make.clone();
                    let stop = stop.clone();
                    let spawned = thread::Builder::new()
                        .name(format!("policy-conn-{}", peer.port()))
                        .spawn(move || connection(stream, peer, &*make, &stop));
                    match spawned {
                        Ok(t) => connections.push(t),
                        Err(e) => warn!(%peer, %e, "cannot start a connection thread; dropping the connection"),
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => thread::sleep(POLL),
                Err(e) => {
                    // EMFILE, ECONNABORTED, ...: transient for a server; keep serving.
                    warn!(%e, "accept failed");
                    thread::sleep(POLL);
                }
            }
            connections.retain(|t| !t.is_finished());
        }
        drop(self.listener);
        for t in connections {
            if t.join().is_err() {
                warn!("a policy connection thread panicked");
            }
        }
        info!(addr = %self.addr, "policy server stopped");
        Ok(())
    }
}

/// What the first line of the HTTP request asks for.
enum Request {
    Health,
    Websocket,
}

fn connection<H: Handler>(stream: TcpStream, peer: SocketAddr, make: &dyn Fn() -> H, stop: &AtomicBool) {
    match serve_connection(stream, make, stop) {
        Ok(()) => debug!(%peer, "policy connection ended"),
        Err(e) => debug!(%peer, %e, "policy connection ended with an error"),
    }
}

fn serve_connection<H: Handler>(stream: TcpStream, make: &dyn Fn() -> H, stop: &AtomicBool) -> Result<(), String> {
    fn err(what: &'static str) -> impl Fn(io::Error) -> String {
        move |e| format!("{what}: {e}")
    }
    // Accepted sockets inherit non-blocking mode on some platforms.
    stream.set_nonblocking(false).map_err(err("socket setup"))?;
    stream.set_nodelay(true).map_err(err("socket setup"))?;
    stream.set_write_timeout(Some(WRITE_TIMEOUT)).map_err(err("socket setup"))?;
    match peek_request(&stream, stop).map_err(err("reading the request"))? {
        None => return Ok(()),
        Some(Request::Health) => return answer_health(stream).map_err(err("answering /healthz")),
        Some(Request::Websocket) => {}
    }
    let mut ws = handshake(stream)?;
    ws.get_ref().set_read_timeout(Some(POLL)).map_err(err("socket setup"))?;
    let mut handler = make();
    ws.send(WsMessage::binary(handler.metadata().to_msgpack())).map_err(|e| format!("sending metadata: {e}"))?;
    loop {
        match ws.read() {
            Ok(WsMessage::Binary(frame)) => match answer(&mut handler, &frame) {
                Ok(bytes) => ws.send(WsMessage::binary(bytes)).map_err(|e| format!("sending a reply: {e}"))?,
                Err(text) => {
                    warn!(error = %text.lines().last().unwrap_or(""), "policy request failed; closing with 1011");
                    fail(&mut ws, text);
                    return Ok(());
                }
            },
            Ok(WsMessage::Text(_)) => {
                fail(&mut ws, "expected a binary msgpack frame, got a text frame".into());
                return Ok(());
            }
            // Pings are answered and a close is acknowledged by tungstenite inside read().
            Ok(_) => {}
            Err(WsError::Io(e)) if is_timeout(&e) => {
                if stop.load(Ordering::Acquire) {
                    let _ = ws.close(Some(CloseFrame { code: CloseCode::Away, reason: "server stopping".into() }));
                    drain(&mut ws, Duration::from_millis(250));
                    return Ok(());
                }
            }
            Err(WsError::ConnectionClosed | WsError::AlreadyClosed) => return Ok(()),
            Err(e) => return Err(format!("reading a request: {e}")),
        }
    }
}

/// Runs the handler on one request frame: the reply bytes, or the error text to send.
fn answer<H: Handler>(handler: &mut H, frame: &[u8]) -> Result<Vec<u8>, String> {
    let obs = Message::from_msgpack(frame).map_err(|e| format!("invalid observation: {e}"))?;
    let start = Instant::now();
    let result = panic::catch_unwind(AssertUnwindSafe(|| handler.infer(&obs)));
    let infer_ms = start.elapsed().as_secs_f64() * 1000.0;
    let mut reply = match result {
        Ok(reply) => reply?,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a non-string panic".into());
            return Err(format!("policy handler panicked: {what}"));
        }
    };
    if let Some(id) = obs.get(REQUEST_ID_KEY) {
        reply.insert(REQUEST_ID_KEY, id.clone());
    }
    let mut timing = match reply.remove(SERVER_TIMING_KEY) {
        Some(Field::Map(m)) => m,
        _ => Message::new(),
    };
    timing.insert(INFER_MS_KEY, infer_ms);
    reply.insert(SERVER_TIMING_KEY, timing);
    Ok(reply.to_msgpack())
}

/// openpi's error path: the text frame, then close 1011, then wait (briefly) for the peer.
fn fail(ws: &mut WebSocket<TcpStream>, text: String) {
    let _ = ws.send(WsMessage::text(text));
    let _ = ws.close(Some(CloseFrame { code: CloseCode::Error, reason: ERROR_REASON.into() }));
    drain(ws, Duration::from_secs(1));
}

/// Drives the close handshake until the peer answers or goes away (at most `patience`).
fn drain(ws: &mut WebSocket<TcpStream>, patience: Duration) {
    let deadline = Instant::now() + patience;
    while Instant::now() < deadline {
        match ws.read() {
            Ok(_) => {}
            Err(WsError::Io(e)) if is_timeout(&e) => {}
            Err(_) => break,
        }
    }
}

/// Peeks (without consuming) until the request line is in, and classifies it. `None`: the
/// client went away (or the server is stopping) before sending one.
fn peek_request(stream: &TcpStream, stop: &AtomicBool) -> io::Result<Option<Request>> {
    stream.set_read_timeout(Some(POLL))?;
    let deadline = Instant::now() + HANDSHAKE_TIMEOUT;
    let mut buf = vec![0u8; MAX_REQUEST_LINE];
    let mut seen = 0;
    loop {
        match stream.peek(&mut buf) {
            Ok(0) => return Ok(None),
            Ok(n) => {
                if let Some(end) = buf[..n].windows(2).position(|w| w == b"\r\n") {
                    return Ok(Some(classify(&buf[..end])));
                }
                if n == buf.len() {
                    // Not an HTTP request line we know; let the handshake refuse it.
                    return Ok(Some(Request::Websocket));
                }
                if n == seen {
                    // peek returns at once while old bytes sit unread: wait for more.
                    thread::sleep(Duration::from_millis(2));
                }
                seen = n;
            }
            Err(e) if is_timeout(&e) => {}
            Err(e) => return Err(e),
        }
        if stop.load(Ordering::Acquire) {
            return Ok(None);
        }
        if Instant::now() >= deadline {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "no HTTP request line"));
        }
    }
}

fn classify(request_line: &[u8]) -> Request {
    let line = String::from_utf8_lossy(request_line);
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next(), parts.next().unwrap_or(""));
    let path = target.split('?').next().unwrap_or(target);
    if method == Some("GET") && path == "/healthz" { Request::Health } else { Request::Websocket }
}

/// 200 "OK", after reading the request head so closing does not reset the connection
/// before the client has read the answer.
fn answer_health(mut stream: TcpStream) -> io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_millis(200)))?;
    let mut head = Vec::new();
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") && head.len() < MAX_REQUEST_LINE {
        match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => head.extend_from_slice(&buf[..n]),
            Err(e) if is_timeout(&e) => break,
            Err(e) => return Err(e),
        }
    }
    stream.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: 3\r\nConnection: close\r\n\r\nOK\n",
    )?;
    stream.flush()?;
    stream.shutdown(Shutdown::Write)?;
    // Let the client close first (reading to EOF), bounded.
    let deadline = Instant::now() + Duration::from_secs(1);
    while Instant::now() < deadline {
        match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(_) => {}
            Err(e) if is_timeout(&e) => {}
            Err(_) => break,
        }
    }
    Ok(())
}

fn handshake(stream: TcpStream) -> Result<WebSocket<TcpStream>, String> {
    stream.set_read_timeout(Some(POLL)).map_err(|e| format!("socket setup: {e}"))?;
    let config =
        WebSocketConfig::default().max_message_size(Some(MAX_MESSAGE_BYTES)).max_frame_size(Some(MAX_MESSAGE_BYTES));
    let deadline = Instant::now() + HANDSHAKE_TIMEOUT;
    let mut attempt = tungstenite::accept_with_config(stream, Some(config));
    loop {
        match attempt {
            Ok(ws) => return Ok(ws),
            Err(HandshakeError::Interrupted(mid)) if Instant::now() < deadline => attempt = mid.handshake(),
            Err(HandshakeError::Interrupted(_)) => return Err("websocket handshake timed out".into()),
            Err(HandshakeError::Failure(e)) => return Err(format!("websocket handshake: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::client::{ClientOptions, OpenPiClient};
    use crate::numpy::NdArray;

    struct Panicky;

    impl Handler for Panicky {
        fn metadata(&self) -> Message {
            Message::new()
        }
        fn infer(&mut self, obs: &Message) -> Result<Message, String> {
            if obs.get("boom").is_some() {
                panic!("boom requested");
            }
            let mut m = Message::new();
            m.insert("actions", NdArray::from_f32(vec![1, 1], &[1.0]));
            let mut timing = Message::new();
            timing.insert("own", 1i64);
            m.insert(SERVER_TIMING_KEY, timing);
            Ok(m)
        }
    }

    fn start() -> (SocketAddr, Arc<AtomicBool>, JoinHandle<Result<(), PolicyError>>) {
        let server = PolicyServer::bind("127.0.0.1:0").expect("bind");
        let addr = server.local_addr();
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        (addr, stop, thread::spawn(move || server.serve(|| Panicky, s)))
    }

    fn http(addr: SocketAddr, request: &str) -> String {
        let mut s = TcpStream::connect(addr).expect("connect");
        s.set_read_timeout(Some(Duration::from_secs(2))).expect("timeout");
        s.write_all(request.as_bytes()).expect("write");
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        out
    }

    #[test]
    fn healthz_and_plain_http() {
        let (addr, stop, t) = start();
        let ok = http(addr, "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(ok.starts_with("HTTP/1.1 200 OK\r\n") && ok.ends_with("\r\n\r\nOK\n"), "{ok:?}");
        let ok = http(addr, "GET /healthz?probe=1 HTTP/1.0\r\n\r\n");
        assert!(ok.starts_with("HTTP/1.1 200"), "{ok:?}");
        let refused = http(addr, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(refused.is_empty() || !refused.starts_with("HTTP/1.1 200"), "{refused:?}");
        stop.store(true, Ordering::Release);
        t.join().expect("thread").expect("serve");
    }

    #[test]
    fn panics_become_error_frames_and_timing_merges() {
        let (addr, stop, t) = start();
        let mut client =
            OpenPiClient::new(&format!("ws://{addr}"), ClientOptions { action_dim: 1, ..Default::default() })
                .expect("client");
        let reply = client.infer(&Message::new(), None).expect("reply");
        let timing = reply.raw.get_map(SERVER_TIMING_KEY).expect("server_timing");
        assert_eq!(timing.get("own"), Some(&Field::Int(1)), "the handler's own timing fields are kept");
        assert!(timing.get(INFER_MS_KEY).and_then(Field::as_f64).is_some());
        let mut boom = Message::new();
        boom.insert("boom", true);
        match client.infer(&boom, None) {
            Err(PolicyError::Server(text)) => assert!(text.contains("panicked: boom requested"), "{text}"),
            other => panic!("expected a server error, got {other:?}"),
        }
        stop.store(true, Ordering::Release);
        t.join().expect("thread").expect("serve");
    }

    #[test]
    fn text_frames_and_garbage_get_1011() {
        let (addr, stop, t) = start();
        let (mut ws, _) = tungstenite::connect(format!("ws://{addr}/")).expect("connect");
        assert!(matches!(ws.read(), Ok(WsMessage::Binary(_))), "metadata first");
        ws.send(WsMessage::binary(vec![0xc1])).expect("send");
        match ws.read() {
            Ok(WsMessage::Text(t)) => assert!(t.contains("invalid observation"), "{t}"),
            other => panic!("{other:?}"),
        }
        match ws.read() {
            Ok(WsMessage::Close(Some(f))) => assert_eq!(f.code, CloseCode::Error),
            other => panic!("{other:?}"),
        }
        drop(ws);
        stop.store(true, Ordering::Release);
        t.join().expect("thread").expect("serve");
    }

    #[test]
    fn bind_failure_names_the_address() {
        let taken = PolicyServer::bind("127.0.0.1:0").expect("bind");
        let addr = taken.local_addr().to_string();
        let err = PolicyServer::bind(&addr).expect_err("in use");
        assert!(err.to_string().contains(&addr), "{err}");
    }
}
