//! Communication points: `t_n = t0 + n·h`, the last step ending exactly on the stop time, and
//! fmpy's default step where nothing gives one.

pub use crate::error::ScheduleError;

/// Communication points `t_n = t0 + n·h`; the last step ends exactly at `stop` (shorter when
/// `stop − t0` is not a multiple of `h`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    pub t0: f64,
    pub h: f64,
    pub stop: f64,
    steps: u64,
}

impl Schedule {
    /// Relative tolerance under which `t0 + n·h` counts as landing on `stop`.
    const EPS: f64 = 1e-9;

    pub fn new(t0: f64, h: f64, stop: f64) -> Result<Self, ScheduleError> {
        if !(t0.is_finite() && h.is_finite() && stop.is_finite()) {
            return Err(ScheduleError::NotFinite { t0, h, stop });
        }
        if h <= 0.0 {
            return Err(ScheduleError::Step(h));
        }
        if stop - t0 <= Self::EPS * h {
            return Err(ScheduleError::StopBeforeStart { t0, stop });
        }
        let r = (stop - t0) / h;
        let mut n = r.floor();
        if r - n > 1.0 - Self::EPS {
            n += 1.0;
        }
        if n > 1e15 {
            return Err(ScheduleError::TooMany(r));
        }
        let tn = t0 + n * h;
        let steps = if n >= 1.0 && (stop - tn).abs() <= Self::EPS * h {
            n as u64
        } else {
            n as u64 + 1
        };
        Ok(Self { t0, h, stop, steps })
    }

    /// Number of steps.
    #[must_use]
    pub fn len(&self) -> u64 {
        self.steps
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.steps == 0
    }

    /// `(t_k, step size)` of step `k`: `t_k = t0 + k·h`; the size is `h`, except for the last
    /// step, which is `stop − t_k` when that differs from `h`.
    #[must_use]
    pub fn step(&self, k: u64) -> (f64, f64) {
        let t = self.t0 + k as f64 * self.h;
        if k + 1 == self.steps {
            let end = self.t0 + (k + 1) as f64 * self.h;
            if end == self.stop {
                (t, self.h)
            } else {
                (t, self.stop - t)
            }
        } else {
            (t, self.h)
        }
    }

    /// The time at the end of step `k` (`stop` exactly for the last step).
    #[must_use]
    pub fn end(&self, k: u64) -> f64 {
        if k + 1 == self.steps {
            self.stop
        } else {
            self.t0 + (k + 1) as f64 * self.h
        }
    }
}

/// fmpy's default output interval (`fmpy.util.auto_interval`): a power of ten near t/1000,
/// scaled by 1/5 … 5 so that t is divided into 500 to 1000 steps. `None` stays out: t > 0.
#[must_use]
pub fn auto_interval(t: f64) -> f64 {
    let mut h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n = t / h;
    if n >= 2500.0 {
        h *= 5.0;
    } else if n >= 2000.0 {
        h *= 4.0;
    } else if n >= 1000.0 {
        h *= 2.0;
    } else if n <= 200.0 {
        h /= 5.0;
    } else if n <= 250.0 {
        h /= 4.0;
    } else if n <= 500.0 {
        h /= 2.0;
    }
    h
}

#[cfg(test)]
mod tests {
    use super::{auto_interval, Schedule};

    #[test]
    fn auto_interval_is_fmpys() {
        // fmpy.util.auto_interval(t) for these t (fmpy 0.3.32).
        let fmpy = [
            (1.0, 0.002),
            (2.0, 0.004),
            (3.0, 0.005),
            (7.0, 0.01),
            (10.0, 0.02),
            (30.0, 0.05),
            (100.0, 0.2),
            (250.0, 0.5),
            (1000.0, 2.0),
            (3162.2776601683795, 5.0),
            (5e4, 50.0),
            (0.01, 1e-05),
            (0.37, 0.0005),
        ];
        for (t, h) in fmpy {
            let ours = auto_interval(t);
            assert!(
                (ours - h).abs() <= 1e-12 * h,
                "t = {t}: {ours} vs fmpy's {h}"
            );
        }
    }

    fn check(t0: f64, h: f64, stop: f64, steps: u64, last: f64) {
        let s = Schedule::new(t0, h, stop).unwrap();
        assert_eq!(s.len(), steps, "({t0}, {h}, {stop})");
        let (t, size) = s.step(steps - 1);
        assert_eq!(
            s.end(steps - 1),
            stop,
            "the last step ends exactly at the stop time"
        );
        assert!((size - last).abs() < 1e-12, "last step {size}, want {last}");
        assert!((t + size - stop).abs() < 1e-12);
        for k in 0..steps.saturating_sub(1) {
            assert_eq!(s.step(k), (t0 + k as f64 * h, h), "t_k = t0 + k·h exactly");
        }
    }

    #[test]
    fn step_points() {
        check(0.0, 1.0, 10.0, 10, 1.0);
        check(0.0, 1.0, 100_000.0, 100_000, 1.0);
        check(0.0, 0.1, 1.0, 10, 0.1);
        check(0.0, 0.1, 0.3, 3, 0.1);
        check(0.0, 0.3, 1.0, 4, 0.1);
        check(2.0, 0.5, 3.2, 3, 0.2);
        check(0.0, 2.0, 1.0, 1, 1.0);
        check(5.0, 0.25, 6.0, 4, 0.25);
        assert!(Schedule::new(0.0, 0.0, 1.0).is_err());
        assert!(Schedule::new(0.0, -1.0, 1.0).is_err());
        assert!(Schedule::new(1.0, 0.1, 1.0).is_err());
        assert!(Schedule::new(0.0, f64::NAN, 1.0).is_err());
    }

    #[test]
    fn exact_multiples_pass_the_nominal_step() {
        // 100 steps of 0.01: every step, the last one included, gets h itself when t0 + n·h == stop.
        let s = Schedule::new(0.0, 0.5, 50.0).unwrap();
        assert_eq!(s.step(99), (49.5, 0.5));
    }
}
