//! The robot link: how the server and any robot (the sim node, or a real Monte02 behind a
//! zenoh bridge) find each other.
//!
//! Sessions never scout: a lab network full of other zenoh peers must not leak commands into
//! a robot it did not mean to drive, so every endpoint is explicit.

pub mod convert;
pub mod robot;
pub mod topics;

pub use topics::Topics;

pub use zenoh;

/// Why a zenoh session could not be configured or opened.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// An endpoint string zenoh does not accept (e.g. missing `tcp/` prefix).
    #[error("invalid zenoh endpoint {endpoint:?}: {reason}")]
    Endpoint { endpoint: String, reason: String },
    /// zenoh refused to open the session (port taken, peer unreachable, ...).
    #[error("cannot open zenoh session ({what}): {reason}")]
    Open { what: String, reason: String },
}

/// Which way a session reaches its peer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// Accept connections on this locator, e.g. `tcp/127.0.0.1:7447` (the robot side).
    Listen(String),
    /// Connect to this locator (the server side).
    Connect(String),
}

impl Endpoint {
    fn locator(&self) -> &str {
        match self {
            Endpoint::Listen(s) | Endpoint::Connect(s) => s,
        }
    }
}

/// A peer-mode zenoh configuration with multicast and gossip scouting off and exactly the
/// given endpoint, so the link only ever talks to the peer it was pointed at.
pub fn session_config(endpoint: &Endpoint) -> Result<zenoh::Config, LinkError> {
    let locator = endpoint.locator();
    if !locator.starts_with("tcp/") {
        return Err(LinkError::Endpoint {
            endpoint: locator.to_owned(),
            reason: "only tcp/HOST:PORT endpoints are built in".to_owned(),
        });
    }
    let endpoints = serde_json::json!([locator]);
    let (listen, connect) = match endpoint {
        Endpoint::Listen(_) => (endpoints, serde_json::json!([])),
        Endpoint::Connect(_) => (serde_json::json!([]), endpoints),
    };
    let json = serde_json::json!({
        "mode": "peer",
        "listen": { "endpoints": listen },
        "connect": { "endpoints": connect },
        "scouting": { "multicast": { "enabled": false }, "gossip": { "enabled": false } },
    });
    zenoh::Config::from_json5(&json.to_string())
        .map_err(|e| LinkError::Endpoint { endpoint: locator.to_owned(), reason: e.to_string() })
}

/// Opens a session on the given endpoint with [`session_config`].
pub async fn open(endpoint: &Endpoint) -> Result<zenoh::Session, LinkError> {
    let config = session_config(endpoint)?;
    zenoh::open(config).await.map_err(|e| LinkError::Open { what: format!("{endpoint:?}"), reason: e.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn rejects_a_locator_without_protocol() {
        let err = session_config(&Endpoint::Connect("127.0.0.1:7447".into())).unwrap_err();
        assert!(err.to_string().contains("tcp/"), "{err}");
    }

    /// Smoke test: two real peers on loopback, scouting off, exchange a message and its reply.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn zenoh_peers_round_trip_on_loopback() {
        let port = free_port();
        let locator = format!("tcp/127.0.0.1:{port}");
        let robot = open(&Endpoint::Listen(locator.clone())).await.expect("listener");
        let server = open(&Endpoint::Connect(locator)).await.expect("connector");

        // The robot echoes every ping back with a prefix.
        let pings = robot.declare_subscriber("asa/test/ping").await.expect("sub ping");
        let pong_pub = robot.declare_publisher("asa/test/pong").await.expect("pub pong");
        let pongs = server.declare_subscriber("asa/test/pong").await.expect("sub pong");
        let ping_pub = server.declare_publisher("asa/test/ping").await.expect("pub ping");
        tokio::spawn(async move {
            while let Ok(sample) = pings.recv_async().await {
                let mut reply = b"echo:".to_vec();
                reply.extend_from_slice(&sample.payload().to_bytes());
                if pong_pub.put(reply).await.is_err() {
                    break;
                }
            }
        });

        // Declarations propagate asynchronously: resend until the echo comes back.
        let payload = [0u8, 1, 2, 255, 254];
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        let reply = loop {
            ping_pub.put(payload.to_vec()).await.expect("put");
            match tokio::time::timeout(Duration::from_millis(200), pongs.recv_async()).await {
                Ok(Ok(sample)) => break sample.payload().to_bytes().to_vec(),
                _ if tokio::time::Instant::now() < deadline => continue,
                _ => panic!("no echo within 10 s"),
            }
        };
        let mut expected = b"echo:".to_vec();
        expected.extend_from_slice(&payload);
        assert_eq!(reply, expected);
    }

    fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("free port")
    }
}
