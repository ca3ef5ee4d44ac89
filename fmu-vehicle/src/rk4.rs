//! Classical fourth-order Runge–Kutta over [`State`], one fixed step.
//!
//! [`rk4_step`] is the definition; [`rk4_step_free`] is the Co-Simulation stepper's version of
//! it: the same arithmetic on the same numbers for every rate but ẋ and ẏ, with the drive's
//! constant terms computed once per interval ([`PreparedDrive`]). The heading's sine and
//! cosine are not evaluated by libm at each stage: the stepper is handed (sin ψ, cos ψ) of the
//! step's start and rotates that pair by each stage's small heading increment
//! ([`rotate`], angle addition with the increment's Taylor series), and returns the pair of
//! the step's end for the next step. Every component but x and y is bit-identical to the
//! definition; x and y differ by rounding (a few units in the last place of ẋ·h per step,
//! checked by the tests below), which is what the golden tolerances allow.

use crate::dynamics::{
    derivatives, derivatives_free, position_rates_of, Drive, PreparedDrive, State,
};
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

/// [`rk4_step`] for `d = PreparedDrive::new(p, drive)` and `sin_cos` = (sin ψ, cos ψ) of
/// `s.psi` (to rounding): every component but x and y bit for bit, x and y to rounding.
/// Returns the new state and (sin ψ, cos ψ) of its heading, rotated from `sin_cos` by the
/// step's heading increment. The weighted sum `k1 + 2·k2 + 2·k3 + k4` is accumulated stage
/// by stage (the same additions in the same order).
///
/// No rate depends on ψ except ẋ and ẏ, and the ψ of stage i + 1 is `s.psi + c·r` with the
/// yaw rate r of stage i: its (sin, cos) is `sin_cos` rotated by `c·r`, a few multiplications
/// beside the chain of dependent arithmetic that the stages are.
#[must_use]
#[inline]
pub fn rk4_step_free(
    p: &Coefficients,
    s: &State,
    d: &PreparedDrive,
    sin_cos: (f64, f64),
    h: f64,
) -> (State, (f64, f64)) {
    let half = 0.5 * h;
    // Every rate but ẋ, ẏ (0 in `k`); the stages' x and y are never read. ψ̇ = r, so the
    // stage i + 1 has ψ = ψ₀ + δᵢ₊₁ with δᵢ₊₁ = c·(r of stage i). Its position rates are
    // those of the body velocity turned by δ in the frame of ψ₀: (a, b) below, summed with
    // the RK4 weights, and the sum turned by ψ₀ once.
    let turned = |st: &State, delta: f64| turn_body(st.u, st.v, delta);
    let k = derivatives_free(p, d, s);
    let mut sum = k;
    let (mut a, mut b) = (s.u, s.v);
    let s2 = s.add_scaled(half, &k);
    let k = derivatives_free(p, d, &s2);
    sum = sum.zip(&k, |a, b| a + 2.0 * b);
    let (a2, b2) = turned(&s2, half * s.r);
    let s3 = s.add_scaled(half, &k);
    let k = derivatives_free(p, d, &s3);
    sum = sum.zip(&k, |a, b| a + 2.0 * b);
    let (a3, b3) = turned(&s3, half * s2.r);
    let s4 = s.add_scaled(h, &k);
    let k = derivatives_free(p, d, &s4);
    sum = sum.zip(&k, |a, b| a + b);
    let (a4, b4) = turned(&s4, h * s3.r);
    a += 2.0 * a2 + 2.0 * a3 + a4;
    b += 2.0 * b2 + 2.0 * b3 + b4;
    let h6 = h / 6.0;
    let mut out = s.zip(&sum, |a, b| a + h6 * b);
    let (dx, dy) = position_rates_of(a, b, sin_cos);
    out.x = s.x + h6 * dx;
    out.y = s.y + h6 * dy;
    // The increment actually applied: `out.psi − s.psi` is exact (Sterbenz) whenever the two
    // are within a factor of two, and otherwise the rotation falls back to libm.
    let end = rotate(sin_cos, out.psi - s.psi);
    (out, end)
}

/// The body velocity (u, v) of a stage whose heading is δ beyond the step's, in the frame of
/// the step's heading.
#[must_use]
#[inline(always)]
pub fn turn_body(u: f64, v: f64, delta: f64) -> (f64, f64) {
    if delta.abs() < NEGLIGIBLE_TURN && delta != 0.0 {
        // The same numbers without the products of 1 − cos δ (see `NEGLIGIBLE_TURN`).
        return (u - v * delta, v + u * delta);
    }
    let (sd, omc) = sin_one_minus_cos(delta);
    (u - (u * omc + v * sd), v + (u * sd - v * omc))
}

/// Below this heading increment (2⁻²⁰⁰ rad), and above 0, a turn by δ is computed without the
/// terms of 1 − cos δ, bit for bit the same numbers: sin δ is δ, and a product with 1 − cos δ
/// (< 2⁻⁴⁰¹) is below half an ulp of the sum it enters whenever the other factors are normal
/// numbers (tested). It spares the series products that would fall into the subnormal range, where
/// x86 arithmetic is up to a hundred times slower: a yaw rate decaying towards 0 (a vehicle
/// pinned in a corner with both horizontal thrusters saturated has no yaw authority) made
/// whole seconds ten times slower.
pub const NEGLIGIBLE_TURN: f64 = f64::from_bits((1023 - 200) << 52);

/// Largest heading increment (rad) that [`rotate`] takes by its series; beyond it, libm.
/// For |δ| ≤ 1/32 the first omitted terms, δ⁸/8! and δ⁹/9!, are below 2.4e-17 and 8e-20.
pub const ROTATE_SERIES_MAX: f64 = 1.0 / 32.0;

/// (sin δ, 1 − cos δ): by their Taylor series for |δ| ≤ [`ROTATE_SERIES_MAX`] (an RK4 stage
/// at 0.01 s turns by at most a few thousandths of a radian), by libm otherwise. 1 − cos δ is
/// kept apart from 1 to keep its low bits.
#[must_use]
#[inline(always)]
pub fn sin_one_minus_cos(delta: f64) -> (f64, f64) {
    if delta.abs() <= ROTATE_SERIES_MAX {
        series(delta)
    } else {
        let (sd, cd) = delta.sin_cos();
        (sd, 1.0 - cd)
    }
}

/// (sin δ, 1 − cos δ) by their Taylor series, for |δ| ≤ [`ROTATE_SERIES_MAX`]:
/// δ(1 − δ²/6 + δ⁴/120 − δ⁶/5040) and δ²(1/2 − δ²/24 + δ⁴/720), in Horner form.
#[inline(always)]
fn series(delta: f64) -> (f64, f64) {
    let d2 = delta * delta;
    let sd = delta + delta * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0)));
    let omc = d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0)));
    (sd, omc)
}

/// (sin(ψ + δ), cos(ψ + δ)) from `(sin ψ, cos ψ)` by angle addition (with
/// [`sin_one_minus_cos`] of a small δ).
#[must_use]
#[inline(always)]
pub fn rotate((sin, cos): (f64, f64), delta: f64) -> (f64, f64) {
    if delta.abs() < NEGLIGIBLE_TURN && delta != 0.0 {
        (sin + cos * delta, cos - sin * delta)
    } else if delta.abs() <= ROTATE_SERIES_MAX {
        let (sd, omc) = series(delta);
        (sin + (cos * sd - sin * omc), cos - (sin * sd + cos * omc))
    } else {
        let (sd, cd) = delta.sin_cos();
        (sin * cd + cos * sd, cos * cd - sin * sd)
    }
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

    /// Every component but x and y bit for bit; x and y within a few units in the last place
    /// of the step's displacement; the returned heading pair within 4e-16 of libm's.
    #[test]
    fn the_stepper_equals_the_definition_to_rounding() {
        let mut g = Gen(7);
        let mut worst: f64 = 0.0;
        for c in parameter_sets() {
            for _ in 0..20_000 {
                let s = random_state(&mut g);
                let drive = random_drive(&mut g);
                let h = [0.01, 0.003, 0.1, 1e-6, 0.5][(g.next() % 5) as usize];
                let want = rk4_step(&c, &s, &drive, h);
                let (got, (sin, cos)) =
                    rk4_step_free(&c, &s, &PreparedDrive::new(&c, &drive), s.psi.sin_cos(), h);
                let (mut a, mut b) = (bits(&got), bits(&want));
                (a[0], a[1], b[0], b[1]) = (0, 0, 0, 0);
                assert_eq!(a, b, "state {s:?}, drive {drive:?}, h {h}");
                // The displacement's scale: the step's own, and h·(|u| + |v|) at its start
                // (the stages' velocities differ). The definition rounds each stage's ψ + δ
                // to the ulp of ψ, which turns its ẋ, ẏ by up to ulp(ψ)/2: at ψ = 300 rad
                // that is the larger error, and the definition's own.
                let moved = (want.x - s.x).abs() + (want.y - s.y).abs();
                let scale = moved + h * (s.u.abs() + s.v.abs());
                let psi_rounding = scale * s.psi.abs() * f64::EPSILON;
                for (x, y) in [(got.x, want.x), (got.y, want.y)] {
                    let ulps = (scale + x.abs()) * f64::EPSILON;
                    let err = ((x - y).abs() - psi_rounding).max(0.0) / ulps;
                    worst = worst.max((x - y).abs() / ulps);
                    assert!(
                        err <= 8.0,
                        "{x} against {y}: {err} ulps, state {s:?}, h {h}"
                    );
                }
                let (ws, wc) = got.psi.sin_cos();
                assert!(
                    (sin - ws).abs() <= 4e-16 && (cos - wc).abs() <= 4e-16,
                    "({sin}, {cos}) against ({ws}, {wc}) at ψ {}",
                    got.psi
                );
            }
        }
        assert!(worst > 0.0, "the comparison saw no rounding at all");
    }

    /// A normal number of random sign with a magnitude log-uniform in [2^lo, 2^hi), or 0.
    fn log_uniform(g: &mut Gen, lo: i32, hi: i32) -> f64 {
        if g.next().is_multiple_of(16) {
            return 0.0;
        }
        let e = (lo + (g.next() % (hi - lo) as u64) as i32 + 1023) as u64;
        f64::from_bits((g.next() & (1 << 63 | ((1 << 52) - 1))) | e << 52)
    }

    /// Below `NEGLIGIBLE_TURN` the turns skip the terms of 1 − cos δ and give the series'
    /// numbers bit for bit, for body velocities that `Vehicle` leaves (0 or at least
    /// `NEGLIGIBLE_VELOCITY`, here up to 16 m/s) and headings of every size.
    #[test]
    fn negligible_turns_are_the_series_bit_for_bit() {
        let mut g = Gen(11);
        for _ in 0..400_000 {
            let delta = log_uniform(&mut g, -1022, -200);
            assert!(delta.abs() < NEGLIGIBLE_TURN);
            let (sd, omc) = series(delta);
            let (u, v) = (log_uniform(&mut g, -480, 4), log_uniform(&mut g, -480, 4));
            let want = (u - (u * omc + v * sd), v + (u * sd - v * omc));
            let got = turn_body(u, v, delta);
            assert_eq!(
                (got.0.to_bits(), got.1.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "u {u:e}, v {v:e}, δ {delta:e}"
            );
            let psi = match g.next() % 4 {
                0 => std::f64::consts::FRAC_PI_2 * (g.next() % 8) as f64,
                1 => log_uniform(&mut g, -60, -1),
                _ => g.in_range(-50.0, 50.0),
            };
            let (sin, cos) = psi.sin_cos();
            let want = (sin + (cos * sd - sin * omc), cos - (sin * sd + cos * omc));
            let got = rotate((sin, cos), delta);
            assert_eq!(
                (got.0.to_bits(), got.1.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "ψ {psi:e}, δ {delta:e}"
            );
        }
    }

    #[test]
    fn rotation_is_sin_cos_of_the_sum() {
        let mut g = Gen(3);
        for _ in 0..200_000 {
            let psi = g.in_range(-50.0, 50.0);
            let delta = match g.next() % 3 {
                0 => g.in_range(-ROTATE_SERIES_MAX, ROTATE_SERIES_MAX),
                1 => g.in_range(-1e-3, 1e-3),
                _ => g.in_range(-4.0, 4.0),
            };
            let (s, c) = rotate(psi.sin_cos(), delta);
            // ψ + δ rounds by up to ulp(ψ)/2: that much is the reference's own error.
            let (ws, wc) = (psi + delta).sin_cos();
            let tol = 3e-16 + 0.5 * (psi + delta).abs() * f64::EPSILON;
            assert!(
                (s - ws).abs() <= tol && (c - wc).abs() <= tol,
                "ψ {psi}, δ {delta}: ({s}, {c}) against ({ws}, {wc})"
            );
        }
    }

    /// The pair carried across the sub-steps of an interval (as `Vehicle::integrate` does
    /// between its re-syncs every 256) stays on the heading: turning at 1 rad/s.
    #[test]
    fn a_carried_heading_pair_does_not_drift() {
        let c = Coefficients::new(&VehicleParams::default());
        let drive = PreparedDrive::new(
            &c,
            &Drive::Setpoints(Setpoints {
                u: 0.8,
                w: 0.0,
                r: 1.0,
            }),
        );
        let mut s = State::default();
        let mut sc = s.psi.sin_cos();
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            (s, sc) = rk4_step_free(&c, &s, &drive, sc, 0.01);
            let (ws, wc) = s.psi.sin_cos();
            worst = worst.max((sc.0 - ws).abs()).max((sc.1 - wc).abs());
        }
        assert!(s.psi > 20.0, "the vehicle turned {} rad", s.psi);
        assert!(worst < 1e-13, "drift {worst:e} over 10,000 sub-steps");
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
