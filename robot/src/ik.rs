//! Inverse kinematics for a fixed-size chain (the 7-DoF arms): damped least squares with a
//! null-space posture term and joint limits enforced at every step. Tracking warm-starts from
//! the current configuration (small steps, no branch flips along smooth paths); global solves
//! add random restarts within a time budget. An unreachable target yields the closest
//! configuration found and an error — never NaN.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Matrix6, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

use crate::chain::{Chain, Frame};
use crate::rng::SplitMix64;

/// Solver settings; the defaults are what teleop and the benchmark use.
#[derive(Debug, Clone, PartialEq)]
pub struct IkParams {
    /// Convergence: position (m) and rotation (rad) error.
    pub pos_tol: f64,
    pub rot_tol: f64,
    /// Iterations per attempt (one seed).
    pub max_iters: usize,
    /// Damping λ² = `damping_min` + `damping_error` · ½|e|² (large when far, small near).
    pub damping_min: f64,
    pub damping_error: f64,
    /// Null-space pull toward the posture, per iteration (fraction of the gap).
    pub posture_gain: f64,
    /// Largest change of one joint in one iteration (rad), so steps stay local.
    pub max_step: f64,
    /// Time budget of a global solve, restarts included.
    pub time_budget: Duration,
    /// Upper bound on restarts of a global solve.
    pub max_restarts: usize,
}

impl Default for IkParams {
    fn default() -> Self {
        IkParams {
            pos_tol: 1e-5,
            rot_tol: 1e-4,
            max_iters: 60,
            damping_min: 1e-6,
            damping_error: 0.5,
            posture_gain: 0.02,
            max_step: 0.4,
            time_budget: Duration::from_millis(5),
            max_restarts: 500,
        }
    }
}

/// A converged solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution<const N: usize> {
    pub q: SVector<f64, N>,
    pub pos_err: f64,
    pub rot_err: f64,
    pub iterations: usize,
    pub restarts: usize,
}

/// Why IK did not converge; `Unreachable` carries the closest configuration found, which is
/// within limits and finite, so a caller can still move toward the target.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError<const N: usize> {
    #[error("IK target is not finite")]
    NonFiniteTarget,
    #[error("IK seed is not finite")]
    NonFiniteSeed,
    #[error("IK target not reached: closest is {pos_err:.4} m / {rot_err:.4} rad away after {restarts} restarts")]
    Unreachable { best: SVector<f64, N>, pos_err: f64, rot_err: f64, restarts: usize },
}

impl<const N: usize> IkError<N> {
    /// The closest configuration, when there is one.
    pub fn best(&self) -> Option<SVector<f64, N>> {
        match self {
            IkError::Unreachable { best, .. } => Some(*best),
            _ => None,
        }
    }
}

#[inline(always)]
fn error(tip: &Frame, tp: &Vector3<f64>, tq: &UnitQuaternion<f64>) -> Vector6<f64> {
    let dp = tp - tip.p;
    let cur = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(tip.r));
    let dq = tq * cur.inverse();
    let dr = crate::se3::quat_log(&dq);
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

struct Attempt<const N: usize> {
    q: SVector<f64, N>,
    pos_err: f64,
    rot_err: f64,
    iterations: usize,
    converged: bool,
}

/// One DLS descent from `seed`. Everything is stack-allocated.
fn descend<const N: usize>(
    chain: &Chain<N>,
    tp: &Vector3<f64>,
    tq: &UnitQuaternion<f64>,
    seed: &SVector<f64, N>,
    posture: &SVector<f64, N>,
    p: &IkParams,
) -> Attempt<N> {
    let mut q = chain.clamp(seed);
    let mut best = Attempt { q, pos_err: f64::INFINITY, rot_err: f64::INFINITY, iterations: 0, converged: false };
    let mut best_cost = f64::INFINITY;
    for it in 0..=p.max_iters {
        let (tip, j) = chain.jacobian_frame(&q);
        let e = error(&tip, tp, tq);
        let pe = e.fixed_rows::<3>(0).norm();
        let re = e.fixed_rows::<3>(3).norm();
        let cost = pe + 0.1 * re;
        if cost < best_cost {
            best_cost = cost;
            best = Attempt { q, pos_err: pe, rot_err: re, iterations: it, converged: false };
        }
        if pe < p.pos_tol && re < p.rot_tol {
            best.converged = true;
            return best;
        }
        if it == p.max_iters {
            break;
        }
        let lambda2 = p.damping_min + p.damping_error * 0.5 * e.norm_squared();
        let z: SVector<f64, N> = (posture - q) * p.posture_gain;
        let mut dq = dls_step(&j, &e, &z, lambda2);
        // Joints resting on a limit and pushed outward drop out of the step (active set).
        let mut mask_any = false;
        let mut jm = j;
        for i in 0..N {
            let at_lo = q[i] <= chain.lower[i] + 1e-12 && dq[i] < 0.0;
            let at_hi = q[i] >= chain.upper[i] - 1e-12 && dq[i] > 0.0;
            if at_lo || at_hi {
                jm.column_mut(i).fill(0.0);
                mask_any = true;
            }
        }
        if mask_any {
            let mut zm = z;
            for i in 0..N {
                if jm.column(i).iter().all(|x| *x == 0.0) {
                    zm[i] = 0.0;
                }
            }
            dq = dls_step(&jm, &e, &zm, lambda2);
        }
        let m = dq.amax();
        if m > p.max_step {
            dq *= p.max_step / m;
        }
        q = chain.clamp(&(q + dq));
    }
    best
}

/// dq = z + Jᵀ (J Jᵀ + λ² I)⁻¹ (e − J z): the damped least-squares step with the posture
/// velocity z projected into the (damped) null space, using one 6×6 solve.
#[inline(always)]
fn dls_step<const N: usize>(
    j: &SMatrix<f64, 6, N>,
    e: &Vector6<f64>,
    z: &SVector<f64, N>,
    lambda2: f64,
) -> SVector<f64, N> {
    let mut a: Matrix6<f64> = j * j.transpose();
    for k in 0..6 {
        a[(k, k)] += lambda2;
    }
    let r = e - j * z;
    match a.cholesky() {
        Some(c) => z + j.transpose() * c.solve(&r),
        None => *z,
    }
}

fn check_inputs<const N: usize>(target: &Isometry3<f64>, seed: &SVector<f64, N>) -> Result<(), IkError<N>> {
    let t = target.translation.vector;
    let r = target.rotation.coords;
    if !(t.iter().all(|x| x.is_finite()) && r.iter().all(|x| x.is_finite())) {
        return Err(IkError::NonFiniteTarget);
    }
    if !seed.iter().all(|x| x.is_finite()) {
        return Err(IkError::NonFiniteSeed);
    }
    Ok(())
}

/// Tracking solve: one descent from the current configuration `seed`, the null space pulled
/// toward `posture` (pass the seed itself to stay put). Fast, local, continuous.
pub fn solve_tracking<const N: usize>(
    chain: &Chain<N>,
    target: &Isometry3<f64>,
    seed: &SVector<f64, N>,
    posture: &SVector<f64, N>,
    params: &IkParams,
) -> Result<IkSolution<N>, IkError<N>> {
    check_inputs(target, seed)?;
    let a = descend(chain, &target.translation.vector, &target.rotation, seed, posture, params);
    if a.converged {
        Ok(IkSolution { q: a.q, pos_err: a.pos_err, rot_err: a.rot_err, iterations: a.iterations, restarts: 0 })
    } else {
        Err(IkError::Unreachable { best: a.q, pos_err: a.pos_err, rot_err: a.rot_err, restarts: 0 })
    }
}

/// Global solve: a descent from `seed`, then from random in-limit configurations (drawn from
/// `rng_seed`) until one converges or the time budget is spent. The posture is the middle of
/// the joint ranges.
pub fn solve_global<const N: usize>(
    chain: &Chain<N>,
    target: &Isometry3<f64>,
    seed: &SVector<f64, N>,
    params: &IkParams,
    rng_seed: u64,
) -> Result<IkSolution<N>, IkError<N>> {
    check_inputs(target, seed)?;
    let start = Instant::now();
    let posture = chain.mid();
    let tp = target.translation.vector;
    let mut rng = SplitMix64::new(rng_seed);
    let mut best: Option<Attempt<N>> = None;
    let mut s = *seed;
    for restart in 0..=params.max_restarts {
        let a = descend(chain, &tp, &target.rotation, &s, &posture, params);
        if a.converged {
            return Ok(IkSolution {
                q: a.q,
                pos_err: a.pos_err,
                rot_err: a.rot_err,
                iterations: a.iterations,
                restarts: restart,
            });
        }
        let better = best.as_ref().is_none_or(|b| a.pos_err + 0.1 * a.rot_err < b.pos_err + 0.1 * b.rot_err);
        if better {
            best = Some(a);
        }
        if start.elapsed() >= params.time_budget {
            let b = best.as_ref().map_or((s, f64::INFINITY, f64::INFINITY), |b| (b.q, b.pos_err, b.rot_err));
            return Err(IkError::Unreachable { best: b.0, pos_err: b.1, rot_err: b.2, restarts: restart });
        }
        s = SVector::<f64, N>::from_fn(|i, _| rng.uniform(chain.lower[i], chain.upper[i]));
    }
    let b = best.map_or((*seed, f64::INFINITY, f64::INFINITY), |b| (b.q, b.pos_err, b.rot_err));
    Err(IkError::Unreachable { best: b.0, pos_err: b.1, rot_err: b.2, restarts: params.max_restarts })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Monte02, Side};

    fn arm() -> Chain<7> {
        Monte02::load().unwrap().arm(Side::Left).clone()
    }

    fn random_q(chain: &Chain<7>, rng: &mut SplitMix64) -> SVector<f64, 7> {
        SVector::from_fn(|i, _| rng.uniform(chain.lower[i], chain.upper[i]))
    }

    #[test]
    fn tracking_from_a_nearby_seed_converges_within_limits() {
        let chain = arm();
        let mut rng = SplitMix64::new(1);
        let p = IkParams::default();
        for _ in 0..50 {
            let truth = random_q(&chain, &mut rng);
            let target = chain.fk(&truth);
            let seed = chain.clamp(&truth.map(|x| x + rng.uniform(-0.087, 0.087)));
            let s = solve_tracking(&chain, &target, &seed, &seed, &p).unwrap();
            assert!(chain.within_limits(&s.q, 0.0));
            let (dp, dr) = crate::se3::pose_distance(&chain.fk(&s.q), &target);
            assert!(dp < 1e-4 && dr < 1e-3);
        }
    }

    #[test]
    fn global_solves_reachable_targets() {
        let chain = arm();
        let mut rng = SplitMix64::new(2);
        // Bounded by restarts, not time, so the test is deterministic on a loaded machine.
        let p = IkParams { time_budget: Duration::from_secs(60), max_restarts: 300, ..IkParams::default() };
        for k in 0..20 {
            let target = chain.fk(&random_q(&chain, &mut rng));
            let s = solve_global(&chain, &target, &chain.mid(), &p, k).unwrap();
            assert!(chain.within_limits(&s.q, 0.0));
        }
    }

    #[test]
    fn unreachable_target_returns_closest_finite_configuration() {
        let chain = arm();
        let target = Isometry3::translation(3.0, 0.0, 0.0);
        let p = IkParams { time_budget: Duration::from_millis(2), ..IkParams::default() };
        let err = solve_global(&chain, &target, &chain.mid(), &p, 0).unwrap_err();
        let IkError::Unreachable { best, pos_err, .. } = err else { panic!("{err:?}") };
        assert!(best.iter().all(|x| x.is_finite()));
        assert!(chain.within_limits(&best, 0.0));
        // The arm reaches out toward the target: about 3 m minus the reach.
        assert!(pos_err.is_finite() && pos_err < 3.0);
    }

    #[test]
    fn non_finite_inputs_are_errors() {
        let chain = arm();
        let p = IkParams::default();
        let bad = Isometry3::translation(f64::NAN, 0.0, 0.0);
        assert_eq!(solve_tracking(&chain, &bad, &chain.mid(), &chain.mid(), &p), Err(IkError::NonFiniteTarget));
        let seed = SVector::<f64, 7>::repeat(f64::NAN);
        assert_eq!(solve_tracking(&chain, &chain.fk(&chain.mid()), &seed, &seed, &p), Err(IkError::NonFiniteSeed));
    }

    #[test]
    fn smooth_path_has_no_branch_flips() {
        let m = Monte02::load().unwrap();
        for (side, home) in [(Side::Left, crate::monte02::LEFT_ARM_HOME), (Side::Right, crate::monte02::RIGHT_ARM_HOME)]
        {
            let chain = m.arm(side);
            let home = SVector::<f64, 7>::from_column_slice(&home);
            let start = chain.fk(&home);
            let p = IkParams::default();
            let mut q = home;
            // A 0.1 m circle in the plane facing the robot at 90 Hz over 4 s: steps of ~1.7 mm.
            for i in 0..=360 {
                let a = std::f64::consts::TAU * i as f64 / 360.0;
                let mut t = start;
                t.translation.vector += Vector3::new(0.0, 0.1 * (a.cos() - 1.0), 0.1 * a.sin());
                let s = solve_tracking(chain, &t, &q, &home, &p).unwrap();
                assert!((s.q - q).amax() < 0.05, "{side:?} step {i}: jump {}", (s.q - q).amax());
                q = s.q;
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 32, ..Default::default() })]
        #[test]
        fn any_finite_target_gives_a_finite_in_limit_answer(
            x in -2.0..2.0f64, y in -2.0..2.0f64, z in -2.0..2.0f64,
            rx in -3.0..3.0f64, ry in -3.0..3.0f64, rz in -3.0..3.0f64,
        ) {
            let chain = arm();
            let target = Isometry3::new(Vector3::new(x, y, z), Vector3::new(rx, ry, rz));
            let p = IkParams { max_iters: 30, time_budget: Duration::from_micros(300), ..IkParams::default() };
            let q = match solve_global(&chain, &target, &chain.mid(), &p, 7) {
                Ok(s) => s.q,
                Err(e) => e.best().unwrap(),
            };
            proptest::prop_assert!(q.iter().all(|v| v.is_finite()));
            proptest::prop_assert!(chain.within_limits(&q, 0.0));
        }
    }
}
