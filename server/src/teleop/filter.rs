//! The 1€ filter (Casiez et al., CHI 2012): smooths hand tremor at rest without adding lag in
//! fast motion, by raising the cutoff with speed.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Filter settings. Defaults tuned for tracked poses in metres at 30–90 Hz: 1.5 Hz cutoff at
/// rest, rising by 2 Hz per m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneEuroParams {
    pub min_cutoff: f64,
    pub beta: f64,
    pub d_cutoff: f64,
}

impl Default for OneEuroParams {
    fn default() -> Self {
        Self { min_cutoff: 1.5, beta: 2.0, d_cutoff: 1.0 }
    }
}

fn alpha(cutoff: f64, dt: f64) -> f64 {
    let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff);
    1.0 / (1.0 + tau / dt)
}

/// A 1€ filter over a vector of `N` values.
#[derive(Debug, Clone)]
pub struct OneEuro<const N: usize> {
    params: OneEuroParams,
    x: Option<[f64; N]>,
    dx: [f64; N],
}

impl<const N: usize> OneEuro<N> {
    pub fn new(params: OneEuroParams) -> Self {
        Self { params, x: None, dx: [0.0; N] }
    }

    /// Starts over from the next sample (e.g. on clutch engage).
    pub fn reset(&mut self) {
        self.x = None;
        self.dx = [0.0; N];
    }

    /// Filters one sample taken `dt` seconds after the previous one.
    pub fn filter(&mut self, value: [f64; N], dt: f64) -> [f64; N] {
        let Some(prev) = self.x else {
            self.x = Some(value);
            return value;
        };
        let dt = dt.clamp(1e-4, 1.0);
        let ad = alpha(self.params.d_cutoff, dt);
        let mut speed2 = 0.0;
        for i in 0..N {
            let d = (value[i] - prev[i]) / dt;
            self.dx[i] += ad * (d - self.dx[i]);
            speed2 += self.dx[i] * self.dx[i];
        }
        let a = alpha(self.params.min_cutoff + self.params.beta * speed2.sqrt(), dt);
        let mut out = prev;
        for i in 0..N {
            out[i] += a * (value[i] - prev[i]);
        }
        self.x = Some(out);
        out
    }
}

/// A pose filter: 1€ on the position, and the rotation moved toward the sample by the same
/// adaptive factor (a slerp), so rotation and translation lag alike.
#[derive(Debug, Clone)]
pub struct PoseFilter {
    position: OneEuro<3>,
    rotation: Option<UnitQuaternion<f64>>,
    params: OneEuroParams,
}

impl PoseFilter {
    pub fn new(params: OneEuroParams) -> Self {
        Self { position: OneEuro::new(params), rotation: None, params }
    }

    pub fn reset(&mut self) {
        self.position.reset();
        self.rotation = None;
    }

    pub fn filter(&mut self, pose: &Isometry3<f64>, dt: f64) -> Isometry3<f64> {
        let p = pose.translation.vector;
        let fp = self.position.filter([p.x, p.y, p.z], dt);
        let r = match self.rotation {
            None => pose.rotation,
            Some(prev) => {
                let angle = prev.angle_to(&pose.rotation);
                let rate = angle / dt.clamp(1e-4, 1.0);
                let a = alpha(self.params.min_cutoff + self.params.beta * rate * 0.2, dt.clamp(1e-4, 1.0));
                // Renormalised: repeated slerps drift off the unit sphere.
                UnitQuaternion::new_normalize(prev.slerp(&pose.rotation, a).into_inner())
            }
        };
        self.rotation = Some(r);
        Isometry3::from_parts(Translation3::from(Vector3::new(fp[0], fp[1], fp[2])), r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_at_rest_is_smoothed_and_a_step_is_followed() {
        let mut f = OneEuro::<1>::new(OneEuroParams::default());
        let mut rng = asa_robot::rng::SplitMix64::new(1);
        let mut max_dev: f64 = 0.0;
        for _ in 0..300 {
            let noisy = 1.0 + rng.uniform(-0.002, 0.002);
            let out = f.filter([noisy], 1.0 / 90.0)[0];
            max_dev = max_dev.max((out - 1.0).abs());
        }
        assert!(max_dev < 0.002, "at rest the output stays inside the noise band: {max_dev}");
        // A 10 cm step is followed within a quarter of a second.
        let mut out = 0.0;
        for _ in 0..23 {
            out = f.filter([1.1], 1.0 / 90.0)[0];
        }
        assert!((out - 1.1).abs() < 0.01, "{out}");
    }

    #[test]
    fn the_pose_filter_keeps_unit_rotations_and_converges() {
        let mut f = PoseFilter::new(OneEuroParams::default());
        let a = Isometry3::identity();
        let b =
            Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5));
        f.filter(&a, 0.011);
        let mut out = a;
        for _ in 0..60 {
            out = f.filter(&b, 0.011);
        }
        assert!((out.translation.vector - b.translation.vector).norm() < 0.005);
        assert!(out.rotation.angle_to(&b.rotation) < 0.02);
        assert!((out.rotation.quaternion().norm() - 1.0).abs() < 1e-9);
    }
}
