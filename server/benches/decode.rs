//! The Vuer decoder on the messages `asa bench teleop` times (0.0.98 CONTROLLER_MOVE with both
//! controllers and full gamepad states, and HEAD_MOVE), for quick iteration on its speed.
//! `cargo bench -p asa-server --bench decode`

use std::hint::black_box;

use asa_server::cmd::bench_teleop::messages;
use asa_server::vuer::decode::decode;
use criterion::{Criterion, criterion_group, criterion_main};

fn decode_bench(c: &mut Criterion) {
    let msgs = messages(90.0);
    let (controllers, head) = (&msgs[0], &msgs[1]);
    c.bench_function("decode CONTROLLER_MOVE", |b| b.iter(|| decode(black_box(controllers))));
    c.bench_function("decode HEAD_MOVE", |b| b.iter(|| decode(black_box(head))));
}

criterion_group!(benches, decode_bench);
criterion_main!(benches);
