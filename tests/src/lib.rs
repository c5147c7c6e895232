//! Shared helpers for the cross-component tests in `tests/tests/`.

use std::path::PathBuf;
use std::process::Command;

/// The repository root, from this crate's location.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The interop virtual environment's Python. Its absence is a setup failure, reported as
/// such rather than skipped: a skipped interop test would hide a broken install step.
pub fn interop_python() -> Command {
    let python = repo_root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run `scripts/setup.sh venv` (the README's test command does)",
        python.display()
    );
    Command::new(python)
}

/// The Python of `.venv-openpi`, which has openpi's own client package (it pins numpy<2, so it
/// cannot share `.venv`). Missing: a setup failure, as for [`interop_python`].
pub fn openpi_python() -> Command {
    let python = repo_root().join(".venv-openpi/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run `scripts/setup.sh venv` (the README's test command does)",
        python.display()
    );
    Command::new(python)
}

/// A small ONNX policy built by `onnx.helper` (`tests/python/make_onnx_policy.py`) in `dir`:
/// `policy.onnx`, its sidecar `policy.json`, and onnxruntime's outputs on fixed inputs
/// (`reference.json`). Returns the model's path.
pub fn make_onnx_policy(dir: &std::path::Path) -> PathBuf {
    let out =
        interop_python().arg(repo_root().join("tests/python/make_onnx_policy.py")).arg(dir).output().expect("python");
    assert!(out.status.success(), "make_onnx_policy.py: {}", String::from_utf8_lossy(&out.stderr));
    dir.join("policy.onnx")
}
