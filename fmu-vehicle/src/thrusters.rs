//! The four thrusters: command → thrust map with dead zone, and its inverse used by the
//! onboard controller. The first-order lag is part of the state derivative (see `dynamics`).

use crate::params::VehicleParams;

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
pub fn command_for_thrust(p: &VehicleParams, f: f64) -> f64 {
    if f >= 0.0 {
        (f / p.thrust_fwd).sqrt().min(1.0)
    } else {
        -(-f / p.thrust_rev).sqrt().min(1.0)
    }
}

/// The largest thrust a thruster can give in each direction: `[−T_rev, T_fwd]`.
#[must_use]
#[inline]
pub fn saturate(p: &VehicleParams, f: f64) -> f64 {
    f.clamp(-p.thrust_rev, p.thrust_fwd)
}
