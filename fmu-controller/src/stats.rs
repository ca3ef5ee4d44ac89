//! Per-learner performance indexes (the paper's Table 3 and Figures 10–11).

use crate::codec::{Reader, StateError, Writer};

/// Length of the moving window of the average reward.
pub const REWARD_WINDOW: usize = 500;

/// Statistics of one learner.
///
/// - `last_reward`: the critic's reward at the latest step (computed every step);
/// - the average reward of the last [`REWARD_WINDOW`] *active* iterations: the rewards of the
///   actions the learner actually took (control level > 0);
/// - the share of iterations in which its control level was > 0 (the paper's "Number of iter.").
#[derive(Clone, Debug, PartialEq)]
pub struct LearnerStats {
    pub last_reward: f64,
    window: Vec<f64>,
    next: usize,
    sum: f64,
    pub iterations: u64,
    pub active_iterations: u64,
}

impl Default for LearnerStats {
    fn default() -> Self {
        Self {
            last_reward: 0.0,
            window: Vec::with_capacity(REWARD_WINDOW),
            next: 0,
            sum: 0.0,
            iterations: 0,
            active_iterations: 0,
        }
    }
}

impl LearnerStats {
    /// Record the reward of an action the learner took.
    pub fn push_reward(&mut self, r: f64) {
        if self.window.len() < REWARD_WINDOW {
            self.window.push(r);
        } else {
            self.sum -= self.window[self.next];
            self.window[self.next] = r;
            self.next = (self.next + 1) % REWARD_WINDOW;
        }
        self.sum += r;
    }

    /// Count one iteration, active or not.
    pub fn count_iteration(&mut self, active: bool) {
        self.iterations += 1;
        self.active_iterations += u64::from(active);
    }

    /// Average of the rewards in the window (0 while empty).
    #[must_use]
    pub fn average_reward(&self) -> f64 {
        if self.window.is_empty() {
            0.0
        } else {
            // The running sum is exact for the integer rewards of Tables 1–2.
            self.sum / self.window.len() as f64
        }
    }

    /// Share 0..1 of iterations in which the learner was active (0 before the first).
    #[must_use]
    pub fn active_share(&self) -> f64 {
        if self.iterations == 0 {
            0.0
        } else {
            self.active_iterations as f64 / self.iterations as f64
        }
    }

    pub(crate) fn encode(&self, e: &mut Writer) {
        e.f64(self.last_reward);
        e.f64s(&self.window);
        e.usize(self.next);
        e.f64(self.sum);
        e.u64(self.iterations);
        e.u64(self.active_iterations);
    }

    pub(crate) fn decode(d: &mut Reader<'_>) -> Result<Self, StateError> {
        let last_reward = d.f64()?;
        let mut window = d.f64s()?;
        let next = d.usize()?;
        let sum = d.f64()?;
        let iterations = d.u64()?;
        let active_iterations = d.u64()?;
        if window.len() > REWARD_WINDOW
            || next >= REWARD_WINDOW.max(1)
            || active_iterations > iterations
        {
            return Err(StateError::Corrupt("learner statistics"));
        }
        window.reserve(REWARD_WINDOW - window.len());
        Ok(Self {
            last_reward,
            window,
            next,
            sum,
            iterations,
            active_iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_keeps_the_last_500() {
        let mut s = LearnerStats::default();
        assert_eq!(s.average_reward(), 0.0);
        for _ in 0..500 {
            s.push_reward(-3.0);
        }
        assert_eq!(s.average_reward(), -3.0);
        for _ in 0..250 {
            s.push_reward(-1.0);
        }
        assert_eq!(s.average_reward(), -2.0);
        for _ in 0..250 {
            s.push_reward(-1.0);
        }
        assert_eq!(s.average_reward(), -1.0);
        s.count_iteration(true);
        s.count_iteration(false);
        s.count_iteration(false);
        s.count_iteration(true);
        assert_eq!(s.active_share(), 0.5);
    }
}
