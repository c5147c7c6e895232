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
    for sub in [
        "serve", "sim", "episodes", "replay", "review", "export", "train", "collect", "eval", "policy", "bench",
        "tasks",
    ] {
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

/// Every subcommand (and every subcommand of those) answers `--help`, with its options
/// described: a user finds what each one takes without the README.
#[test]
fn every_subcommand_has_help() {
    fn commands(help: &str) -> Vec<String> {
        let Some(at) = help.find("Commands:") else { return vec![] };
        help[at..]
            .lines()
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .filter_map(|l| l.split_whitespace().next())
            .filter(|c| *c != "help")
            .map(str::to_owned)
            .collect()
    }
    let mut todo: Vec<Vec<String>> =
        commands(&String::from_utf8_lossy(&asa(&["--help"]).stdout)).into_iter().map(|c| vec![c]).collect();
    let mut seen = 0;
    while let Some(path) = todo.pop() {
        let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
        args.push("--help");
        let out = asa(&args);
        assert!(out.status.success(), "asa {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.contains("Usage: asa ") && help.lines().count() > 4, "asa {}:\n{help}", args.join(" "));
        for sub in commands(&help) {
            let mut p = path.clone();
            p.push(sub);
            todo.push(p);
        }
        seen += 1;
    }
    assert!(seen >= 20, "only {seen} commands found");
    let bench = String::from_utf8_lossy(&asa(&["bench", "--help"]).stdout).into_owned();
    for b in ["ik", "record", "sim", "teleop", "export", "policy", "review"] {
        assert!(commands(&bench).iter().any(|c| c == b), "asa bench --help lacks {b}:\n{bench}");
    }
    let eval = String::from_utf8_lossy(&asa(&["eval", "--help"]).stdout).into_owned();
    assert!(eval.contains("--json") && eval.contains("Print the report as one JSON object"), "{eval}");
}

/// The deployment flags a parser can check alone are refused by it, naming the flag, on `asa
/// eval` and `asa serve` alike: a threshold that is not a positive angle, a grip action out
/// of (0, 1), a side that is no side, a chunk that executes nothing.
#[test]
fn a_deployment_flag_out_of_its_range_is_refused_by_the_parser() {
    for (args, flag) in [
        (&["eval", "--chassis-turn-above=-1"][..], "--chassis-turn-above"),
        (&["eval", "--chassis-turn-above", "nan"], "--chassis-turn-above"),
        (&["serve", "--policy", "model:nowhere", "--chassis-turn-above", "0"], "--chassis-turn-above"),
        (&["eval", "--grip-close-below", "0"], "--grip-close-below"),
        (&["eval", "--grip-close-below", "nan"], "--grip-close-below"),
        (&["serve", "--policy", "model:nowhere", "--grip-open-above", "1.5"], "--grip-open-above"),
        (&["eval", "--mirror-side", "up"], "--mirror-side"),
        (&["serve", "--policy", "model:nowhere", "--mirror-side", "both"], "--mirror-side"),
        (&["eval", "--execute", "0"], "--execute"),
        (&["eval", "--camera-fps", "100"], "--camera-fps"),
        (&["train", "--out", "x", "--temporal-ensemble=-1"], "--temporal-ensemble"),
    ] {
        let out = asa(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag) && !err.contains("panicked"), "{args:?}: {err}");
    }
}

/// What only the policy can tell (its kind; its chunk's length where it says it before
/// replying) is checked when it is loaded, before a trial runs or a port is bound, naming the
/// deploy block's field. A remote policy's chunks are checked as they come (`--execute 31` is
/// fine for a server that answers 50 actions): `asa_deploy::chunk` tests that.
#[test]
fn a_deployment_the_policy_cannot_take_is_refused_before_anything_runs() {
    let remote = "ws://127.0.0.1:9";
    for (args, says) in [
        (
            &["eval", "--task", "croissant_search", "--policy", remote, "--request-lead", "10"][..],
            "deploy.request_lead",
        ),
        (&["serve", "--policy", remote, "--port", "0", "--request-lead", "10"], "deploy.request_lead"),
        (
            &["eval", "--task", "croissant_search", "--policy", remote, "--grip-close-below", "0.8"],
            "deploy.grip_close_below",
        ),
        (&["eval", "--task", "croissant_search", "--policy", remote, "--mirror-side", "left"], "mirror_side"),
        (&["eval", "--task", "croissant_search", "--policy", "scripted", "--mirror-side", "left"], "--mirror-side"),
        (&["serve", "--port", "0", "--camera-fps", "10", "--execute", "5"], "--execute"),
    ] {
        let out = asa(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing ran");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says) && !err.contains("panicked"), "{args:?}: {err}");
    }
}

/// A policy of no kind `asa eval` knows (a typo) is refused before any trial, naming the
/// kinds it does know, even when it comes after a policy that would have run.
#[test]
fn an_unknown_policy_kind_is_refused_naming_the_known_ones() {
    let out = asa(&["eval", "--task", "croissant_search", "--policy", "scripted", "--policy", "modle:/tmp/p"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty(), "no trial ran");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--policy") && err.contains("modle:/tmp/p") && err.contains("model:DIR"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
