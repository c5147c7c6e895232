//! State noise: each training sample's states moved by a random offset — the hands and the
//! viewpoint by up to a distance, the head's yaw and pitch by up to an angle — while what the
//! chunk must reach stays the demonstration's. A chunk of deltas then learns to bring a
//! displaced hand or head back to where the demonstration went, not to repeat its motion from
//! wherever it is. Without it the demonstrations never show a displaced state, and a deployed
//! policy's small bias per plan adds up: the head's pitch went from 0.80 to 0.59 in 20 plans.

use asa_robot::action_space::{ACTION_DIM, layout};
use asa_robot::rng::SplitMix64;

/// How far a sample's states are moved, uniformly in ±each (0: not at all). In JSON
/// `[POSITION, ANGLE]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "[f32; 2]", into = "[f32; 2]")]
pub struct StateNoise {
    /// Metres, on each axis of both hands' positions and the viewpoint's.
    pub position: f32,
    /// Radians, on the viewpoint's yaw and pitch.
    pub angle: f32,
}

impl StateNoise {
    /// Whether any state is moved.
    pub fn is_off(&self) -> bool {
        self.position == 0.0 && self.angle == 0.0
    }

    /// One sample's offset.
    pub fn draw(&self, rng: &mut SplitMix64) -> Offset {
        let mut u = |a: f32| if a > 0.0 { rng.uniform(-f64::from(a), f64::from(a)) as f32 } else { 0.0 };
        Offset {
            viewpoint: [u(self.position), u(self.position), u(self.position)],
            yaw: u(self.angle),
            pitch: u(self.angle),
            left: [u(self.position), u(self.position), u(self.position)],
            right: [u(self.position), u(self.position), u(self.position)],
        }
    }
}

impl From<[f32; 2]> for StateNoise {
    fn from([position, angle]: [f32; 2]) -> Self {
        Self { position, angle }
    }
}

impl From<StateNoise> for [f32; 2] {
    fn from(n: StateNoise) -> Self {
        [n.position, n.angle]
    }
}

impl std::str::FromStr for StateNoise {
    type Err = String;
    /// `POSITION,ANGLE`, e.g. `0.03,0.08` (metres, radians), or `0` for none.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("{s:?} is not POSITION,ANGLE (metres and radians, e.g. 0.03,0.08) nor 0");
        let value = |x: &str| x.trim().parse::<f32>().ok().filter(|v| v.is_finite() && *v >= 0.0);
        match s.split_once(',') {
            None if value(s) == Some(0.0) => Ok(Self::default()),
            None => Err(bad()),
            Some((p, a)) => Ok(Self { position: value(p).ok_or_else(bad)?, angle: value(a).ok_or_else(bad)? }),
        }
    }
}

/// One sample's displacement of its states (the same for each state of its history: a drift).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Offset {
    pub viewpoint: [f32; 3],
    pub yaw: f32,
    pub pitch: f32,
    pub left: [f32; 3],
    pub right: [f32; 3],
}

impl Offset {
    /// Moves a 29-D state (`ACTION_NAMES` layout): positions added, the viewpoint's rotation
    /// turned by the yaw and pitch offsets and written back as a rotation (its first two
    /// columns), so a moved state is one a robot can be in.
    pub fn apply(&self, x: &mut [f32; ACTION_DIM]) {
        for (block, d) in [(layout::VIEWPOINT, self.viewpoint), (layout::LEFT, self.left), (layout::RIGHT, self.right)]
        {
            for (x, d) in x[layout::position(block)].iter_mut().zip(d) {
                *x += d;
            }
        }
        if self.yaw != 0.0 || self.pitch != 0.0 {
            // The viewpoint's forward axis: the first column of its rotation.
            let r = layout::rotation(layout::VIEWPOINT);
            let f = [x[r.start], x[r.start + 1], x[r.start + 2]];
            let yaw = f[1].atan2(f[0]) + self.yaw;
            let pitch = (-f[2]).atan2(f[0].hypot(f[1])) + self.pitch;
            // R = Rz(yaw)·Ry(pitch): the head has no roll.
            let (sy, cy) = yaw.sin_cos();
            let (sp, cp) = pitch.sin_cos();
            x[r].copy_from_slice(&[cp * cy, cp * sy, -sp, -sy, cy, 0.0]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn head(yaw: f32, pitch: f32) -> [f32; ACTION_DIM] {
        let mut x = [0f32; ACTION_DIM];
        Offset { yaw, pitch, ..Default::default() }.apply(&mut x);
        x
    }

    #[test]
    fn an_offset_moves_positions_and_turns_the_head_without_roll() {
        let mut x = head(0.5, 0.7);
        assert!((x[4].atan2(x[3]) - 0.5).abs() < 1e-6);
        assert!(((-x[5]).atan2(x[3].hypot(x[4])) - 0.7).abs() < 1e-6);
        let o =
            Offset { yaw: -0.1, pitch: 0.05, left: [0.01, 0.0, 0.0], right: [0.0, 0.0, -0.02], ..Default::default() };
        o.apply(&mut x);
        assert!((x[4].atan2(x[3]) - 0.4).abs() < 1e-6);
        assert!(((-x[5]).atan2(x[3].hypot(x[4])) - 0.75).abs() < 1e-6);
        // The columns stay orthonormal.
        let dot = x[3] * x[6] + x[4] * x[7] + x[5] * x[8];
        let n0 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
        assert!(dot.abs() < 1e-6 && (n0 - 1.0).abs() < 1e-6);
        assert_eq!((x[9], x[20]), (0.01, -0.02));
    }

    #[test]
    fn draws_stay_within_the_bounds_and_zero_draws_nothing() {
        let n = StateNoise { position: 0.03, angle: 0.08 };
        let mut rng = SplitMix64::new(1);
        for _ in 0..200 {
            let o = n.draw(&mut rng);
            assert!(o.left.iter().chain(&o.right).chain(&o.viewpoint).all(|v| v.abs() <= 0.03));
            assert!(o.yaw.abs() <= 0.08 && o.pitch.abs() <= 0.08);
        }
        assert_eq!(StateNoise::default().draw(&mut rng), Offset::default());
    }

    #[test]
    fn the_flag_parses_two_bounds_or_zero() {
        assert_eq!("0.03,0.08".parse::<StateNoise>(), Ok(StateNoise { position: 0.03, angle: 0.08 }));
        assert!("0".parse::<StateNoise>().is_ok_and(|n| n.is_off()));
        for bad in ["0.03", "-1,0.1", "a,b", "0.1,nan", ""] {
            assert!(bad.parse::<StateNoise>().is_err(), "{bad}");
        }
    }
}
