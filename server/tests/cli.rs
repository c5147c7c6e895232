//! The `asa` binary as a user meets it: help text, and honest refusal of unbuilt commands.

use std::process::Command;

fn asa(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).output().expect("run asa")
}

#[test]
fn help_describes_every_subcommand() {
    let out = asa(&["--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for sub in ["serve", "sim", "episodes", "replay", "export", "collect", "eval", "bench", "tasks"] {
        let line =
            help.lines().find(|l| l.trim_start().starts_with(sub)).unwrap_or_else(|| panic!("{sub} missing:\n{help}"));
        assert!(line.trim_start().len() > sub.len() + 10, "{sub} has no description: {line:?}");
    }
}

#[test]
fn an_unbuilt_subcommand_exits_non_zero_and_says_so() {
    let out = asa(&["replay", "some-episode.mcap"]);
    assert_eq!(out.status.code(), Some(3));
    assert!(out.stdout.is_empty(), "no fake output on stdout");
    assert!(String::from_utf8_lossy(&out.stderr).contains("`asa replay` is not built yet"));
}

#[test]
fn a_usage_error_is_reported_by_clap() {
    let out = asa(&["serve", "--port", "not-a-port"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--port"));
}
