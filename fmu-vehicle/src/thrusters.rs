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

/// The largest thrust a thruster can give in each direction: `[−T_rev, T_fwd]`.
#[must_use]
#[inline]
pub fn saturate(p: &VehicleParams, f: f64) -> f64 {
    f.clamp(-p.thrust_rev, p.thrust_fwd)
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
        }
    }
}
