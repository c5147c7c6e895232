//! One module per subcommand that does real work.

pub mod bench;
pub mod bench_export;
pub mod bench_policy;
pub mod bench_review;
pub mod bench_teleop;
pub mod collect;
pub mod episodes;
pub mod eval;
pub mod export;
pub mod policy;
pub mod replay;
pub mod review;
pub mod sim;
pub mod tasks;
pub mod train;

/// Prints a report as one JSON object or as its human-readable form.
pub fn print<T: serde::Serialize + std::fmt::Display>(value: &T, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(value)?);
    } else {
        println!("{value}");
    }
    Ok(())
}
