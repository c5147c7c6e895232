//! The `asa` binary as a user meets it: help text, and clear errors for bad input.

use std::process::Command;

fn asa(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).output().expect("run asa")
}

#[test]
fn help_describes_every_subcommand() {
    let out = asa(&["--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for sub in ["serve", "sim", "episodes", "replay", "review", "export", "collect", "eval", "bench", "tasks"] {
        let line =
            help.lines().find(|l| l.trim_start().starts_with(sub)).unwrap_or_else(|| panic!("{sub} missing:\n{help}"));
        assert!(line.trim_start().len() > sub.len() + 10, "{sub} has no description: {line:?}");
    }
}

#[test]
fn replaying_a_missing_or_non_episode_file_is_a_clear_error() {
    let out = asa(&["replay", "some-episode.mcap"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "no fake output on stdout");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("some-episode.mcap") && !err.contains("panicked"), "{err}");
    let dir = tempfile::tempdir().expect("tmp");
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not an episode at all").expect("write");
    let out = asa(&["replay", junk.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a readable MCAP file"), "{err}");
}

#[test]
fn a_usage_error_is_reported_by_clap() {
    let out = asa(&["serve", "--port", "not-a-port"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--port"));
}

/// The head/chassis threshold is an angle above zero, on `asa eval` and `asa serve` alike.
#[test]
fn a_chassis_turn_threshold_that_is_not_a_positive_angle_is_refused() {
    for args in [
        &["eval", "--chassis-turn-above=-1"][..],
        &["eval", "--chassis-turn-above", "nan"],
        &["serve", "--policy", "model:nowhere", "--chassis-turn-above", "0"],
    ] {
        let out = asa(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--chassis-turn-above") && err.contains("positive angle"), "{args:?}: {err}");
    }
}

/// The grip close threshold lies between 0 and the open threshold (0.7), so the hysteresis
/// keeps a band, on `asa eval` and `asa serve` alike.
#[test]
fn a_grip_close_threshold_outside_the_hysteresis_band_is_refused() {
    for args in [
        &["eval", "--grip-close-below", "0"][..],
        &["eval", "--grip-close-below", "0.7"],
        &["eval", "--grip-close-below", "nan"],
        &["serve", "--policy", "model:nowhere", "--grip-close-below", "0.9"],
    ] {
        let out = asa(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--grip-close-below"), "{args:?}: {err}");
    }
}

/// A mirror side is a side, and mirrors only a policy trained here: any other is refused
/// before a trial runs, naming the flag.
#[test]
fn a_mirror_side_is_a_side_of_a_trained_policy() {
    for (args, code) in [
        (&["eval", "--mirror-side", "up"][..], 2),
        (&["serve", "--policy", "model:nowhere", "--mirror-side", "both"], 2),
        (&["eval", "--task", "croissant_search", "--policy", "scripted", "--mirror-side", "left"], 1),
    ] {
        let out = asa(args);
        assert_eq!(out.status.code(), Some(code), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--mirror-side") && !err.contains("panicked"), "{args:?}: {err}");
    }
}

/// A chunk executes at least one action and at most the whole chunk, on `asa eval` and `asa
/// serve` alike (refused before a policy is loaded or a port bound).
#[test]
fn an_execute_count_outside_the_chunk_is_refused() {
    let eval: &[&str] = &["eval", "--task", "croissant_search"];
    let serve: &[&str] = &["serve", "--policy", "model:nowhere", "--port", "0"];
    for (n, args) in [("0", eval), ("31", eval), ("0", serve), ("31", serve)] {
        let mut all = args.to_vec();
        all.extend(["--execute", n]);
        let out = asa(&all);
        assert_eq!(out.status.code(), Some(1), "{args:?} --execute {n}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--execute must be between 1 and the chunk's 30") && !err.contains("panicked"), "{err}");
    }
}

/// A policy of no kind `asa eval` knows (a typo) is refused before any trial, naming the
/// kinds it does know, even when it comes after a policy that would have run.
#[test]
fn an_unknown_policy_kind_is_refused_naming_the_known_ones() {
    let out = asa(&["eval", "--task", "croissant_search", "--policy", "scripted", "--policy", "modle:/tmp/p"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "no trial ran");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--policy modle:/tmp/p") && err.contains("model:DIR") && !err.contains("panicked"), "{err}");
}
