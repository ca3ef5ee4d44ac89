//! The onboard low-level velocity controller (surge, heave, yaw), as on the real robot.
//!
//! Set-points are normalized to [−1, 1] and scale to `u_max`, `w_max`, `r_max`. Each axis is a
//! PI loop with feed-forward of the damping at the desired velocity (and of the buoyancy in
//! heave), allocated to the thrusters through the inverse thrust map. Anti-windup is by
//! back-calculation: while a thruster saturates, the integrator is pulled towards the value that
//! the achievable force corresponds to, with time constant `aw_tau`. Sway is not actuated.

use crate::params::Coefficients;
use crate::thrusters::{
    saturate, thrust_for_force, thrust_of_saturated, Band, PORT, STBD, VERT_PORT, VERT_STBD,
};

/// Normalized velocity set-points, each in [−1, 1] (values outside are clamped).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Setpoints {
    /// Surge: 1 = `u_max` forward.
    pub u: f64,
    /// Heave: 1 = `w_max` downwards (NED).
    pub w: f64,
    /// Yaw rate: 1 = `r_max` clockwise seen from above (towards starboard).
    pub r: f64,
}

/// What the controller decides for one state: the steady thrust its commands ask of each
/// thruster, and the integrator rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// `thrust_of_command(command_i)` (N), indexed by `thrusters::PORT` etc.; with held
    /// dead-zone bands, the thrust on each band's branch of the map.
    pub thrust_targets: [f64; 4],
    /// The force the controller wants of each thruster before the thrust map (N).
    pub wanted: [f64; 4],
    /// Time derivative of the integrators (surge, heave, yaw).
    pub integrator_rates: [f64; 3],
}

/// The parts of the controller law that depend on the set-points only: the desired velocities
/// and the damping feed-forward at them. They are constant while the set-points are, so the
/// Co-Simulation stepper computes them once per interval instead of at every evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetpointTerms {
    /// Desired surge, heave and yaw rate (m/s, m/s, rad/s).
    pub desired: [f64; 3],
    /// Feed-forward force (surge, heave: with the buoyancy) and moment (yaw).
    pub feed_forward: [f64; 3],
}

impl SetpointTerms {
    #[must_use]
    #[inline]
    pub fn new(c: &Coefficients, sp: &Setpoints) -> Self {
        let p = &c.p;
        let u_d = p.u_max * sp.u.clamp(-1.0, 1.0);
        let w_d = p.w_max * sp.w.clamp(-1.0, 1.0);
        let r_d = p.r_max * sp.r.clamp(-1.0, 1.0);
        let ff_u = -(p.x_u + p.x_uu * u_d.abs()) * u_d;
        let ff_w = -(p.z_w + p.z_ww * w_d.abs()) * w_d + p.buoyancy_margin;
        let ff_r = -(p.n_r + p.n_rr * r_d.abs()) * r_d;
        Self {
            desired: [u_d, w_d, r_d],
            feed_forward: [ff_u, ff_w, ff_r],
        }
    }
}

/// The controller law; `nu` = (u, v, w, r), `integ` = the three integrator states. `held`:
/// `None` puts each wanted force through the thrust map with its dead zone (Co-Simulation, the
/// continuous-time model); `Some(bands)` keeps each thruster on the branch of its band, a
/// discrete mode that Model Exchange changes only at events.
#[must_use]
#[inline]
pub fn control(
    c: &Coefficients,
    sp: &Setpoints,
    nu: [f64; 4],
    integ: [f64; 3],
    held: Option<&[Band; 4]>,
) -> ControlOutput {
    let terms = SetpointTerms::new(c, sp);
    law(c, &terms, nu, integ, |i, f, _| match held {
        None => thrust_for_force(&c.p, f),
        Some(bands) => bands[i].thrust(&c.p, f),
    })
}

/// [`control`] with `held = None` on set-point terms computed beforehand: the same numbers for
/// finite states, bit for bit (the Co-Simulation stepper's right-hand side; the thrust map
/// is [`thrust_of_saturated`]).
#[must_use]
#[inline(always)]
pub fn control_free(
    c: &Coefficients,
    terms: &SetpointTerms,
    nu: [f64; 4],
    integ: [f64; 3],
) -> ControlOutput {
    law(c, terms, nu, integ, |_, f, saturated| {
        thrust_of_saturated(c, f, saturated)
    })
}

/// The law itself, with the thrust map of each thruster `target(i, wanted force, saturated)`.
#[inline(always)]
fn law(
    c: &Coefficients,
    terms: &SetpointTerms,
    nu: [f64; 4],
    integ: [f64; 3],
    target: impl Fn(usize, f64, f64) -> f64,
) -> ControlOutput {
    let p = &c.p;
    let [u_d, w_d, r_d] = terms.desired;
    let [ff_u, ff_w, ff_r] = terms.feed_forward;
    let (e_u, e_w, e_r) = (u_d - nu[0], w_d - nu[2], r_d - nu[3]);

    let f_u = ff_u + p.kp_u * e_u + p.ki_u * integ[0];
    let f_w = ff_w + p.kp_w * e_w + p.ki_w * integ[1];
    let n_r = ff_r + p.kp_r * e_r + p.ki_r * integ[2];

    let half_moment = n_r * c.inv_two_arm;
    let wanted = [
        f_u / 2.0 + half_moment,
        f_u / 2.0 - half_moment,
        f_w / 2.0,
        f_w / 2.0,
    ];
    let mut thrust_targets = [0.0; 4];
    let mut achieved = [0.0; 4];
    for i in 0..4 {
        achieved[i] = saturate(p, wanted[i]);
        thrust_targets[i] = target(i, wanted[i], achieved[i]);
    }
    let f_u_sat = achieved[PORT] + achieved[STBD];
    let n_r_sat = p.thruster_arm * (achieved[PORT] - achieved[STBD]);
    let f_w_sat = achieved[VERT_PORT] + achieved[VERT_STBD];

    ControlOutput {
        thrust_targets,
        wanted,
        integrator_rates: [
            e_u + (f_u_sat - f_u) * c.aw_gain[0],
            e_w + (f_w_sat - f_w) * c.aw_gain[1],
            e_r + (n_r_sat - n_r) * c.aw_gain[2],
        ],
    }
}
