//! Classical fourth-order Runge–Kutta over [`State`], one fixed step.

use crate::dynamics::{derivatives, Drive, State};
use crate::params::Coefficients;

/// One RK4 step of length `h` with the drive held constant over the step.
#[must_use]
#[inline]
pub fn rk4_step(p: &Coefficients, s: &State, drive: &Drive, h: f64) -> State {
    let k1 = derivatives(p, s, drive, None);
    let k2 = derivatives(p, &s.add_scaled(0.5 * h, &k1), drive, None);
    let k3 = derivatives(p, &s.add_scaled(0.5 * h, &k2), drive, None);
    let k4 = derivatives(p, &s.add_scaled(h, &k3), drive, None);
    let (a, b1, b2, b3, b4) = (
        s.to_array(),
        k1.to_array(),
        k2.to_array(),
        k3.to_array(),
        k4.to_array(),
    );
    let mut out = [0.0; crate::dynamics::N_STATES];
    for i in 0..out.len() {
        out[i] = a[i] + h / 6.0 * (b1[i] + 2.0 * b2[i] + 2.0 * b3[i] + b4[i]);
    }
    State::from_array(&out)
}
