//! The controller's configuration as plain data: [`Config`] (the paper's Table 3 by default)
//! and what it says by itself (the schedules, the dead-reckoned yaw, the learner definitions'
//! and orderings' checks). Walking it as named parameters (values, bytes, [`Config::validate`])
//! is [`crate::params`]'s, the layer above.

use crate::coordination::Coordination;
use crate::error::ConfigError;
use crate::guard::Guard;
use crate::learners::{LearnerDef, PAPER};
use crate::qlambda::QParams;

/// Configuration; the defaults are the paper's (Table 3, dominance exponent 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Seed of the controller's one generator (tie-breaking and ε-greedy).
    pub seed: u64,
    pub coordination: Coordination,
    /// Dominance exponent k of the hybrid nodes, ≥ 0.
    pub dominance_k: f64,
    /// When false the tables are frozen (no updates, no traces); statistics still run.
    pub learning: bool,
    /// Probability of a uniformly random action at the first iteration, in [0, 1].
    pub epsilon: f64,
    /// ε after `epsilon_iterations` iterations, in [0, 1]: ε goes linearly from `epsilon` to
    /// `epsilon_end` over the first `epsilon_iterations` iterations and stays there.
    pub epsilon_end: f64,
    /// Length of the ε schedule in iterations; 0: ε is `epsilon` throughout.
    pub epsilon_iterations: u64,
    /// Learning-rate factor at the end of the α schedule, in [0, 1]: every learner's α goes
    /// linearly from its value to α·`alpha_end` over the first `alpha_iterations` iterations
    /// and stays there.
    pub alpha_end: f64,
    /// Length of the α schedule in iterations; 0: every α is constant (the paper's).
    pub alpha_iterations: u64,
    /// Eligibility traces at or below this are dropped, in [0, 1).
    pub trace_cutoff: f64,
    /// λ, γ, α of the learners, in [`PAPER`] order.
    pub learners: [QParams; 4],
    /// The learners' definitions (state coding and ranges, critic, activation), in [`PAPER`]
    /// order; the defaults are the paper's Tables 1–2.
    pub defs: [LearnerDef; 4],
    /// Target recovery's normalized yaw-rate magnitude, in [0, 1]. Default 1 (the full
    /// 0.5 rad/s, i.e. 29° per 1 s iteration, less than the camera's 60° field of view): at
    /// full magnitude a partially active obstacle avoidance, whose yaw actions are at most 1,
    /// cannot cancel the spin while recovery holds the larger control level; at 0.5 it can, and
    /// the vehicle was seen to stall with the target out of view.
    pub recovery_r: f64,
    /// Target recovery's normalized heave magnitude, in [0, 1].
    pub recovery_w: f64,
    /// Vertical distance (m) the vehicle covers in one iteration at heave set-point 1, ≥ 0:
    /// target recovery heaves for ⌈|Z| / (recovery_w · recovery_w_distance)⌉ iterations after
    /// the loss of a target last seen at vertical offset Z, then holds depth (see
    /// [`crate::recovery`]). Default 0.4: the vehicle's 0.4 m/s over the paper's 1 s iteration.
    pub recovery_w_distance: f64,
    /// Yaw angle (rad) the vehicle turns in one iteration at yaw-rate set-point 1, ≥ 0: one
    /// whole turn of the recovery spin takes ⌈2π / (recovery_r · recovery_r_angle)⌉ iterations.
    /// Default 0.5: the vehicle's 0.5 rad/s over the paper's 1 s iteration.
    pub recovery_r_angle: f64,
    /// Target recovery's normalized surge set-point after a whole turn without a sighting, in
    /// [0, 1] (see [`crate::recovery`]).
    pub recovery_u: f64,
    /// Target recovery's search: false (the default) counts iterations for a whole turn and
    /// then advances on alternating circles; true measures the sweep by the applied yaw-rate
    /// set-points and then heads for the last sighting ([`crate::recovery::Directed`]).
    pub recovery_directed: bool,
    /// With the directed search: iterations of pursuit of the last sighting before the sweep
    /// ([`crate::recovery::Pursuit`]); 0 (the default): none.
    pub recovery_pursue: u64,
    /// The dead reckoning's yaw authority (the directed search's and the reflex memory's): the
    /// share of `recovery_r_angle` the vehicle turns in an iteration at surge set-point −1,
    /// −0.5, 0.5 and 1 (1 at surge 0; linear in between). With the surge thrust the horizontal
    /// thrusters have less left for the turn: the URIS vehicle turns at yaw-rate set-point 1
    /// about 0.17, 0.67, 0.88 and 0.44 of its 0.48 rad at rest (`cargo run --example
    /// yaw_authority` measures it). Default 1, 1, 1, 1: the turn does not depend on the surge.
    pub yaw_authority: [f64; 4],
    /// Target following (h) codes the target's bearing one iteration ahead, extrapolated from
    /// the last two sightings (`tf_h_predict`): the state's X and yaw are those of
    /// `p + (p − p_prev)` when the target was also seen at the previous iteration (else of p).
    /// The critic still judges the position seen. Default false (the paper's coding).
    pub tf_h_predict: bool,
    /// The value the greedy choice gives an action never tried in a state, per learner in
    /// [`PAPER`] order (`oa_h_untried`, …). 0 (the paper's tables start at 0 and rewards are
    /// ≤ 0, so every untried action is tried before any tried one); a value below the rewards
    /// (e.g. −10) keeps a learner on an action it knows to be acceptable instead.
    pub untried: [f64; 4],
    /// The safety reflex above obstacle avoidance ([`crate::guard`]); off by default.
    pub guard: Guard,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            seed: 0,
            coordination: Coordination::Hybrid,
            dominance_k: 2.0,
            learning: true,
            epsilon: 0.0,
            epsilon_end: 0.0,
            epsilon_iterations: 0,
            alpha_end: 1.0,
            alpha_iterations: 0,
            trace_cutoff: 1e-4,
            learners: [
                QParams::OBSTACLE_AVOIDANCE,
                QParams::OBSTACLE_AVOIDANCE,
                QParams::TARGET_FOLLOWING,
                QParams::TARGET_FOLLOWING,
            ],
            defs: PAPER,
            recovery_r: 1.0,
            recovery_w: 0.5,
            recovery_w_distance: 0.4,
            recovery_r_angle: 0.5,
            recovery_u: 0.5,
            recovery_directed: false,
            recovery_pursue: 0,
            yaw_authority: [1.0; 4],
            tf_h_predict: false,
            untried: [0.0; 4],
            guard: Guard::default(),
        }
    }
}

/// The yaw authority at surge set-point `u` (clamped to \[−1, 1\]): linear through
/// (−1, `a[0]`), (−0.5, `a[1]`), (0, 1), (0.5, `a[2]`), (1, `a[3]`).
#[must_use]
pub fn yaw_authority_at(a: &[f64; 4], u: f64) -> f64 {
    let u = u.clamp(-1.0, 1.0);
    let points = [
        (-1.0, a[0]),
        (-0.5, a[1]),
        (0.0, 1.0),
        (0.5, a[2]),
        (1.0, a[3]),
    ];
    for w in points.windows(2) {
        let ((u0, f0), (u1, f1)) = (w[0], w[1]);
        if u <= u1 {
            return f0 + (f1 - f0) * (u - u0) / (u1 - u0);
        }
    }
    a[3]
}

/// A schedule that goes linearly from `start` at iteration 0 to `end` at iteration `length`
/// and stays there; `start` throughout when `length` is 0.
fn linear_schedule(start: f64, end: f64, length: u64, k: u64) -> f64 {
    if length == 0 {
        start
    } else if k >= length {
        end
    } else {
        start + (end - start) * (k as f64 / length as f64)
    }
}

impl Config {
    /// The yaw angle (rad) the dead reckoning credits to an iteration at set-points `(u, r)`:
    /// `r · recovery_r_angle · authority(u)`, the authority interpolated in [`Config::yaw_authority`].
    #[must_use]
    pub fn dead_reckoned_yaw(&self, u: f64, r: f64) -> f64 {
        r * self.recovery_r_angle * yaw_authority_at(&self.yaw_authority, u)
    }

    /// ε at iteration `k` (0-based) of the schedule.
    #[must_use]
    pub fn epsilon_at(&self, k: u64) -> f64 {
        linear_schedule(self.epsilon, self.epsilon_end, self.epsilon_iterations, k)
    }

    /// The factor of every learner's α at iteration `k` (0-based) of the schedule: 1 without
    /// a schedule.
    #[must_use]
    pub fn alpha_factor_at(&self, k: u64) -> f64 {
        linear_schedule(1.0, self.alpha_end, self.alpha_iterations, k)
    }

    /// Each learner definition of the kind of the paper's at its index (the parameters address
    /// them by index), its activation rule its percept's: a sonar percept a proximity, a target
    /// percept the visibility rule.
    pub(crate) fn validate_learners(&self) -> Result<(), ConfigError> {
        for (def, paper) in self.defs.iter().zip(&PAPER) {
            let problem =
                if std::mem::discriminant(&def.percept) != std::mem::discriminant(&paper.percept) {
                    Some("its percept is not the one of the learner at its place")
                } else if def.percept.is_sonar() != def.activation.proximity().is_some() {
                    Some(if def.percept.is_sonar() {
                        "a sonar percept needs a proximity activation"
                    } else {
                        "a target percept is activated by the target's visibility"
                    })
                } else {
                    None
                };
            if let Some(problem) = problem {
                return Err(ConfigError::Learner {
                    learner: paper.name,
                    problem,
                });
            }
        }
        Ok(())
    }

    /// The orderings: critic thresholds decrease, binned ranges are not empty.
    pub(crate) fn validate_orderings(&self) -> Result<(), ConfigError> {
        for def in &self.defs {
            let steps = def.critic.steps();
            if let Some(w) = steps.windows(2).find(|w| w[0].0 < w[1].0) {
                return Err(ConfigError::Value {
                    name: format!("{} critic thresholds", def.name),
                    value: w[1].0,
                    range: "the thresholds from far to near (each at most the one before)",
                });
            }
            for var in def.state() {
                if var.bins.lo >= var.bins.hi {
                    return Err(ConfigError::Value {
                        name: format!("{} range of {}", def.name, var.name),
                        value: var.bins.lo,
                        range: "values below the upper end of the range",
                    });
                }
            }
        }
        Ok(())
    }
}
