//! A task's permuted-block sequence outlives the server: a lab records a task over days, with
//! restarts between sessions, and the realised counts must track the target distribution over
//! all of it — not restart a fresh block each morning, which would leave every day's partial
//! block unbalanced.
//!
//! The state is small and written whole, atomically (temporary file, then rename), when an
//! episode starts recording and when one ends — by a [`SequenceSaver`] thread, in order, so
//! that the flow's lock (which the control loop takes every tick) never waits on the disk. A draw that was prompted but never recorded is
//! offered again after a restart: the file says where the next unrecorded draw is, and the
//! sequence is deterministic from its seed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use serde::{Deserialize, Serialize};

/// What a restart needs to continue the sequence, and the counts to show for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceState {
    pub task: String,
    pub seed: u64,
    pub block_size: usize,
    /// The configs and weights the sequence was drawn for: a changed catalog starts afresh.
    pub configs: Vec<(String, f64)>,
    /// Index of the first draw no episode has recorded yet.
    pub next_draw: u64,
    /// Episodes recorded per config (any outcome).
    pub recorded: BTreeMap<String, u64>,
    /// Episodes kept per config (success or failure).
    pub done: BTreeMap<String, u64>,
}

/// Why a saved sequence could not be read. The server then starts a new one and says so; the
/// unreadable file is left where it is for a person to look at.
#[derive(Debug, thiserror::Error)]
pub enum SequenceError {
    #[error("reading {path}: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{path} is not a saved sequence: {source}")]
    Parse { path: PathBuf, source: serde_json::Error },
    #[error("writing {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

/// `DIR/randomization/<task>.json` — beside the episodes, not among them, so that listing and
/// counting episodes never sees it.
pub fn path(data: &Path, task: &str) -> PathBuf {
    data.join("randomization").join(format!("{}.json", asa_recorder::layout::sanitize(task)))
}

/// The saved state, or `None` when there is none yet.
pub fn load(path: &Path) -> Result<Option<SequenceState>, SequenceError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(SequenceError::Read { path: path.to_owned(), source }),
    };
    serde_json::from_slice(&bytes).map(Some).map_err(|source| SequenceError::Parse { path: path.to_owned(), source })
}

/// Writes the state whole: a crash mid-write leaves the previous state, never half of one.
pub fn save(path: &Path, state: &SequenceState) -> Result<(), SequenceError> {
    let err = |source| SequenceError::Write { path: path.to_owned(), source };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let tmp = path.with_extension("json.tmp");
    let bytes = serde_json::to_vec_pretty(state).map_err(|e| err(std::io::Error::other(e)))?;
    std::fs::write(&tmp, bytes).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// Saves states off the caller's thread, oldest first; when several are waiting only the newest
/// is written. Dropping it waits for what was handed over to be on disk.
pub struct SequenceSaver {
    tx: Option<Sender<SequenceState>>,
    thread: Option<JoinHandle<()>>,
    /// The last save's failure, until a save succeeds.
    error: Arc<Mutex<Option<String>>>,
}

impl SequenceSaver {
    pub fn new(path: PathBuf) -> Self {
        let (tx, rx) = channel::<SequenceState>();
        let error = Arc::new(Mutex::new(None));
        let err = error.clone();
        let thread = std::thread::Builder::new()
            .name("sequence-saver".into())
            .spawn(move || {
                while let Ok(mut state) = rx.recv() {
                    while let Ok(newer) = rx.try_recv() {
                        state = newer;
                    }
                    let outcome = save(&path, &state).map_err(|e| {
                        tracing::warn!("{e}");
                        format!("the randomization sequence could not be saved: {e}")
                    });
                    if let Ok(mut slot) = err.lock() {
                        *slot = outcome.err();
                    }
                }
            })
            .ok();
        if thread.is_none()
            && let Ok(mut slot) = error.lock()
        {
            *slot = Some("the randomization sequence cannot be saved: no thread for it".into());
        }
        Self { tx: thread.as_ref().map(|_| tx), thread, error }
    }

    /// Hands `state` over to be written; never waits.
    pub fn save(&self, state: &SequenceState) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(state.clone());
        }
    }

    /// Why the last save failed, if it did (shown to the experimenter).
    pub fn error(&self) -> Option<String> {
        self.error.lock().ok().and_then(|e| e.clone())
    }
}

impl Drop for SequenceSaver {
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl SequenceState {
    /// Whether this saved sequence can be continued for `configs` and `block_size`, under
    /// `seed` when one was asked for explicitly.
    pub fn continues(&self, configs: &[(String, f64)], block_size: usize, seed: Option<u64>) -> bool {
        self.configs == configs && self.block_size == block_size && seed.is_none_or(|s| s == self.seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> SequenceState {
        SequenceState {
            task: "ring_peg".into(),
            seed: 7,
            block_size: 10,
            configs: vec![("near".into(), 0.492), ("far".into(), 0.508)],
            next_draw: 13,
            recorded: BTreeMap::from([("near".into(), 6), ("far".into(), 7)]),
            done: BTreeMap::from([("near".into(), 5), ("far".into(), 7)]),
        }
    }

    #[test]
    fn a_saved_sequence_reads_back_and_is_continued_only_when_it_matches() {
        let dir = tempfile::tempdir().expect("temp dir");
        let p = path(dir.path(), "ring_peg");
        assert!(load(&p).expect("absent is fine").is_none());
        let s = state();
        save(&p, &s).expect("saved");
        let back = load(&p).expect("read").expect("present");
        assert_eq!(back, s);
        assert!(back.continues(&s.configs, 10, None));
        assert!(back.continues(&s.configs, 10, Some(7)));
        assert!(!back.continues(&s.configs, 10, Some(8)), "another seed asked for");
        assert!(!back.continues(&s.configs, 5, None), "another block size");
        assert!(!back.continues(&[("near".into(), 0.5), ("far".into(), 0.5)], 10, None), "another catalog");
        assert!(!p.with_extension("json.tmp").exists());
    }

    #[test]
    fn a_damaged_file_is_an_error_that_names_it() {
        let dir = tempfile::tempdir().expect("temp dir");
        let p = path(dir.path(), "ring_peg");
        std::fs::create_dir_all(p.parent().expect("parent")).expect("dir");
        std::fs::write(&p, b"{\"task\": \"ring_peg\", \"seed\": ").expect("write");
        let e = load(&p).expect_err("truncated JSON");
        assert!(e.to_string().contains("ring_peg.json"), "{e}");
    }
}
