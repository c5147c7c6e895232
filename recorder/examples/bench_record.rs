//! `cargo run --release -p asa-recorder --example bench_record [-- --json] [--episode-s S]
//! [--compression none|lz4|zstd] [--skip-python] [--dir DIR]` — the same as `asa bench record`.

use asa_recorder::bench::{BenchRecordOptions, run};

fn main() {
    let mut opts = BenchRecordOptions::default();
    let mut json = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--json" => json = true,
            "--skip-python" => opts.skip_python = true,
            "--episode-s" => opts.episode_s = args.next().and_then(|v| v.parse().ok()).unwrap_or(opts.episode_s),
            "--dir" => opts.dir = args.next().map(Into::into),
            "--compression" => {
                opts.compression = match args.next().as_deref() {
                    Some("lz4") => Some(mcap::Compression::Lz4),
                    Some("zstd") => Some(mcap::Compression::Zstd),
                    _ => None,
                }
            }
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    match run(&opts) {
        Ok(r) if json => println!("{}", serde_json::to_string(&r).unwrap_or_default()),
        Ok(r) => println!("{r}"),
        Err(e) => {
            eprintln!("bench record: {e}");
            std::process::exit(1);
        }
    }
}
