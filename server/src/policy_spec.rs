//! A policy's address (`--policy` of `asa eval` and `asa serve`), parsed once, and the one
//! place that loads what it names together with the deploy block it runs with: a policy
//! folder's own, an ONNX sidecar's, a `--deploy FILE` for a remote policy, or the paper's
//! deployment; flags given on the command line override single fields.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::Context as _;
use asa_deploy::{DeployConfig, Policy};
use asa_policy::ClientOptions;
use asa_policy::deploy::{ObservationKeys, ObservationShape, RemotePolicy};
use asa_policy::onnx::OnnxPolicy;
use asa_sim::eval::Deployed;

/// What `--policy` names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolicySpec {
    /// The task's scripted expert (`scripted`; `asa eval` only).
    Scripted,
    /// An openpi websocket policy server (`ws://HOST:PORT`).
    Remote(String),
    /// An ONNX model run in this process, with its sidecar beside it (`onnx:PATH`).
    Onnx(PathBuf),
    /// A policy folder written by `asa train`, run in this process (`model:DIR`).
    Model(PathBuf),
}

impl FromStr for PolicySpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let non_empty = |rest: &str, what: &str| {
            if rest.is_empty() { Err(format!("{s:?}: {what} is missing")) } else { Ok(PathBuf::from(rest)) }
        };
        if s == "scripted" {
            Ok(Self::Scripted)
        } else if let Some(rest) = s.strip_prefix("ws://") {
            if rest.is_empty() {
                return Err(format!("{s:?}: the server's HOST:PORT is missing"));
            }
            Ok(Self::Remote(s.to_owned()))
        } else if let Some(rest) = s.strip_prefix("onnx:") {
            non_empty(rest, "the model's PATH").map(Self::Onnx)
        } else if let Some(rest) = s.strip_prefix("model:") {
            non_empty(rest, "the policy folder").map(Self::Model)
        } else {
            Err(format!(
                "{s:?} is no policy: expected scripted (the task's expert), ws://HOST:PORT (an openpi websocket \
                 policy server), onnx:PATH (an ONNX model) or model:DIR (a policy trained by asa train)"
            ))
        }
    }
}

impl fmt::Display for PolicySpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Scripted => f.write_str("scripted"),
            Self::Remote(url) => f.write_str(url),
            Self::Onnx(p) => write!(f, "onnx:{}", p.display()),
            Self::Model(d) => write!(f, "model:{}", d.display()),
        }
    }
}

/// What every remote policy is reached with, and the deployment flags of the command line.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Renamed observation keys for a remote policy.
    pub keys: ObservationKeys,
    pub client: ClientOptions,
    /// A deploy block for a remote policy (`--deploy FILE`).
    pub deploy_file: Option<PathBuf>,
    /// The deploy flags as parsed, and the ids of those given on the command line.
    pub flags: DeployConfig,
    pub explicit: Vec<String>,
}

impl LoadOptions {
    /// The options of a command line whose `--policy-keys` is `keys` (a JSON file).
    pub fn new(keys: Option<&Path>, flags: DeployConfig, explicit: Vec<String>) -> anyhow::Result<Self> {
        let keys = match keys {
            Some(f) => ObservationKeys::from_json_file(f).map_err(anyhow::Error::msg)?,
            None => ObservationKeys::default(),
        };
        Ok(Self { keys, flags, explicit, ..Default::default() })
    }
}

/// A loaded policy and the deployment it runs with.
pub struct Hosted {
    pub policy: Box<dyn Policy + Send>,
    pub deployed: Deployed,
}

impl PolicySpec {
    /// Loads (or, for a remote policy, prepares to connect to) the policy, and settles its
    /// deployment: its own block with the flags' fields over it, checked against what the
    /// policy takes. `None` for the scripted expert.
    pub fn load(&self, opts: &LoadOptions) -> anyhow::Result<Option<Hosted>> {
        // The chunk length, where the policy says it before its first reply.
        let (policy, block, source, chunk_length): (Box<dyn Policy + Send>, DeployConfig, String, Option<usize>) =
            match self {
                Self::Scripted => return Ok(None),
                Self::Remote(url) => {
                    let (block, source) = match &opts.deploy_file {
                        Some(f) => (read_deploy_file(f)?, f.display().to_string()),
                        None => (DeployConfig::paper(), "the paper's deployment (no --deploy FILE)".to_owned()),
                    };
                    // The history goes out at the block's length from the first request on.
                    let (merged, _) = block.overridden_by(&opts.flags, &opts.explicit).map_err(anyhow::Error::msg)?;
                    let shape = ObservationShape { history: merged.history_length, ..Default::default() };
                    let remote = RemotePolicy::new(url, opts.client.clone(), opts.keys.clone(), shape)?;
                    (Box::new(remote), block, source, None)
                }
                Self::Onnx(path) => {
                    let model = OnnxPolicy::load(path).map_err(anyhow::Error::msg)?;
                    let sidecar = asa_policy::onnx::sidecar_path(path);
                    let history = model.sidecar.proprio_history;
                    let (block, source) = match &model.sidecar.deploy {
                        Some(d) => (d.clone(), sidecar.display().to_string()),
                        // The graph's own history length, the rest the paper's.
                        None => (
                            DeployConfig { history_length: history.saturating_sub(1), ..DeployConfig::paper() },
                            format!("the paper's deployment ({} has no deploy block)", sidecar.display()),
                        ),
                    };
                    let (merged, _) = block.overridden_by(&opts.flags, &opts.explicit).map_err(anyhow::Error::msg)?;
                    anyhow::ensure!(
                        merged.history_length + 1 == history,
                        "deploy.history_length is {} but {} takes {history} states (proprio_history)",
                        merged.history_length,
                        sidecar.display()
                    );
                    let chunk_length = model.chunk_length();
                    (Box::new(model), block, source, chunk_length)
                }
                Self::Model(dir) => {
                    let model = asa_train::ModelPolicy::load(dir)?;
                    let block = model.config.deploy.clone();
                    let source = dir.join(asa_train::config::CONFIG_FILE).display().to_string();
                    let chunk_length = model.config.model().chunk;
                    let (merged, _) = block.overridden_by(&opts.flags, &opts.explicit).map_err(anyhow::Error::msg)?;
                    model.config.check_deploy(&merged).map_err(anyhow::Error::msg).with_context(|| source.clone())?;
                    let model = model.with_mirror_side(merged.mirror_side.0)?;
                    (Box::new(model), block, source, Some(chunk_length))
                }
            };
        let (settings, overridden) = block.overridden_by(&opts.flags, &opts.explicit).map_err(anyhow::Error::msg)?;
        settings.check(chunk_length).map_err(anyhow::Error::msg).with_context(|| source.clone())?;
        anyhow::ensure!(
            settings.mirror_side.0.is_none() || matches!(self, Self::Model(_)),
            "deploy.mirror_side plans a side on the mirror image, which only a policy trained by asa train \
             (--policy model:DIR) does; {self} cannot"
        );
        Ok(Some(Hosted { policy, deployed: Deployed { settings, chunk_length, source, overridden } }))
    }
}

/// A `--deploy FILE`: a JSON deploy block (fields left out keep the recipe's defaults).
fn read_deploy_file(path: &Path) -> anyhow::Result<DeployConfig> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading the deploy block {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a deploy block", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_policy_address_parses_once_and_prints_back() {
        for s in ["scripted", "ws://127.0.0.1:8000", "onnx:m.onnx", "model:policy"] {
            assert_eq!(s.parse::<PolicySpec>().expect(s).to_string(), s);
        }
        assert_eq!("model:p".parse::<PolicySpec>(), Ok(PolicySpec::Model("p".into())));
        for bad in ["model:", "onnx:", "ws://", "http://x", "expert"] {
            let e = bad.parse::<PolicySpec>().expect_err(bad);
            assert!(e.contains(bad), "{e}");
        }
        assert!("pi0".parse::<PolicySpec>().expect_err("unknown").contains("model:DIR"));
    }
}
