//! `asa bench ik | record | sim | teleop | export | policy | review`: each compares against its named peer in the same run.

use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub which: Which,
}

#[derive(Debug, clap::Subcommand)]
pub enum Which {
    /// 7-DoF IK: ours against the `k` crate's JacobianIkSolver on the same targets.
    Ik {
        /// Random reachable targets per arm.
        #[arg(long, default_value_t = 10_000)]
        targets: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// Episode recording: three 640×480 JPEG cameras + state at 30 Hz, our episode writer
    /// against the Python `mcap` writer, in the same directory; medians of `--runs` rounds.
    Record {
        /// Episode time to write (s).
        #[arg(long, default_value_t = 600.0)]
        episode_s: f64,
        /// Rounds of every side (the order reversed every other round); the report gives medians.
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Where the benchmark makes its temporary folder for the files (default /dev/shm if it
        /// exists, else the system temp dir); the folder is removed afterwards.
        #[arg(long)]
        dir: Option<std::path::PathBuf>,
        /// Skip the Python peer (then no ratio is reported). The peer runs `.venv/bin/python`
        /// and `tests/python/bench_mcap_writer.py` of the source tree asa was built from.
        #[arg(long)]
        skip_python: bool,
        #[arg(long)]
        json: bool,
    },
    /// Teleop: send → robot command against the Python `vuer` 0.1.6 server's send → handler,
    /// and the Vuer decode alone, on the same messages.
    Teleop(super::bench_teleop::BenchTeleopArgs),
    /// Dataset export: `asa export --format lerobot` against an equivalent Python conversion
    /// (mcap, numpy, PyAV, pyarrow) of the same episodes.
    Export(super::bench_export::BenchExportArgs),
    /// Policy client: the per-request overhead besides inference, ours against openpi-client's
    /// WebsocketClientPolicy on the same server and observation.
    Policy(super::bench_policy::BenchPolicyArgs),
    /// Episode review and replay: opening a long episode with three cameras, seeking to any
    /// frame or pose by its index, and the punctuality of a replay's commands.
    Review(super::bench_review::BenchReviewArgs),
    /// Simulation: physics real-time factor per scene on each expert's motion, and render +
    /// read-back + JPEG frames per second at 640×480, against MuJoCo's own Python bindings on
    /// the same scenes, motion and frames.
    Sim {
        /// Simulated seconds of each expert's motion per scene (at most; a task the expert
        /// finishes sooner gives less).
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Frames to render.
        #[arg(long, default_value_t = 200)]
        frames: usize,
        /// The Python with `mujoco` (default: `.venv/bin/python` of the source tree asa was
        /// built from; the peer's script is that tree's `tests/python/bench_sim.py`).
        #[arg(long)]
        python: Option<std::path::PathBuf>,
        /// Skip the Python peer (then no ratios).
        #[arg(long)]
        skip_python: bool,
        #[arg(long)]
        json: bool,
    },
}

pub fn run(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    match &args.which {
        #[cfg(feature = "bench")]
        Which::Ik { targets, seed, json } => {
            let opts =
                asa_robot::bench_ik::BenchIkOptions { targets_per_arm: *targets, seed: *seed, ..Default::default() };
            let report = asa_robot::bench_ik::run(&opts)?;
            super::print(&report, *json)?;
        }
        #[cfg(not(feature = "bench"))]
        Which::Ik { .. } => anyhow::bail!(
            "this asa was built without the `bench` feature, which `asa bench ik` needs for its peer (the `k` \
             crate): cargo run --release -p asa-server --features bench -- bench ik"
        ),
        Which::Record { episode_s, runs, dir, skip_python, json } => {
            let opts = asa_recorder::bench::BenchRecordOptions {
                episode_s: *episode_s,
                runs: *runs,
                dir: dir.clone(),
                skip_python: *skip_python,
                ..Default::default()
            };
            let report = asa_recorder::bench::run(&opts)?;
            super::print(&report, *json)?;
        }
        Which::Export(a) => {
            let report = super::bench_export::run(a)?;
            super::print(&report, a.json)?;
        }
        Which::Policy(a) => {
            let report = super::bench_policy::run(a)?;
            super::print(&report, a.json)?;
        }
        Which::Review(a) => {
            let report = super::bench_review::run(a)?;
            super::print(&report, a.json)?;
        }
        Which::Teleop(a) => {
            let report = super::bench_teleop::run(a)?;
            super::print(&report, a.json)?;
        }
        Which::Sim { seconds, frames, python, skip_python, json } => {
            let opts = asa_sim::bench::BenchSimOptions {
                seconds: *seconds,
                frames: *frames,
                python: python.clone(),
                skip_python: *skip_python,
            };
            let report = asa_sim::bench::run(&opts)?;
            super::print(&report, *json)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
