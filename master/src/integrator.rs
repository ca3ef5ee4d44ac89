//! ODE integration for Model Exchange FMUs: explicit Euler and classical RK4 at a fixed step,
//! Dormand–Prince 5(4) with error control and its fourth-order dense output, and the root
//! finder that locates state events on a step's interpolant.
//!
//! Pure numerics: no FMI types and no `unsafe`. The right-hand side is a [`Rhs`] (in the master:
//! `fmi2SetTime`, `fmi2SetContinuousStates`, `fmi2GetDerivatives`), which may fail; its error is
//! handed back unchanged. A [`Solver`] makes one accepted step at a time, up to a given end
//! time, so that the caller can look for events after every step and restart after one.
//!
//! Dormand–Prince as in Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*,
//! §II.4–II.6 (the `DOPRI5` code): error norm `sqrt(mean((err_i / sk_i)²))` with
//! `sk_i = atol_i + rtol·max(|x0_i|, |x1_i|)`, the step controller with β = 0.04 (safety 0.9,
//! growth at most 10×, shrink at most 5× per step), the initial-step heuristic of §II.4 and
//! the dense output of `CONTD5`.

// The kernels index several arrays (stages, states, tolerances) with one state index.
#![allow(clippy::needless_range_loop)]

use state_codec::Short;
use std::fmt;

/// The integration method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Explicit Euler at a fixed step (order 1; cubic Hermite interpolant).
    Euler,
    /// Classical Runge–Kutta at a fixed step (order 4; cubic Hermite interpolant).
    Rk4,
    /// Dormand–Prince 5(4), adaptive (order 5, error control by rtol/atol; dense output of
    /// order 4).
    #[default]
    Dopri5,
}

impl Method {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "euler",
            Self::Rk4 => "rk4",
            Self::Dopri5 => "dopri5",
        }
    }

    #[must_use]
    pub fn is_adaptive(self) -> bool {
        self == Self::Dopri5
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a Model Exchange FMU is integrated.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SolverConfig {
    pub method: Method,
    /// Relative tolerance (dopri5).
    pub rtol: f64,
    /// Absolute tolerance (dopri5); `None`: `rtol` × each state's nominal value (as fmpy hands
    /// CVode).
    pub atol: Option<f64>,
    /// Step size of the fixed-step methods (s).
    pub step: f64,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            method: Method::Dopri5,
            rtol: 1e-6,
            atol: None,
            step: 1e-3,
        }
    }
}

/// A number of a [`SolverConfig`] out of its range (named by its command-line option).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SolverError {
    #[error("--rtol {} must be a number between 0 and 1 (exclusive)", Short(*.0))]
    Rtol(f64),
    #[error("--atol {} must be a positive number", Short(*.0))]
    Atol(f64),
    #[error("--solver-step {} must be positive", Short(*.0))]
    Step(f64),
}

impl SolverConfig {
    /// Checks the numbers (positive, finite, rtol below 1).
    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(SolverError::Rtol(self.rtol));
        }
        if let Some(a) = self.atol {
            if !(a.is_finite() && a > 0.0) {
                return Err(SolverError::Atol(a));
            }
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(SolverError::Step(self.step));
        }
        Ok(())
    }

    /// One line for the summary: `dopri5 rtol 1e-6 atol rtol·nominal` or `rk4 step 0.001 s`.
    #[must_use]
    pub fn describe(&self) -> String {
        if self.method.is_adaptive() {
            let atol = self
                .atol
                .map_or_else(|| "rtol·nominal".to_owned(), |a| format!("{a:e}"));
            format!("{} rtol {:e} atol {atol}", self.method, self.rtol)
        } else {
            format!("{} step {} s", self.method, self.step)
        }
    }
}

/// The right-hand side `ẋ = f(t, x)`.
pub trait Rhs {
    type Error;
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;
}

/// Why a step failed.
#[derive(Debug)]
pub enum StepError<E> {
    /// The right-hand side failed.
    Rhs(E),
    /// The error control asked for a step below the time's resolution at this time.
    StepTooSmall { t: f64, h: f64 },
    /// A state or derivative is NaN or infinite.
    NotFinite { t: f64 },
}

impl<E: fmt::Display> fmt::Display for StepError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Rhs(e) => e.fmt(f),
            Self::StepTooSmall { t, h } => write!(
                f,
                "the error control needs a step of {h:e} s at t = {t}, below the time's resolution"
            ),
            Self::NotFinite { t } => write!(f, "a state or derivative is not finite at t = {t}"),
        }
    }
}

// Dormand–Prince 5(4) coefficients.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339_200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12_715_105_075.0 / 11_282_082_432.0;
const D3: f64 = 87_487_479_700.0 / 32_700_410_799.0;
const D4: f64 = -10_690_763_975.0 / 1_880_347_072.0;
const D5: f64 = 701_980_252_875.0 / 199_316_789_632.0;
const D6: f64 = -1_453_857_185.0 / 822_651_844.0;
const D7: f64 = 69_997_945.0 / 29_380_423.0;

const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
/// Largest growth and shrink factors of one step.
const GROW: f64 = 10.0;
const SHRINK: f64 = 5.0;

/// One integrator: the method, its tolerances and scratch space, the last accepted step (for
/// interpolation) and the step size the error control proposes next.
pub struct Solver {
    config: SolverConfig,
    n: usize,
    atol: Vec<f64>,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    x1: Vec<f64>,
    /// Dense output of the last step: `rcont[0..5]` (dopri5), or x0 and x1 (fixed step).
    rcont: [Vec<f64>; 5],
    t0: f64,
    h: f64,
    h_next: Option<f64>,
    facold: f64,
    /// Accepted and rejected steps, right-hand side evaluations.
    pub stats: Stats,
}

/// Counters of a [`Solver`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
}

impl Solver {
    /// A solver for `n` states; `nominals` scale the default absolute tolerance.
    #[must_use]
    pub fn new(config: SolverConfig, n: usize, nominals: &[f64]) -> Self {
        let z = || vec![0.0; n];
        let mut s = Self {
            config,
            n,
            atol: z(),
            k: std::array::from_fn(|_| z()),
            tmp: z(),
            x1: z(),
            rcont: std::array::from_fn(|_| z()),
            t0: 0.0,
            h: 0.0,
            h_next: None,
            facold: 1e-4,
            stats: Stats::default(),
        };
        s.set_nominals(nominals);
        s
    }

    #[must_use]
    pub fn config(&self) -> &SolverConfig {
        &self.config
    }

    /// New nominal values of the states (the absolute tolerance follows when it is not given).
    pub fn set_nominals(&mut self, nominals: &[f64]) {
        for (i, a) in self.atol.iter_mut().enumerate() {
            let nominal = nominals
                .get(i)
                .copied()
                .filter(|v| v.is_finite() && *v != 0.0)
                .map_or(1.0, f64::abs);
            *a = self.config.atol.unwrap_or(self.config.rtol * nominal);
        }
    }

    /// Forgets the proposed step size (after a discontinuity the dopri5 estimate starts anew).
    pub fn restart(&mut self) {
        self.h_next = None;
        self.facold = 1e-4;
    }

    /// The state at the end of the last accepted step.
    #[must_use]
    pub fn x_end(&self) -> &[f64] {
        &self.x1
    }

    /// Start and end of the last accepted step.
    #[must_use]
    pub fn last_step(&self) -> (f64, f64) {
        (self.t0, self.t0 + self.h)
    }

    /// The interpolant of the last accepted step at `t` (within it): the dense output of
    /// dopri5; for the fixed-step methods the cubic Hermite interpolant of the states and
    /// derivatives at the step's ends (the derivative at the end is the next step's first
    /// stage, so it costs nothing).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let theta = if self.h == 0.0 {
            1.0
        } else {
            ((t - self.t0) / self.h).clamp(0.0, 1.0)
        };
        if theta == 1.0 {
            out.copy_from_slice(&self.x1);
            return;
        }
        let th1 = 1.0 - theta;
        let r = &self.rcont;
        if self.config.method.is_adaptive() {
            for i in 0..self.n {
                out[i] = r[0][i]
                    + theta * (r[1][i] + th1 * (r[2][i] + theta * (r[3][i] + th1 * r[4][i])));
            }
        } else {
            // Hermite basis on [0, 1]
            let h00 = (1.0 + 2.0 * theta) * th1 * th1;
            let h10 = theta * th1 * th1;
            let h01 = theta * theta * (3.0 - 2.0 * theta);
            let h11 = -theta * theta * th1;
            let h = self.h;
            for i in 0..self.n {
                out[i] =
                    h00 * r[0][i] + h10 * h * r[1][i] + h01 * self.x1[i] + h11 * h * self.k[6][i];
            }
        }
    }

    /// One accepted step from `(t, x)`, where `f0 = f(t, x)`, ending at or before `t_end`
    /// (exactly `t_end` when it ends there). Returns the new time; the new state is
    /// [`Solver::x_end`]. Rejected dopri5 attempts are retried with a smaller step.
    pub fn step<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f0: &[f64],
        t_end: f64,
    ) -> Result<f64, StepError<R::Error>> {
        debug_assert!(t_end > t);
        let remaining = t_end - t;
        match self.config.method {
            Method::Euler | Method::Rk4 => {
                let hs = self.config.step;
                // a last piece shorter than a millionth of the step is merged into this one
                let (h, t1) = if remaining <= hs * (1.0 + 1e-6) {
                    (remaining, t_end)
                } else {
                    (hs, t + hs)
                };
                self.fixed_step(rhs, t, x, f0, h)?;
                self.t0 = t;
                self.h = t1 - t;
                self.stats.accepted += 1;
                Ok(t1)
            }
            Method::Dopri5 => self.dopri5(rhs, t, x, f0, t_end),
        }
    }

    fn eval<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        stage: usize,
    ) -> Result<(), StepError<R::Error>> {
        self.stats.evaluations += 1;
        let (tmp, k) = (&self.tmp, &mut self.k[stage]);
        rhs.derivatives(t, tmp, k).map_err(StepError::Rhs)
    }

    fn fixed_step<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f0: &[f64],
        h: f64,
    ) -> Result<(), StepError<R::Error>> {
        let n = self.n;
        self.rcont[0].copy_from_slice(x);
        self.rcont[1].copy_from_slice(f0);
        if self.config.method == Method::Euler {
            for i in 0..n {
                self.x1[i] = x[i] + h * f0[i];
            }
        } else {
            for i in 0..n {
                self.tmp[i] = x[i] + 0.5 * h * f0[i];
            }
            self.eval(rhs, t + 0.5 * h, 1)?;
            for i in 0..n {
                self.tmp[i] = x[i] + 0.5 * h * self.k[1][i];
            }
            self.eval(rhs, t + 0.5 * h, 2)?;
            for i in 0..n {
                self.tmp[i] = x[i] + h * self.k[2][i];
            }
            self.eval(rhs, t + h, 3)?;
            for i in 0..n {
                self.x1[i] = x[i]
                    + h / 6.0 * (f0[i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
            }
        }
        if self.x1.iter().any(|v| !v.is_finite()) {
            return Err(StepError::NotFinite { t: t + h });
        }
        // the derivative at the end: the Hermite interpolant's, and the next step's first stage
        self.tmp.copy_from_slice(&self.x1);
        self.eval(rhs, t + h, 6)?;
        Ok(())
    }

    /// The weighted RMS norm of `v` with weights `atol + rtol·|x|`.
    fn norm(&self, v: &[f64], x: &[f64]) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let s: f64 = v
            .iter()
            .zip(x)
            .zip(&self.atol)
            .map(|((v, x), a)| (v / (a + self.config.rtol * x.abs())).powi(2))
            .sum();
        (s / self.n as f64).sqrt()
    }

    /// Hairer's initial step (§II.4): about 1 % of the solution's scale over its derivative,
    /// corrected by an estimate of the second derivative from one Euler step.
    fn initial_step<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f0: &[f64],
        hmax: f64,
    ) -> Result<f64, StepError<R::Error>> {
        let dnf = self.norm(f0, x);
        let dny = self.norm(x, x);
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * dny / dnf
        };
        h = h.min(hmax);
        for i in 0..self.n {
            self.tmp[i] = x[i] + h * f0[i];
        }
        self.eval(rhs, t + h, 1)?;
        let diff: Vec<f64> = self.k[1].iter().zip(f0).map(|(a, b)| a - b).collect();
        let der2 = self.norm(&diff, x) / h;
        let der12 = der2.max(dnf);
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        Ok((100.0 * h).min(h1).min(hmax))
    }

    fn dopri5<R: Rhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f0: &[f64],
        t_end: f64,
    ) -> Result<f64, StepError<R::Error>> {
        let n = self.n;
        let remaining = t_end - t;
        if n == 0 {
            self.t0 = t;
            self.h = remaining;
            self.stats.accepted += 1;
            return Ok(t_end);
        }
        let mut h = match self.h_next {
            Some(h) => h,
            None => self.initial_step(rhs, t, x, f0, remaining)?,
        };
        let expo1 = 0.2 - BETA * 0.75;
        loop {
            let h_min = 16.0 * f64::EPSILON * t.abs().max(remaining).max(1e-300);
            if h.is_nan() || h < h_min {
                return Err(StepError::StepTooSmall { t, h });
            }
            // land exactly on t_end when the step reaches it or stops just short of it
            let wanted = h;
            let last = h >= remaining * (1.0 - 1e-9);
            if last {
                h = remaining;
            }
            let t1 = if last { t_end } else { t + h };
            self.k[0].copy_from_slice(f0);
            let stages: [(f64, &[f64]); 5] = [
                (C2, &[A21]),
                (C3, &[A31, A32]),
                (C4, &[A41, A42, A43]),
                (C5, &[A51, A52, A53, A54]),
                (1.0, &[A61, A62, A63, A64, A65]),
            ];
            for (s, (c, a)) in stages.iter().enumerate() {
                for i in 0..n {
                    let mut acc = 0.0;
                    for (j, aj) in a.iter().enumerate() {
                        acc += aj * self.k[j][i];
                    }
                    self.tmp[i] = x[i] + h * acc;
                }
                let ts = if s == 4 { t1 } else { t + c * h };
                self.eval(rhs, ts, s + 1)?;
            }
            for i in 0..n {
                self.x1[i] = x[i]
                    + h * (A71 * self.k[0][i]
                        + A73 * self.k[2][i]
                        + A74 * self.k[3][i]
                        + A75 * self.k[4][i]
                        + A76 * self.k[5][i]);
            }
            self.tmp.copy_from_slice(&self.x1);
            self.eval(rhs, t1, 6)?;
            let mut err = 0.0;
            for i in 0..n {
                let e = h
                    * (E1 * self.k[0][i]
                        + E3 * self.k[2][i]
                        + E4 * self.k[3][i]
                        + E5 * self.k[4][i]
                        + E6 * self.k[5][i]
                        + E7 * self.k[6][i]);
                let sk = self.atol[i] + self.config.rtol * x[i].abs().max(self.x1[i].abs());
                err += (e / sk).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if !err.is_finite() {
                if self.x1.iter().chain(&self.k[6]).any(|v| !v.is_finite()) && h <= h_min * 2.0 {
                    return Err(StepError::NotFinite { t: t1 });
                }
                h /= SHRINK;
                self.stats.rejected += 1;
                continue;
            }
            let fac11 = err.powf(expo1);
            if err <= 1.0 {
                let fac = (fac11 / self.facold.powf(BETA) / SAFETY).clamp(1.0 / GROW, SHRINK);
                let mut h_new = h / fac;
                if last {
                    // a step cut to land on t_end says little about the next one
                    h_new = h_new.max(wanted);
                }
                self.facold = err.max(1e-4);
                self.h_next = Some(h_new);
                for i in 0..n {
                    let ydiff = self.x1[i] - x[i];
                    let bspl = h * self.k[0][i] - ydiff;
                    self.rcont[0][i] = x[i];
                    self.rcont[1][i] = ydiff;
                    self.rcont[2][i] = bspl;
                    self.rcont[3][i] = ydiff - h * self.k[6][i] - bspl;
                    self.rcont[4][i] = h
                        * (D1 * self.k[0][i]
                            + D3 * self.k[2][i]
                            + D4 * self.k[3][i]
                            + D5 * self.k[4][i]
                            + D6 * self.k[5][i]
                            + D7 * self.k[6][i]);
                }
                self.t0 = t;
                self.h = t1 - t;
                self.stats.accepted += 1;
                return Ok(t1);
            }
            self.stats.rejected += 1;
            h /= (fac11 / SAFETY).min(SHRINK);
        }
    }

    /// The derivative at the end of the last step (dopri5's first same as last; evaluated
    /// for the Hermite interpolant of the fixed-step methods): the next step's first stage
    /// when nothing happened at the step's end.
    #[must_use]
    pub fn f_end(&self) -> &[f64] {
        &self.k[6]
    }
}

/// Which side of zero an indicator is on: 1 above, −1 below, 0 at zero. A crossing is a change
/// from the sign of the indicator's last non-zero value (reaching 0 counts); an indicator that
/// an event left at exactly 0 has no side until it leaves 0, so it does not fire again there.
#[must_use]
pub fn side(z: f64) -> i8 {
    if z > 0.0 {
        1
    } else if z < 0.0 {
        -1
    } else {
        0
    }
}

/// Whether an indicator on side `s` (of its last non-zero value) has crossed at value `z`.
#[must_use]
pub fn crossed(s: i8, z: f64) -> bool {
    s != 0 && side(z) != s
}

/// Locates the first crossing in `(a, b]` of indicators whose sides at `a` are `sides` and
/// whose values at `b` are `zb` (at least one [`crossed`]). `eval(t, z)` computes the
/// indicators at `t` on the step's interpolant. Illinois-modified regula falsi on the earliest
/// secant estimate, until the bracket is at most `tol` wide. Returns the time just after the
/// crossing (the bracket's right end: there the indicator has changed sign) and the indicators
/// there.
pub fn locate_crossing<E>(
    sides: &[i8],
    a: f64,
    za: &[f64],
    b: f64,
    zb: &[f64],
    tol: f64,
    mut eval: impl FnMut(f64, &mut [f64]) -> Result<(), E>,
) -> Result<(f64, Vec<f64>), E> {
    let (mut a, mut b) = (a, b);
    let mut za = za.to_vec();
    let mut zb = zb.to_vec();
    let mut zs = vec![0.0; zb.len()];
    let mut sides_a = sides.to_vec();
    // Illinois: weights on the ends' values, halved on an end that is kept twice in a row
    let (mut wa, mut wb) = (1.0, 1.0);
    let mut last_moved = 0i8;
    let mut iterations = 0;
    while b - a > tol {
        iterations += 1;
        let mut s = f64::INFINITY;
        for i in 0..zb.len() {
            if crossed(sides_a[i], zb[i]) {
                let (fa, fb) = (wa * za[i], wb * zb[i]);
                let cand = if fa != fb && fa.is_finite() && fb.is_finite() {
                    b - (b - a) * fb / (fb - fa)
                } else {
                    0.5 * (a + b)
                };
                s = s.min(cand);
            }
        }
        // keep the estimate inside the bracket by half a tolerance; bisect every 8th iteration
        // and whenever the estimate is unusable
        if !s.is_finite() || iterations % 8 == 0 {
            s = 0.5 * (a + b);
        }
        let margin = 0.5 * tol;
        s = s.clamp(a + margin, b - margin);
        if !(s > a && s < b) {
            break;
        }
        eval(s, &mut zs)?;
        let hit = (0..zs.len()).any(|i| crossed(sides_a[i], zs[i]));
        if hit {
            b = s;
            zb.copy_from_slice(&zs);
            if last_moved == 1 {
                wa *= 0.5;
            } else {
                wa = 1.0;
            }
            wb = 1.0;
            last_moved = 1;
        } else {
            a = s;
            for i in 0..zs.len() {
                if sides_a[i] == 0 {
                    sides_a[i] = side(zs[i]);
                }
            }
            za.copy_from_slice(&zs);
            if last_moved == -1 {
                wb *= 0.5;
            } else {
                wb = 1.0;
            }
            wa = 1.0;
            last_moved = -1;
        }
        if iterations > 400 {
            break;
        }
    }
    Ok((b, zb))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = λ·y, one state per entry of `lambda`.
    struct Linear {
        lambda: Vec<f64>,
        calls: u64,
    }

    impl Rhs for Linear {
        type Error = std::convert::Infallible;
        fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error> {
            self.calls += 1;
            for i in 0..x.len() {
                dx[i] = self.lambda[i] * x[i];
            }
            Ok(())
        }
    }

    /// Integrates y' = −y from 0 to `t_end`, y(0) = 1; returns y(t_end) and the solver.
    fn integrate(config: SolverConfig, t_end: f64) -> (f64, Solver) {
        let mut rhs = Linear {
            lambda: vec![-1.0],
            calls: 0,
        };
        let mut s = Solver::new(config, 1, &[1.0]);
        let (mut t, mut x, mut f) = (0.0, vec![1.0], vec![-1.0]);
        while t < t_end {
            t = s.step(&mut rhs, t, &x, &f, t_end).unwrap();
            x.copy_from_slice(s.x_end());
            rhs.derivatives(t, &x, &mut f).unwrap();
        }
        assert_eq!(t, t_end, "the last step lands on the end time exactly");
        (x[0], s)
    }

    fn fixed(method: Method, step: f64) -> SolverConfig {
        SolverConfig {
            method,
            step,
            ..SolverConfig::default()
        }
    }

    /// log2 of the error ratio when the step is halved: the observed order.
    fn observed_order(method: Method) -> f64 {
        let exact = (-1.0f64).exp();
        let e1 = (integrate(fixed(method, 0.02), 1.0).0 - exact).abs();
        let e2 = (integrate(fixed(method, 0.01), 1.0).0 - exact).abs();
        (e1 / e2).log2()
    }

    #[test]
    fn euler_converges_at_first_order() {
        let p = observed_order(Method::Euler);
        assert!((p - 1.0).abs() < 0.05, "Euler order {p}");
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        let p = observed_order(Method::Rk4);
        assert!((p - 4.0).abs() < 0.1, "RK4 order {p}");
        let e = (integrate(fixed(Method::Rk4, 0.01), 1.0).0 - (-1.0f64).exp()).abs();
        assert!(e < 1e-10, "RK4 at 0.01: error {e}");
    }

    #[test]
    fn a_step_that_does_not_divide_the_interval_ends_on_it() {
        let (y, s) = integrate(fixed(Method::Rk4, 0.3), 1.0);
        assert_eq!(s.stats.accepted, 4);
        assert!((y - (-1.0f64).exp()).abs() < 1e-3);
    }

    #[test]
    fn dopri5_error_follows_the_tolerance() {
        let exact = (-10.0f64).exp();
        let mut last_err = f64::INFINITY;
        let mut last_steps = 0;
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let cfg = SolverConfig {
                rtol,
                atol: Some(rtol * 1e-3),
                ..SolverConfig::default()
            };
            let (y, s) = integrate(cfg, 10.0);
            // relative global error: a small multiple of the local tolerance
            let err = ((y - exact) / exact).abs();
            assert!(err < 20.0 * rtol, "rtol {rtol}: relative error {err:e}");
            assert!(err < last_err, "tighter tolerance, smaller error");
            assert!(
                s.stats.accepted > last_steps,
                "tighter tolerance, more steps"
            );
            last_err = err;
            last_steps = s.stats.accepted;
        }
    }

    #[test]
    fn dopri5_dense_output_is_accurate_inside_the_step() {
        let cfg = SolverConfig {
            rtol: 1e-9,
            atol: Some(1e-12),
            ..SolverConfig::default()
        };
        let mut rhs = Linear {
            lambda: vec![-1.0, 2.0],
            calls: 0,
        };
        let mut s = Solver::new(cfg, 2, &[1.0, 1.0]);
        let (mut t, mut x, mut f) = (0.0, vec![1.0, 1.0], vec![-1.0, 2.0]);
        let mut worst: f64 = 0.0;
        let mut out = [0.0; 2];
        while t < 2.0 {
            let t1 = s.step(&mut rhs, t, &x, &f, 2.0).unwrap();
            for k in 1..10 {
                let tm = t + (t1 - t) * f64::from(k) / 10.0;
                s.interpolate(tm, &mut out);
                worst = worst.max((out[0] - (-tm).exp()).abs() / (-tm).exp());
                worst = worst.max((out[1] - (2.0 * tm).exp()).abs() / (2.0 * tm).exp());
            }
            t = t1;
            x.copy_from_slice(s.x_end());
            rhs.derivatives(t, &x, &mut f).unwrap();
        }
        assert!(worst < 1e-7, "dense output relative error {worst:e}");
    }

    #[test]
    fn dopri5_reuses_its_step_size_across_calls() {
        // stopping every 0.1 s must not restart the step-size estimate each time
        let cfg = SolverConfig {
            rtol: 1e-6,
            ..SolverConfig::default()
        };
        let mut rhs = Linear {
            lambda: vec![-1.0],
            calls: 0,
        };
        let mut s = Solver::new(cfg, 1, &[1.0]);
        let (mut t, mut x, mut f) = (0.0, vec![1.0], vec![-1.0]);
        for k in 1..=100 {
            let end = f64::from(k) * 0.1;
            while t < end {
                t = s.step(&mut rhs, t, &x, &f, end).unwrap();
                x.copy_from_slice(s.x_end());
                f.copy_from_slice(s.f_end());
            }
        }
        assert!((x[0] - (-10.0f64).exp()).abs() < 1e-7);
        assert_eq!(s.stats.rejected, 0);
        assert!(s.stats.accepted <= 120, "{} steps", s.stats.accepted);
    }

    #[test]
    fn step_too_small_is_an_error_not_a_hang() {
        struct Blowup;
        impl Rhs for Blowup {
            type Error = std::convert::Infallible;
            fn derivatives(
                &mut self,
                t: f64,
                x: &[f64],
                dx: &mut [f64],
            ) -> Result<(), Self::Error> {
                // ẋ = 1/(1 − t)² ... singular at t = 1
                dx[0] = x[0] * x[0] + 1.0 / (1.0 - t).powi(2);
                Ok(())
            }
        }
        let mut s = Solver::new(SolverConfig::default(), 1, &[1.0]);
        let (mut t, mut x, mut f) = (0.0, vec![0.0], vec![1.0]);
        let r = loop {
            match s.step(&mut Blowup, t, &x, &f, 2.0) {
                Ok(t1) => {
                    t = t1;
                    x.copy_from_slice(s.x_end());
                    Blowup.derivatives(t, &x, &mut f).unwrap();
                }
                Err(e) => break e,
            }
        };
        assert!(
            matches!(
                r,
                StepError::StepTooSmall { .. } | StepError::NotFinite { .. }
            ),
            "{}",
            r
        );
        assert!(t < 1.0);
    }

    #[test]
    fn crossings_are_located_to_the_tolerance() {
        // cos(t) − 0.5 on [0, 2]: the root is π/3; a second indicator that never crosses
        let f = |t: f64, z: &mut [f64]| -> Result<(), ()> {
            z[0] = t.cos() - 0.5;
            z[1] = 1.0 + t;
            Ok(())
        };
        let (mut za, mut zb) = ([0.0; 2], [0.0; 2]);
        f(0.0, &mut za).unwrap();
        f(2.0, &mut zb).unwrap();
        let sides = [side(za[0]), side(za[1])];
        let mut calls = 0;
        let (t, z) = locate_crossing(&sides, 0.0, &za, 2.0, &zb, 1e-12, |t, z| {
            calls += 1;
            f(t, z)
        })
        .unwrap();
        let root = std::f64::consts::FRAC_PI_3;
        assert!(t >= root - 1e-15 && t - root <= 1e-12, "t {t}, root {root}");
        assert!(z[0] <= 0.0, "just past the crossing");
        assert!(calls < 30, "{calls} evaluations (Illinois is superlinear)");
    }

    #[test]
    fn the_earliest_of_several_crossings_is_found() {
        let f = |t: f64, z: &mut [f64]| -> Result<(), ()> {
            z[0] = 0.7 - t; // crosses at 0.7
            z[1] = (t - 0.3) * (t - 5.0); // crosses at 0.3 (from + to −)
            z[2] = -1.0; // stays below
            Ok(())
        };
        let (mut za, mut zb) = ([0.0; 3], [0.0; 3]);
        f(0.0, &mut za).unwrap();
        f(1.0, &mut zb).unwrap();
        let sides: Vec<i8> = za.iter().map(|&z| side(z)).collect();
        let (t, z) = locate_crossing(&sides, 0.0, &za, 1.0, &zb, 1e-13, f).unwrap();
        assert!((t - 0.3).abs() <= 1e-13, "t {t}");
        assert!(z[1] <= 0.0 && z[0] > 0.0);
    }

    #[test]
    fn an_indicator_left_at_zero_does_not_fire_until_it_changes_sign() {
        assert!(!crossed(0, 1.0) && !crossed(0, -1.0));
        assert!(crossed(1, 0.0) && crossed(1, -1e-300) && !crossed(1, 1e-300));
        assert!(crossed(-1, 1e-300) && crossed(-1, 0.0) && !crossed(-1, -1.0));
    }
}
