//! The four thrusters: command → thrust map with dead zone, and its inverse used by the
//! onboard controller. The first-order lag is part of the state derivative (see `dynamics`).

use crate::params::{Coefficients, VehicleParams};

/// Index of each thruster in `State::thrust` and in command arrays.
pub const PORT: usize = 0;
pub const STBD: usize = 1;
pub const VERT_PORT: usize = 2;
pub const VERT_STBD: usize = 3;

/// Steady-state thrust (N) for a command `c` (clamped to [−1, 1]): zero inside the dead zone,
/// otherwise `T_fwd·c|c|` for `c > 0` and `T_rev·c|c|` for `c < 0`.
#[must_use]
#[inline]
pub fn thrust_of_command(p: &VehicleParams, c: f64) -> f64 {
    let c = c.clamp(-1.0, 1.0);
    if c.abs() < p.dead_zone {
        0.0
    } else if c > 0.0 {
        p.thrust_fwd * c * c
    } else {
        -p.thrust_rev * c * c
    }
}

/// The command (in [−1, 1]) whose steady-state thrust is `f`, saturating at the limits.
/// Forces that fall inside the dead zone map to commands inside it (no thrust).
#[must_use]
#[inline]
pub fn command_for_thrust(c: &Coefficients, f: f64) -> f64 {
    if f >= 0.0 {
        (f * c.inv_thrust_fwd).sqrt().min(1.0)
    } else {
        -(-f * c.inv_thrust_rev).sqrt().min(1.0)
    }
}

/// The steady-state thrust a thruster gives when the controller asks it for force `f`: `f`
/// saturated to `[−T_rev, T_fwd]`, and 0 when the command `command_for_thrust(f)` would fall in
/// the dead zone. Equal to `thrust_of_command(command_for_thrust(f))` without the square root
/// and the square.
#[must_use]
#[inline]
pub fn thrust_for_force(p: &VehicleParams, f: f64) -> f64 {
    let dz2 = p.dead_zone * p.dead_zone;
    if f >= 0.0 {
        if f < p.thrust_fwd * dz2 {
            0.0
        } else {
            f.min(p.thrust_fwd)
        }
    } else if -f < p.thrust_rev * dz2 {
        0.0
    } else {
        f.max(-p.thrust_rev)
    }
}

/// Where a command lies relative to the dead zone: the branch of the thrust map in force.
/// Model Exchange holds each thruster's band as a discrete mode between events (see `exchange`),
/// so that the right-hand side a solver sees is smooth between them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Band {
    /// `c ≤ −dead_zone`: reverse thrust.
    Reverse,
    /// `|c| < dead_zone`: no thrust.
    #[default]
    Inside,
    /// `c ≥ dead_zone`: forward thrust.
    Forward,
}

impl Band {
    /// The band `thrust_for_force` puts the force `f` in (the same comparisons).
    #[must_use]
    #[inline]
    pub fn of_force(p: &VehicleParams, f: f64) -> Band {
        let dz2 = p.dead_zone * p.dead_zone;
        if f >= 0.0 {
            if f < p.thrust_fwd * dz2 {
                Band::Inside
            } else {
                Band::Forward
            }
        } else if -f < p.thrust_rev * dz2 {
            Band::Inside
        } else {
            Band::Reverse
        }
    }

    /// Margin (N) of the force `f` to the edges of this band, positive inside it: the
    /// command crossing ±dead_zone is the force crossing `T_fwd·dz²` or `−T_rev·dz²`. Zero or
    /// negative means that `f` belongs to another band (`Band::of_force` decides on the
    /// boundary). Continuous in `f`.
    #[must_use]
    #[inline]
    pub fn margin(self, p: &VehicleParams, f: f64) -> f64 {
        let dz2 = p.dead_zone * p.dead_zone;
        let (up, down) = (p.thrust_fwd * dz2, -p.thrust_rev * dz2);
        match self {
            Band::Reverse => down - f,
            Band::Inside => (up - f).min(f - down),
            Band::Forward => f - up,
        }
    }

    /// The steady thrust for the force `f` on this band's branch of the map, continued beyond
    /// the band's edges (smooth in `f` apart from the saturation). With
    /// `band = Band::of_force(p, f)` it equals `thrust_for_force(p, f)`.
    #[must_use]
    #[inline]
    pub fn thrust(self, p: &VehicleParams, f: f64) -> f64 {
        match self {
            Band::Reverse => f.max(-p.thrust_rev),
            Band::Inside => 0.0,
            Band::Forward => f.min(p.thrust_fwd),
        }
    }
}

/// The largest thrust a thruster can give in each direction: `[−T_rev, T_fwd]`.
#[must_use]
#[inline]
pub fn saturate(p: &VehicleParams, f: f64) -> f64 {
    // `f.clamp(-p.thrust_rev, p.thrust_fwd)` without its check that the bounds are ordered
    // (validated parameters are), the same comparisons otherwise.
    let f = if f < -p.thrust_rev { -p.thrust_rev } else { f };
    if f > p.thrust_fwd {
        p.thrust_fwd
    } else {
        f
    }
}

/// [`thrust_for_force`] of `f` from `saturated = saturate(&c.p, f)`: the same number for
/// every finite `f` (a NaN gives NaN instead of `−T_rev`), without the branches: outside the
/// dead zone the thrust is the saturated force. The Co-Simulation stepper's thrust map.
#[must_use]
#[inline(always)]
pub fn thrust_of_saturated(c: &Coefficients, f: f64, saturated: f64) -> f64 {
    if (f < c.dead_zone_fwd) & (-f < c.dead_zone_rev) {
        0.0
    } else {
        saturated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thrust_map_dead_zone_and_inverse() {
        let p = VehicleParams::default();
        let c = Coefficients::new(&p);
        // (command, thrust)
        let cases = [
            (0.0, 0.0),
            (0.049, 0.0),
            (-0.049, 0.0),
            (0.5, 1.5),
            (-0.5, -1.0),
            (1.0, 6.0),
            (-1.0, -4.0),
            (2.0, 6.0),
        ];
        for (cmd, want) in cases {
            assert!(
                (thrust_of_command(&p, cmd) - want).abs() < 1e-12,
                "command {cmd}"
            );
        }
        for k in -200..=200 {
            let f = f64::from(k) * 0.04; // −8 N … 8 N, beyond both limits
            let via_command = thrust_of_command(&p, command_for_thrust(&c, f));
            assert!(
                (thrust_for_force(&p, f) - via_command).abs() < 1e-12,
                "force {f}"
            );
            let band = Band::of_force(&p, f);
            assert_eq!(
                band.thrust(&p, f).to_bits(),
                thrust_for_force(&p, f).to_bits(),
                "force {f}"
            );
            // the force is in its own band and in no other one (the boundary belongs to the
            // outer bands, as `|c| < dead_zone` is the dead zone)
            for other in [Band::Reverse, Band::Inside, Band::Forward] {
                let m = other.margin(&p, f);
                if other == band {
                    assert!(m > 0.0 || (m == 0.0 && band != Band::Inside), "force {f}");
                } else {
                    assert!(m <= 0.0, "force {f} in {other:?}: margin {m}");
                }
            }
        }
        // the edges: T_fwd·dz² = 0.015 N, −T_rev·dz² = −0.01 N
        let dz2 = p.dead_zone * p.dead_zone;
        let (up, down) = (p.thrust_fwd * dz2, -p.thrust_rev * dz2);
        assert!((up - 0.015).abs() < 1e-15 && (down + 0.01).abs() < 1e-15);
        assert_eq!(Band::of_force(&p, up), Band::Forward);
        assert_eq!(Band::of_force(&p, 0.0149), Band::Inside);
        assert_eq!(Band::of_force(&p, down), Band::Reverse);
        assert_eq!(Band::of_force(&p, -0.0099), Band::Inside);
        assert!((Band::Inside.margin(&p, 0.0) - 0.01).abs() < 1e-15);
        assert!((Band::Forward.margin(&p, 0.02) - 0.005).abs() < 1e-15);
    }
}
