//! Runs the IK benchmark: `cargo run --release -p asa-robot --features bench --example bench_ik [-- --json] [--targets N]`.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut opts = asa_robot::bench_ik::BenchIkOptions::default();
    if let Some(i) = args.iter().position(|a| a == "--targets")
        && let Some(n) = args.get(i + 1).and_then(|s| s.parse().ok())
    {
        opts.targets_per_arm = n;
    }
    match asa_robot::bench_ik::run(&opts) {
        Ok(r) if args.iter().any(|a| a == "--json") => println!("{}", r.to_json()),
        Ok(r) => println!("{r}"),
        Err(e) => {
            eprintln!("bench ik: {e}");
            std::process::exit(1);
        }
    }
}
