//! Classical fourth-order Runge–Kutta over [`State`], one fixed step.
//!
//! [`rk4_step`] is the definition; [`rk4_step_free`] is the Co-Simulation stepper's version of
//! it, the same arithmetic on the same numbers (bit-identical results, checked by the tests
//! below) with the drive's constant terms computed once per interval ([`PreparedDrive`]), the
//! heading's sine and cosine at the step's start handed in (one evaluation serves the contact
//! resolution of the step before and the first stage of this one), and the position rates ẋ,
//! ẏ of the four stages computed last: no other rate depends on them or on ψ, so the four
//! `sin_cos` calls come together at the end instead of between the stages.

use crate::dynamics::{derivatives, derivatives_free, position_rates, Drive, PreparedDrive, State};
use crate::params::Coefficients;

/// One RK4 step of length `h` with the drive held constant over the step.
#[must_use]
#[inline]
pub fn rk4_step(p: &Coefficients, s: &State, drive: &Drive, h: f64) -> State {
    let k1 = derivatives(p, s, drive, None);
    let k2 = derivatives(p, &s.add_scaled(0.5 * h, &k1), drive, None);
    let k3 = derivatives(p, &s.add_scaled(0.5 * h, &k2), drive, None);
    let k4 = derivatives(p, &s.add_scaled(h, &k3), drive, None);
    combine(s, &k1, &k2, &k3, &k4, h)
}

/// [`rk4_step`] for `d = PreparedDrive::new(p, drive)` and `sin_cos = s.psi.sin_cos()`,
/// bit for bit. The weighted sum `k1 + 2·k2 + 2·k3 + k4` is accumulated stage by stage (the
/// same additions in the same order).
///
/// No rate depends on ψ except ẋ and ẏ, and the ψ of stage i + 1 is `s.psi + c·r` with the
/// yaw rate r of stage i: each stage's `sin_cos` is called as soon as its ψ is known, a
/// stage ahead, so that the processor evaluates it while the stage before it runs (the
/// stages are a chain of dependent arithmetic that leaves most of its execution units idle).
#[must_use]
#[inline]
pub fn rk4_step_free(
    p: &Coefficients,
    s: &State,
    d: &PreparedDrive,
    sin_cos: (f64, f64),
    h: f64,
) -> State {
    let half = 0.5 * h;
    // Every rate but ẋ, ẏ (0 in `k`); the stages' x and y are never read. ψ̇ = r, so the
    // stage i + 1 has ψ = s.psi + c·(r of stage i).
    let sc2 = (s.psi + half * s.r).sin_cos();
    let k = derivatives_free(p, d, s);
    let mut sum = k;
    let s2 = s.add_scaled(half, &k);
    let sc3 = (s.psi + half * s2.r).sin_cos();
    let k = derivatives_free(p, d, &s2);
    sum = sum.zip(&k, |a, b| a + 2.0 * b);
    let s3 = s.add_scaled(half, &k);
    let sc4 = (s.psi + h * s3.r).sin_cos();
    let k = derivatives_free(p, d, &s3);
    sum = sum.zip(&k, |a, b| a + 2.0 * b);
    let s4 = s.add_scaled(h, &k);
    let k = derivatives_free(p, d, &s4);
    sum = sum.zip(&k, |a, b| a + b);
    let h6 = h / 6.0;
    let mut out = s.zip(&sum, |a, b| a + h6 * b);
    let (x1, y1) = position_rates(s, sin_cos);
    let (x2, y2) = position_rates(&s2, sc2);
    let (x3, y3) = position_rates(&s3, sc3);
    let (x4, y4) = position_rates(&s4, sc4);
    out.x = weigh(s.x, x1, x2, x3, x4, h);
    out.y = weigh(s.y, y1, y2, y3, y4, h);
    out
}

/// `a + h/6·(b1 + 2·b2 + 2·b3 + b4)`.
#[inline(always)]
fn weigh(a: f64, b1: f64, b2: f64, b3: f64, b4: f64, h: f64) -> f64 {
    a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
}

/// `s + h/6·(k1 + 2·k2 + 2·k3 + k4)`, component by component.
#[inline(always)]
fn combine(s: &State, k1: &State, k2: &State, k3: &State, k4: &State, h: f64) -> State {
    let (a, b1, b2, b3, b4) = (
        s.to_array(),
        k1.to_array(),
        k2.to_array(),
        k3.to_array(),
        k4.to_array(),
    );
    let mut out = [0.0; crate::dynamics::N_STATES];
    for i in 0..out.len() {
        out[i] = weigh(a[i], b1[i], b2[i], b3[i], b4[i], h);
    }
    State::from_array(&out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Setpoints;
    use crate::params::VehicleParams;
    use crate::thrusters::{saturate, thrust_for_force, thrust_of_saturated};

    /// SplitMix64: numbers for the comparisons, no dependency.
    struct Gen(u64);
    impl Gen {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        /// Uniform in [lo, hi), with exact 0 and −0 now and then.
        fn in_range(&mut self, lo: f64, hi: f64) -> f64 {
            match self.next() % 64 {
                0 => 0.0,
                1 => -0.0,
                _ => lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64,
            }
        }
    }

    fn random_state(g: &mut Gen) -> State {
        State {
            x: g.in_range(0.0, 30.0),
            y: g.in_range(0.0, 20.0),
            z: g.in_range(0.0, 8.0),
            psi: g.in_range(-300.0, 300.0),
            u: g.in_range(-0.8, 0.8),
            v: g.in_range(-0.3, 0.3),
            w: g.in_range(-0.6, 0.6),
            r: g.in_range(-1.0, 1.0),
            thrust: [(); 4].map(|()| g.in_range(-5.0, 7.0)),
            integ: [(); 3].map(|()| g.in_range(-3.0, 3.0)),
        }
    }

    fn random_drive(g: &mut Gen) -> Drive {
        if g.next() & 3 == 0 {
            Drive::Commands([(); 4].map(|()| g.in_range(-1.2, 1.2)))
        } else {
            Drive::Setpoints(Setpoints {
                u: g.in_range(-1.5, 1.5),
                w: g.in_range(-1.5, 1.5),
                r: g.in_range(-1.5, 1.5),
            })
        }
    }

    fn bits(s: &State) -> [u64; crate::dynamics::N_STATES] {
        s.to_array().map(f64::to_bits)
    }

    /// Parameter sets: nominal, no dead zone, a wide one, other thrust limits and gains.
    fn parameter_sets() -> Vec<Coefficients> {
        let nominal = VehicleParams::default();
        let variants = [
            nominal,
            VehicleParams {
                dead_zone: 0.0,
                ..nominal
            },
            VehicleParams {
                dead_zone: 0.4,
                thrust_fwd: 2.0,
                thrust_rev: 7.0,
                ..nominal
            },
            VehicleParams {
                ki_u: 0.0,
                kp_r: 9.0,
                aw_tau: 0.05,
                ..nominal
            },
        ];
        variants.iter().map(Coefficients::new).collect()
    }

    #[test]
    fn the_stepper_equals_the_definition_bit_for_bit() {
        let mut g = Gen(7);
        for c in parameter_sets() {
            for _ in 0..20_000 {
                let s = random_state(&mut g);
                let drive = random_drive(&mut g);
                let h = [0.01, 0.003, 0.1, 1e-6, 0.5][(g.next() % 5) as usize];
                let want = rk4_step(&c, &s, &drive, h);
                let got =
                    rk4_step_free(&c, &s, &PreparedDrive::new(&c, &drive), s.psi.sin_cos(), h);
                assert_eq!(
                    bits(&got),
                    bits(&want),
                    "state {s:?}, drive {drive:?}, h {h}"
                );
            }
        }
    }

    #[test]
    fn the_thrust_map_of_the_saturated_force_is_the_thrust_map() {
        for c in parameter_sets() {
            let p = &c.p;
            let dz2 = p.dead_zone * p.dead_zone;
            let (up, down) = (p.thrust_fwd * dz2, -(p.thrust_rev * dz2));
            let mut forces = vec![
                0.0,
                -0.0,
                f64::MIN_POSITIVE,
                -f64::MIN_POSITIVE,
                1e-310,
                -1e-310,
            ];
            for edge in [up, down, p.thrust_fwd, -p.thrust_rev] {
                let below = f64::from_bits(edge.to_bits().wrapping_sub(1));
                let above = f64::from_bits(edge.to_bits() + 1);
                forces.extend([edge, below, above]);
            }
            forces.extend((-4000..=4000).map(|k| f64::from(k) * 0.0025));
            for f in forces.into_iter().filter(|f| f.is_finite()) {
                assert_eq!(
                    thrust_of_saturated(&c, f, saturate(p, f)).to_bits(),
                    thrust_for_force(p, f).to_bits(),
                    "force {f:e} with {p:?}"
                );
            }
        }
    }
}
