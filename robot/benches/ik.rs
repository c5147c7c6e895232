//! Criterion micro-benches of the arm kinematics: FK, Jacobian, tracking and global IK.

use std::hint::black_box;

use asa_robot::ik::{self, IkParams};
use asa_robot::kinematics::{Monte02, Side};
use asa_robot::rng::SplitMix64;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SVector;

fn benches(c: &mut Criterion) {
    let model = Monte02::load().expect("Monte02 URDF");
    let chain = model.arm(Side::Left).clone();
    let mut rng = SplitMix64::new(3);
    let truth: SVector<f64, 7> = SVector::from_fn(|i, _| rng.uniform(chain.lower[i], chain.upper[i]));
    let target = chain.fk(&truth);
    let seed = chain.clamp(&truth.map(|x| x + 0.05));
    let p = IkParams::default();
    c.bench_function("arm_fk", |b| b.iter(|| chain.fk(black_box(&truth))));
    c.bench_function("arm_jacobian", |b| b.iter(|| chain.jacobian(black_box(&truth))));
    c.bench_function("arm_ik_tracking", |b| {
        b.iter(|| ik::solve_tracking(&chain, black_box(&target), &seed, &seed, &p))
    });
    c.bench_function("arm_ik_global", |b| b.iter(|| ik::solve_global(&chain, black_box(&target), &chain.mid(), &p, 1)));
}

criterion_group!(ik_benches, benches);
criterion_main!(ik_benches);
