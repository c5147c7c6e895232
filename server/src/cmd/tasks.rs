//! `asa tasks`: the task catalog.

use std::fmt::Write as _;
use std::process::ExitCode;

use asa_robot::tasks::TaskCatalog;

#[derive(Debug, clap::Args)]
pub struct TasksArgs {
    /// Print the catalog as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &TasksArgs) -> anyhow::Result<ExitCode> {
    let catalog = TaskCatalog::builtin()?;
    if args.json {
        println!("{}", serde_json::to_string(&catalog)?);
        return Ok(ExitCode::SUCCESS);
    }
    print!("{}", table(&catalog));
    Ok(ExitCode::SUCCESS)
}

fn table(catalog: &TaskCatalog) -> String {
    let mut out = String::new();
    for t in &catalog.tasks {
        let paradigm =
            serde_json::to_value(t.paradigm).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default();
        let _ = writeln!(out, "{} ({paradigm}) — {}", t.name, t.title);
        let _ = writeln!(out, "  protocol: {}", t.protocol);
        for (i, s) in t.subtasks.iter().enumerate() {
            let _ = writeln!(out, "  sub-task {}: {s}", i + 1);
        }
        for c in &t.configs {
            let _ = writeln!(out, "  config {:<11} {:>5.1}%  {}", c.name, c.weight * 100.0, c.prompt);
        }
        let _ = writeln!(out, "  search time: {}", t.search_time);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_every_task_and_config_with_its_share() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let t = table(&catalog);
        assert!(t.contains("croissant_search (ID-VD)"), "{t}");
        assert!(t.contains("right_back   43.6%"), "{t}");
        assert_eq!(t.matches("  config ").count(), 11);
    }
}
