//! The controller: one paper iteration per [`Controller::step`].
//!
//! Every step, with the sensors at the start of the step:
//! 1. each learner codes its new state `x_{t+1}` and the critic's reward `r_t` of its previous
//!    action; if its control level `c_t` during the previous step was > 0 it updates its table
//!    with rate `α c_t` (when `learning` is on) and the reward enters its average; if `c_t` was 0
//!    it neither acted nor learns, and its traces are cleared; losing the target is a
//!    transition into the worst value for the target-following learners (see
//!    [`crate::learners`]);
//! 2. each learner chooses `a_{t+1}` (greedy with seeded random tie-breaking, optional ε);
//! 3. target recovery updates its memory of where the target was seen;
//! 4. the coordinator runs once per plane over (obstacle avoidance, target following, target
//!    recovery) and gives the set-points and the control levels `c_{t+1}` of the learners.
//!
//! The set-points are the outputs for the interval that starts now.

use std::path::Path;

use crate::codec::{reader, Reader, StateError, Writer};
use crate::coordination::{coordinate, Coordination, Response};
use crate::guard::{EchoMemory, Guard};
use crate::learners::{LearnerDef, PAPER};
use crate::params::{INT_PARAMS, REAL_PARAMS};
use crate::qlambda::{QLambda, QParams, QTable};
use crate::recovery::Recovery;
use crate::rng::{self, Rng};
use crate::sensors::Sensors;
use crate::stats::LearnerStats;
use crate::tables::{self, TableError};

/// Index of each learner in [`PAPER`] and in every per-learner array.
pub const OA_H: usize = 0;
pub const OA_V: usize = 1;
pub const TF_H: usize = 2;
pub const TF_V: usize = 3;

/// Index of each behavior in the per-plane arrays (priority order).
pub const OA: usize = 0;
pub const TF: usize = 1;
pub const TR: usize = 2;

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

/// The yaw authority at surge set-point `u` (clamped to [−1, 1]): linear through (−1, a[0]),
/// (−0.5, a[1]), (0, 1), (0.5, a[2]), (1, a[3]).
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

/// Why a configuration does not make a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A configuration value outside its range.
    #[error("parameter {name} = {} is outside {range}", state_codec::Short(*.value))]
    Value {
        name: String,
        value: f64,
        range: &'static str,
    },
    /// A learner definition that is not of the learner it stands for: another kind of percept
    /// than the paper's learner at its index, or an activation rule not its percept's.
    #[error("learner {learner}: {problem}")]
    Learner {
        learner: &'static str,
        problem: &'static str,
    },
}

impl Config {
    /// The configuration as bytes (for FMU state serialization).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut e = Writer::default();
        self.encode(&mut e);
        e.bytes
    }

    /// The configuration of bytes made by [`Config::to_bytes`], each value checked as a setter
    /// checks it (the orderings are checked when a controller is made of it).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, StateError> {
        let mut d = reader(bytes);
        let c = Self::decode(&mut d)?;
        if !d.is_empty() {
            return Err(StateError::Config("trailing bytes".into()));
        }
        Ok(c)
    }

    /// Seed, learning and every parameter of [`crate::params`], in table order.
    fn encode(&self, e: &mut Writer) {
        e.u64(self.seed);
        e.bool(self.learning);
        for p in &INT_PARAMS {
            e.u64(i64::from((p.get)(self)) as u64);
        }
        for p in &REAL_PARAMS {
            e.f64((p.get)(self));
        }
    }

    /// The configuration written by [`Config::encode`], each value checked as a setter checks
    /// it (a configuration being edited before initialization may be out of order for a while;
    /// [`Controller::new`] checks the orderings).
    fn decode(d: &mut Reader<'_>) -> Result<Self, StateError> {
        let mut c = Config {
            seed: d.u64()?,
            learning: d.bool()?,
            ..Config::default()
        };
        for p in &INT_PARAMS {
            let v =
                i32::try_from(d.u64()? as i64).map_err(|_| StateError::Config(p.name.into()))?;
            (p.set)(&mut c, v).map_err(|e| StateError::Config(e.to_string()))?;
        }
        for p in &REAL_PARAMS {
            (p.set)(&mut c, d.f64()?);
        }
        c.validate_values()
            .map_err(|e| StateError::Config(e.to_string()))?;
        Ok(c)
    }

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

    /// Check every value against its domain, and the orderings: critic thresholds decrease,
    /// binned ranges are not empty.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_values()?;
        self.validate_orderings()
    }

    /// Every value in its domain (what a setter checks; the orderings between values are
    /// checked at initialization, since a user sets them one at a time).
    pub fn validate_values(&self) -> Result<(), ConfigError> {
        self.validate_learners()?;
        for (name, n) in [
            ("alpha_iterations", self.alpha_iterations),
            ("epsilon_iterations", self.epsilon_iterations),
        ] {
            if i32::try_from(n).is_err() {
                return Err(ConfigError::Value {
                    name: name.into(),
                    value: n as f64,
                    range: "[0, 2147483647]",
                });
            }
        }
        for p in &REAL_PARAMS {
            let v = (p.get)(self);
            if !p.domain.contains(v) {
                return Err(ConfigError::Value {
                    name: p.name.to_string(),
                    value: v,
                    range: p.domain.text(),
                });
            }
        }
        Ok(())
    }

    /// Each learner definition of the kind of the paper's at its index (the parameters address
    /// them by index), its activation rule its percept's: a sonar percept a proximity, a target
    /// percept the visibility rule.
    fn validate_learners(&self) -> Result<(), ConfigError> {
        for (def, paper) in self.defs.iter().zip(&PAPER) {
            let problem = if std::mem::discriminant(&def.percept)
                != std::mem::discriminant(&paper.percept)
            {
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
    fn validate_orderings(&self) -> Result<(), ConfigError> {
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

/// Per-learner outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LearnerOutputs {
    /// The critic's reward at this step.
    pub reward: f64,
    /// Average reward of the last 500 active iterations.
    pub avg_reward: f64,
    /// Share 0..1 of table entries never updated.
    pub null_q: f64,
    /// Share 0..1 of iterations in which the learner was active.
    pub active_share: f64,
}

/// Everything the controller outputs after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Normalized set-points in [−1, 1].
    pub u: f64,
    pub w: f64,
    pub r: f64,
    /// Activations of (OA, TF, TR) in the horizontal and the vertical plane.
    pub act_h: [f64; 3],
    pub act_v: [f64; 3],
    /// Control levels of (OA, TF, TR) in the horizontal and the vertical plane.
    pub cl_h: [f64; 3],
    pub cl_v: [f64; 3],
    /// Activation and control level of the safety reflex in the (horizontal, vertical) plane.
    pub guard_act: [f64; 2],
    pub guard_cl: [f64; 2],
    /// In [`PAPER`] order.
    pub learners: [LearnerOutputs; 4],
}

impl Outputs {
    fn to_vec(self) -> Vec<f64> {
        let mut v = vec![self.u, self.w, self.r];
        v.extend(
            self.act_h
                .iter()
                .chain(&self.act_v)
                .chain(&self.cl_h)
                .chain(&self.cl_v)
                .chain(&self.guard_act)
                .chain(&self.guard_cl),
        );
        for l in &self.learners {
            v.extend([l.reward, l.avg_reward, l.null_q, l.active_share]);
        }
        v
    }

    fn from_slice(v: &[f64]) -> Result<Self, StateError> {
        if v.len() != 3 + 16 + 16 {
            return Err(StateError::Corrupt("outputs"));
        }
        let three = |i: usize| [v[i], v[i + 1], v[i + 2]];
        let mut out = Self {
            u: v[0],
            w: v[1],
            r: v[2],
            act_h: three(3),
            act_v: three(6),
            cl_h: three(9),
            cl_v: three(12),
            guard_act: [v[15], v[16]],
            guard_cl: [v[17], v[18]],
            ..Self::default()
        };
        for (k, l) in out.learners.iter_mut().enumerate() {
            let b = 19 + 4 * k;
            *l = LearnerOutputs {
                reward: v[b],
                avg_reward: v[b + 1],
                null_q: v[b + 2],
                active_share: v[b + 3],
            };
        }
        Ok(out)
    }
}

/// Coordinate one plane: over (OA, TF, TR), or with the safety reflex on, over (reflex, OA,
/// TF, TR). Returns the response, the control levels of (OA, TF, TR) and the reflex's.
fn with_guard<const N: usize>(
    on: bool,
    guard: Response<N>,
    behaviors: &[Response<N>; 3],
    cfg: &Config,
) -> (Response<N>, [f64; 3], f64) {
    if on {
        let [g, oa, tf, tr] = [guard, behaviors[0], behaviors[1], behaviors[2]];
        let (out, cl) = coordinate(cfg.coordination, &[g, oa, tf, tr], cfg.dominance_k);
        (out, [cl[1], cl[2], cl[3]], cl[0])
    } else {
        let (out, cl) = coordinate(cfg.coordination, behaviors, cfg.dominance_k);
        (out, cl, 0.0)
    }
}

/// The action a learner took and its control level while it was applied.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pending {
    state: usize,
    action: usize,
    control: f64,
}

/// One learned behavior at run time.
#[derive(Clone, Debug, PartialEq)]
pub struct Learner {
    pub q: QLambda,
    pub stats: LearnerStats,
    pending: Option<Pending>,
}

impl Learner {
    /// The state and action index the learner chose at the last step (for diagnostics);
    /// `None` before the first step.
    #[must_use]
    pub fn chosen(&self) -> Option<(usize, usize)> {
        self.pending.as_ref().map(|p| (p.state, p.action))
    }
}

/// The URIS controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    config: Config,
    learners: [Learner; 4],
    recovery: Recovery,
    /// The safety reflex's memory of echoes (empty while `guard_memory` = 0).
    memory: EchoMemory,
    rng: Rng,
    outputs: Outputs,
    /// Iterations done (the clock of the ε schedule).
    iteration: u64,
    /// The target's body-frame position at the previous iteration, if it was seen then.
    prev_target: Option<[f64; 3]>,
}

const STATE_MAGIC: &[u8; 8] = b"URISCTL\x06";

impl Controller {
    /// A controller with empty tables. Outputs are 0 until the first step.
    pub fn new(config: Config) -> Result<Self, ConfigError> {
        config.validate()?;
        let learners = std::array::from_fn(|i| {
            let def = &config.defs[i];
            Learner {
                q: QLambda::new(
                    def.n_states(),
                    def.n_actions(),
                    config.learners[i],
                    config.trace_cutoff,
                ),
                stats: LearnerStats::default(),
                pending: None,
            }
        });
        let mut recovery = Recovery::new(
            config.recovery_r,
            config.recovery_w,
            config.recovery_w_distance,
            Recovery::turn_iterations(config.recovery_r, config.recovery_r_angle),
            config.recovery_u,
        );
        if config.recovery_directed {
            recovery = recovery
                .with_directed_search(config.recovery_r_angle)
                .with_pursuit(config.recovery_pursue, config.guard.memory_step);
        }
        let mut c = Self {
            config,
            learners,
            recovery,
            memory: EchoMemory::default(),
            rng: rng::seeded(config.seed),
            outputs: Outputs::default(),
            iteration: 0,
            prev_target: None,
        };
        c.refresh_table_outputs();
        Ok(c)
    }

    #[must_use]
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Switch learning on or off (the tunable parameter); switching off clears the traces.
    pub fn set_learning(&mut self, on: bool) {
        self.config.learning = on;
        if !on {
            self.learners.iter_mut().for_each(|l| l.q.clear_traces());
        }
    }

    #[must_use]
    pub fn outputs(&self) -> &Outputs {
        &self.outputs
    }

    /// Target recovery and its memory of the last sighting (for diagnostics).
    #[must_use]
    pub fn recovery(&self) -> &Recovery {
        &self.recovery
    }

    #[must_use]
    pub fn learners(&self) -> &[Learner; 4] {
        &self.learners
    }

    /// The four Q tables in [`PAPER`] order.
    #[must_use]
    pub fn tables(&self) -> [&QTable; 4] {
        std::array::from_fn(|i| &self.learners[i].q.table)
    }

    /// Replace the four tables by those of a table file; traces are cleared.
    pub fn load_tables(&mut self, path: &Path) -> Result<(), TableError> {
        let tables = tables::load(path)?;
        for (l, t) in self.learners.iter_mut().zip(tables) {
            l.q.set_table(t);
        }
        self.refresh_table_outputs();
        Ok(())
    }

    /// Write the four tables to a table file.
    pub fn save_tables(&self, path: &Path) -> Result<(), TableError> {
        tables::save(path, self.tables())
    }

    fn refresh_table_outputs(&mut self) {
        for (o, l) in self.outputs.learners.iter_mut().zip(&self.learners) {
            o.null_q = l.q.table.null_share();
        }
    }

    /// One iteration: learn from the sensors at the start of the step, decide, coordinate.
    pub fn step(&mut self, s: &Sensors) -> Outputs {
        // Borrowed, not copied: the configuration (with its four learner definitions) is read
        // every step while the other fields change.
        let cfg = &self.config;
        let mut actions = [Default::default(); 4];
        let mut activation = [0.0; 4];
        let mut next = [(0, 0); 4];
        let epsilon = cfg.epsilon_at(self.iteration);
        let alpha_factor = cfg.alpha_factor_at(self.iteration);
        self.iteration += 1;
        for (i, l) in self.learners.iter_mut().enumerate() {
            let def = &cfg.defs[i];
            // The update below (of the previous action) uses this iteration's α.
            l.q.params.alpha = cfg.learners[i].alpha * alpha_factor;
            let mut obs = def.observe(s);
            if i == TF_H && cfg.tf_h_predict && s.target_visible {
                if let Some(p) = self.prev_target {
                    let predicted = Sensors {
                        target: std::array::from_fn(|k| 2.0 * s.target[k] - p[k]),
                        ..*s
                    };
                    obs.state = def.observe(&predicted).state;
                }
            }
            l.stats.last_reward = obs.reward;
            if let Some(p) = l.pending.take() {
                if p.control > 0.0 {
                    l.stats.push_reward(obs.reward);
                    if !cfg.learning {
                    } else if obs.lost {
                        // r + γ·V(lost), bootstrapped from the value of staying lost.
                        let gamma = cfg.learners[i].gamma;
                        let target = obs.reward + gamma * def.lost_value(gamma);
                        l.q.update_terminal(p.state, p.action, target, p.control);
                    } else {
                        l.q.update(p.state, p.action, obs.reward, obs.state, p.control);
                    }
                } else {
                    l.q.clear_traces();
                }
            }
            let a =
                l.q.table
                    .choose_untried(obs.state, epsilon, cfg.untried[i], &mut self.rng);
            actions[i] = def.action(a);
            activation[i] = obs.activation;
            next[i] = (obs.state, a);
        }

        // The yaw-rate set-point of the iteration that just ended (the directed search
        // integrates it).
        self.recovery.observe_applied(
            s,
            [self.outputs.u, self.outputs.r],
            yaw_authority_at(&cfg.yaw_authority, self.outputs.u),
        );
        let tf = activation[TF_H];
        let recovery_activation = 1.0 - tf;
        let rec_h = self.recovery.horizontal();
        let horizontal = [
            Response {
                v: [actions[OA_H].u, actions[OA_H].r],
                activation: activation[OA_H],
            },
            Response {
                v: [actions[TF_H].u, actions[TF_H].r],
                activation: tf,
            },
            Response {
                v: rec_h,
                activation: recovery_activation,
            },
        ];
        let vertical = [
            Response {
                v: [actions[OA_V].w],
                activation: activation[OA_V],
            },
            Response {
                v: [actions[TF_V].w],
                activation: activation[TF_V],
            },
            Response {
                v: [self.recovery.vertical()],
                activation: recovery_activation,
            },
        ];
        let guard_h = if cfg.guard.memory > 0 {
            self.memory.observe(
                s,
                [self.outputs.u, self.outputs.r],
                cfg.guard.memory,
                cfg.guard.memory_step,
                cfg.dead_reckoned_yaw(self.outputs.u, 1.0),
            );
            // What the rest of the hierarchy proposes: the reflex's astern rule reads it.
            let (proposal, _) = coordinate(cfg.coordination, &horizontal, cfg.dominance_k);
            cfg.guard
                .horizontal_with(s, Some((&self.memory, proposal.v)))
        } else {
            cfg.guard.horizontal(s)
        };
        let guard_v = cfg.guard.vertical(s);
        let guard_act = [guard_h.1, guard_v.1];
        let [on_h, on_v] = cfg.guard.enabled();
        let (out_h, cl_h, g_h) = with_guard(
            on_h,
            Response {
                v: guard_h.0,
                activation: guard_h.1,
            },
            &horizontal,
            cfg,
        );
        let (out_v, cl_v, g_v) = with_guard(
            on_v,
            Response {
                v: [guard_v.0],
                activation: guard_v.1,
            },
            &vertical,
            cfg,
        );

        let control = [cl_h[OA], cl_v[OA], cl_h[TF], cl_v[TF]];
        let mut learner_out = [LearnerOutputs::default(); 4];
        for (i, l) in self.learners.iter_mut().enumerate() {
            let (state, action) = next[i];
            l.pending = Some(Pending {
                state,
                action,
                control: control[i],
            });
            l.stats.count_iteration(control[i] > 0.0);
            learner_out[i] = LearnerOutputs {
                reward: l.stats.last_reward,
                avg_reward: l.stats.average_reward(),
                null_q: l.q.table.null_share(),
                active_share: l.stats.active_share(),
            };
        }
        self.prev_target = s.target_visible.then_some(s.target);
        self.outputs = Outputs {
            u: out_h.v[0].clamp(-1.0, 1.0),
            w: out_v.v[0].clamp(-1.0, 1.0),
            r: out_h.v[1].clamp(-1.0, 1.0),
            act_h: horizontal.map(|b| b.activation),
            act_v: vertical.map(|b| b.activation),
            cl_h,
            cl_v,
            guard_act,
            guard_cl: [g_h, g_v],
            learners: learner_out,
        };
        self.outputs
    }

    /// The complete state (configuration, tables, traces, statistics, pending actions,
    /// recovery memory, generator, outputs) as bytes.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut e = Writer::default();
        e.fixed(STATE_MAGIC);
        self.config.encode(&mut e);
        for l in &self.learners {
            l.q.encode(&mut e);
            l.stats.encode(&mut e);
            match l.pending {
                Some(p) => {
                    e.bool(true);
                    e.usize(p.state);
                    e.usize(p.action);
                    e.f64(p.control);
                }
                None => e.bool(false),
            }
        }
        self.recovery.encode(&mut e);
        self.memory.encode(&mut e);
        let (seed, stream, pos) = rng::save(&self.rng);
        e.fixed(&seed);
        e.u64(stream);
        e.u128(pos);
        e.f64s(&self.outputs.to_vec());
        e.u64(self.iteration);
        match self.prev_target {
            Some(t) => {
                e.bool(true);
                e.f64s(&t);
            }
            None => e.bool(false),
        }
        e.bytes
    }

    /// The controller of bytes made by [`Controller::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, StateError> {
        let mut d = reader(bytes);
        if d.fixed(STATE_MAGIC.len())? != STATE_MAGIC {
            return Err(StateError::Corrupt(
                "not a URIS controller state (bad magic or version)",
            ));
        }
        let config = Config::decode(&mut d)?;
        let mut c = Self::new(config).map_err(StateError::Controller)?;
        for (i, l) in c.learners.iter_mut().enumerate() {
            l.q.decode_into(&mut d)?;
            l.stats = LearnerStats::decode(&mut d)?;
            l.pending = if d.bool()? {
                let p = Pending {
                    state: d.usize()?,
                    action: d.usize()?,
                    control: d.f64()?,
                };
                if p.state >= PAPER[i].n_states() || p.action >= PAPER[i].n_actions() {
                    return Err(StateError::Corrupt("pending action"));
                }
                Some(p)
            } else {
                None
            };
        }
        c.recovery.decode_into(&mut d)?;
        c.memory = EchoMemory::decode(&mut d, c.config.guard.memory)?;
        let seed = d.array::<32>()?;
        let stream = d.u64()?;
        let pos = d.u128()?;
        c.rng = rng::restore(seed, stream, pos);
        c.outputs = Outputs::from_slice(&d.f64s()?)?;
        c.iteration = d.u64()?;
        c.prev_target = if d.bool()? {
            let t = d.f64s()?;
            Some(
                <[f64; 3]>::try_from(t.as_slice())
                    .map_err(|_| StateError::Corrupt("previous target"))?,
            )
        } else {
            None
        };
        if !d.is_empty() {
            return Err(StateError::Corrupt("trailing bytes"));
        }
        Ok(c)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sensors::SONAR_MAX_RANGE;

    /// A varied, deterministic sensor sequence: obstacles come and go, the target wanders in
    /// and out of view.
    pub(crate) fn sensors_at(k: usize) -> Sensors {
        let t = k as f64;
        let mut s = Sensors::default();
        for (i, h) in s.horizontal.iter_mut().enumerate() {
            let v = 4.0 + 4.0 * (0.013 * t + 0.3 * i as f64).sin();
            *h = v.min(SONAR_MAX_RANGE);
        }
        s.down = (3.5 + 3.5 * (0.007 * t).cos()).min(SONAR_MAX_RANGE);
        s.target_visible = (0.005 * t).sin() > -0.3;
        if s.target_visible {
            s.target = [
                4.0 + 6.0 * (0.011 * t).sin(),
                2.0 * (0.017 * t).cos(),
                1.5 * (0.023 * t).sin(),
            ];
        }
        s
    }

    #[test]
    fn set_points_stay_in_range_and_levels_are_consistent() {
        for coordination in [
            Coordination::Hybrid,
            Coordination::Competitive,
            Coordination::Cooperative,
        ] {
            let mut c = Controller::new(Config {
                coordination,
                ..Config::default()
            })
            .unwrap();
            for k in 0..5000 {
                let o = c.step(&sensors_at(k));
                for v in [o.u, o.w, o.r] {
                    assert!(
                        (-1.0..=1.0).contains(&v),
                        "{coordination:?} step {k}: {o:?}"
                    );
                }
                for (act, cl) in [(o.act_h, o.cl_h), (o.act_v, o.cl_v)] {
                    let sum: f64 = cl.iter().sum();
                    if act.iter().any(|&a| a > 0.0) {
                        assert!((sum - 1.0).abs() < 1e-12, "{o:?}");
                    }
                    assert!(act.iter().all(|a| (0.0..=1.0).contains(a)));
                }
                // Target recovery is the complement of target following.
                assert_eq!(o.act_h[TR], 1.0 - o.act_h[TF]);
            }
            let o = c.outputs();
            for l in &o.learners {
                assert!((0.0..1.0).contains(&l.null_q), "{coordination:?}: {o:?}");
                assert!(
                    l.active_share > 0.0 && l.active_share <= 1.0,
                    "{coordination:?}: {o:?}"
                );
                assert!(l.avg_reward <= 0.0);
            }
        }
    }

    #[test]
    fn same_seed_same_decisions_other_seed_other_decisions() {
        let run = |seed| {
            let mut c = Controller::new(Config {
                seed,
                ..Config::default()
            })
            .unwrap();
            (0..500).map(|k| c.step(&sensors_at(k))).collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
    }

    #[test]
    fn inactive_learner_neither_learns_nor_keeps_traces() {
        let mut c = Controller::new(Config::default()).unwrap();
        // Nothing near, no target: OA and TF inactive; only recovery acts.
        for _ in 0..10 {
            let o = c.step(&Sensors::default());
            assert_eq!(o.cl_h, [0.0, 0.0, 1.0]);
            assert_eq!((o.u, o.r, o.w), (0.0, 1.0, 0.0));
        }
        for l in c.learners() {
            assert_eq!(l.q.table.null_share(), 1.0);
            assert!(l.q.traces().is_empty());
            assert_eq!(l.stats.active_share(), 0.0);
        }
        // An obstacle ahead: OA-h becomes active and learns from the next step on.
        let mut s = Sensors::default();
        s.horizontal[0] = 2.0;
        c.step(&s);
        c.step(&s);
        assert!(c.learners()[OA_H].q.table.null_share() < 1.0);
        assert_eq!(c.learners()[OA_H].q.traces().len(), 1);
        // The obstacle disappears: OA-h's level is 0 during that step, so at the next step its
        // traces are cleared.
        c.step(&Sensors::default());
        assert!(!c.learners()[OA_H].q.traces().is_empty());
        c.step(&Sensors::default());
        assert!(c.learners()[OA_H].q.traces().is_empty());
    }

    #[test]
    fn losing_the_target_is_the_worst_reward_for_ever() {
        let mut c = Controller::new(Config::default()).unwrap();
        let seen = Sensors {
            target_visible: true,
            target: [6.0, 0.5, 0.3],
            ..Sensors::default()
        };
        let o = c.step(&seen);
        assert_eq!((o.cl_h[TF], o.cl_v[TF]), (1.0, 1.0));
        let o = c.step(&Sensors::default());
        assert_eq!(o.learners[TF_H].reward, -7.0);
        assert_eq!((o.cl_h[TF], o.cl_h[TR]), (0.0, 1.0));
        for i in [TF_H, TF_V] {
            let t = &c.learners()[i].q.table;
            let updated: Vec<f64> =
                t.q.iter()
                    .zip(&t.updated)
                    .filter(|(_, &u)| u)
                    .map(|(&q, _)| q)
                    .collect();
            // V(lost) = −7 / (1 − 0.3) = −10; e' = r + γ·V(lost) − Q = −7 − 3 − 0 = −10:
            // Q = α·c·(−10) with α = 0.1, c = 1.
            assert_eq!(updated.len(), 1);
            assert!((updated[0] - 0.1 * -10.0).abs() < 1e-14, "{updated:?}");
        }
        // Seen again: not terminal, rewarded by distance.
        let o = c.step(&Sensors {
            target_visible: true,
            target: [4.5, 0.0, 0.0],
            ..Sensors::default()
        });
        assert_eq!(o.learners[TF_H].reward, 0.0);
    }

    #[test]
    fn learning_off_freezes_the_tables() {
        let mut c = Controller::new(Config::default()).unwrap();
        for k in 0..300 {
            c.step(&sensors_at(k));
        }
        c.set_learning(false);
        let before: Vec<QTable> = c.tables().iter().map(|&t| t.clone()).collect();
        for k in 300..800 {
            c.step(&sensors_at(k));
        }
        let after: Vec<QTable> = c.tables().iter().map(|&t| t.clone()).collect();
        assert_eq!(before, after);
        c.set_learning(true);
        for k in 800..900 {
            c.step(&sensors_at(k));
        }
        assert_ne!(
            before,
            c.tables().iter().map(|&t| t.clone()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn state_bytes_round_trip_continue_identically() {
        let mut a = Controller::new(Config {
            seed: 3,
            epsilon: 0.1,
            ..Config::default()
        })
        .unwrap();
        for k in 0..700 {
            a.step(&sensors_at(k));
        }
        let bytes = a.to_bytes();
        let mut b = Controller::from_bytes(&bytes).unwrap();
        assert_eq!(a, b);
        for k in 700..1500 {
            assert_eq!(a.step(&sensors_at(k)), b.step(&sensors_at(k)));
        }
        assert!(Controller::from_bytes(&bytes[..bytes.len() - 3]).is_err());
        let mut bad = bytes.clone();
        bad[0] ^= 1;
        assert!(Controller::from_bytes(&bad).is_err());
        let mut longer = bytes;
        longer.push(0);
        assert!(Controller::from_bytes(&longer).is_err());
    }

    #[test]
    fn epsilon_schedule_is_linear_then_holds_and_survives_the_state() {
        let cfg = Config {
            epsilon: 0.1,
            epsilon_end: 0.02,
            epsilon_iterations: 1000,
            ..Config::default()
        };
        assert_eq!(cfg.epsilon_at(0), 0.1);
        assert!((cfg.epsilon_at(500) - 0.06).abs() < 1e-15);
        assert_eq!(cfg.epsilon_at(1000), 0.02);
        assert_eq!(cfg.epsilon_at(u64::MAX), 0.02);
        let constant = Config {
            epsilon: 0.3,
            ..Config::default()
        };
        assert_eq!(constant.epsilon_at(123_456), 0.3);
        // The schedule's clock is the iteration count, restored with the state: a controller
        // restored mid-schedule continues exactly as the original.
        let mut a = Controller::new(Config {
            epsilon: 1.0,
            epsilon_end: 0.0,
            epsilon_iterations: 400,
            ..cfg
        })
        .unwrap();
        for k in 0..200 {
            a.step(&sensors_at(k));
        }
        let mut b = Controller::from_bytes(&a.to_bytes()).unwrap();
        for k in 200..600 {
            assert_eq!(a.step(&sensors_at(k)), b.step(&sensors_at(k)));
        }
        // ε = 1 at the start: decisions differ from the greedy controller's; after the schedule
        // (ε = 0) a controller given the same tables decides greedily again.
        let greedy = |c: &Controller| {
            let mut g = c.clone();
            g.config.epsilon_iterations = 0;
            g.config.epsilon = 0.0;
            g
        };
        let mut late = greedy(&a);
        for k in 600..700 {
            assert_eq!(a.step(&sensors_at(k)), late.step(&sensors_at(k)));
        }
    }

    #[test]
    fn alpha_schedule_scales_every_learning_rate_and_survives_the_state() {
        let cfg = Config {
            alpha_end: 0.1,
            alpha_iterations: 1000,
            ..Config::default()
        };
        assert_eq!(cfg.alpha_factor_at(0), 1.0);
        assert!((cfg.alpha_factor_at(500) - 0.55).abs() < 1e-15);
        assert_eq!(cfg.alpha_factor_at(1000), 0.1);
        assert_eq!(cfg.alpha_factor_at(u64::MAX), 0.1);
        assert_eq!(Config::default().alpha_factor_at(123_456), 1.0);
        // A schedule that reaches its end at the first update equals halved learning rates:
        // the update of iteration k (of the action chosen at k − 1) uses the factor of k.
        let mut scheduled = Controller::new(Config {
            alpha_end: 0.5,
            alpha_iterations: 1,
            ..Config::default()
        })
        .unwrap();
        let mut halved_cfg = Config::default();
        for l in &mut halved_cfg.learners {
            l.alpha *= 0.5;
        }
        let mut halved = Controller::new(halved_cfg).unwrap();
        let mut constant = Controller::new(Config::default()).unwrap();
        let mut differs = false;
        for k in 0..400 {
            let s = sensors_at(k);
            let out = scheduled.step(&s);
            assert_eq!(out, halved.step(&s), "iteration {k}");
            differs |= out != constant.step(&s);
        }
        assert!(
            differs,
            "the halved rates changed nothing: the test shows nothing"
        );
        assert_eq!(scheduled.tables(), halved.tables());
        // Restored mid-schedule, a controller continues exactly as the original.
        let mut a = Controller::new(cfg).unwrap();
        for k in 0..300 {
            a.step(&sensors_at(k));
        }
        let mut b = Controller::from_bytes(&a.to_bytes()).unwrap();
        for k in 300..1300 {
            assert_eq!(a.step(&sensors_at(k)), b.step(&sensors_at(k)));
        }
        assert_eq!(a.tables(), b.tables());
    }

    #[test]
    fn the_safety_reflex_sits_above_obstacle_avoidance_and_its_share_is_an_output() {
        let cfg = Config {
            guard: Guard {
                range: 1.2,
                span: 0.4,
                side_range: 0.0,
                side_span: 0.2,
                down_range: 2.5,
                down_span: 0.5,
                ..Guard::default()
            },
            ..Config::default()
        };
        let mut c = Controller::new(cfg).unwrap();
        let mut s = Sensors::default();
        s.horizontal[0] = 0.5; // wall 0.5 m dead ahead: the reflex at full activation
        s.down = 2.25; // half-way into the vertical reflex's band
        let o = c.step(&s);
        assert_eq!(o.guard_act, [1.0, 0.5]);
        assert_eq!(o.guard_cl[0], 1.0);
        assert_eq!(o.cl_h, [0.0, 0.0, 0.0]);
        assert_eq!((o.u, o.r), (-1.0, 0.0));
        // Vertical: node(reflex 0.5, node(OA 1, ...)): shares 0.5 / (0.5 + 0.25) and the rest.
        assert!((o.guard_cl[1] - 2.0 / 3.0).abs() < 1e-12, "{o:?}");
        let sum: f64 = o.cl_v.iter().sum::<f64>() + o.guard_cl[1];
        assert!((sum - 1.0).abs() < 1e-12);
        // OA's learning rate is scaled by its control level: with the reflex in full control of
        // the horizontal plane OA-h neither acts nor learns.
        c.step(&s);
        assert_eq!(c.learners()[OA_H].q.table.null_share(), 1.0);
        // Far from everything the reflex is silent and the paper's hierarchy decides.
        let o = c.step(&Sensors::default());
        assert_eq!((o.guard_act, o.guard_cl), ([0.0, 0.0], [0.0, 0.0]));
        assert_eq!(o.cl_h, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn a_reflex_that_is_off_leaves_the_paper_controller_exactly() {
        // Ranges 0 switch it off whatever the spans: the coordinator then runs over the paper's
        // three behaviors only, bit for bit.
        let off = Config {
            guard: Guard {
                range: 0.0,
                span: 0.9,
                side_range: 0.0,
                side_span: 0.3,
                down_range: 0.0,
                down_span: 0.1,
                ..Guard::default()
            },
            ..Config::default()
        };
        let mut paper = Controller::new(Config::default()).unwrap();
        let mut other = Controller::new(off).unwrap();
        for k in 0..3000 {
            let o = paper.step(&sensors_at(k));
            assert_eq!(o, other.step(&sensors_at(k)));
            assert_eq!((o.guard_act, o.guard_cl), ([0.0; 2], [0.0; 2]));
        }
    }

    #[test]
    fn yaw_authority_interpolates_and_is_exactly_one_by_default() {
        let a = [0.2, 0.6, 0.9, 0.4];
        for (u, want) in [
            (-2.0, 0.2),
            (-1.0, 0.2),
            (-0.75, 0.4),
            (-0.5, 0.6),
            (0.0, 1.0),
            (0.25, 0.95),
            (0.5, 0.9),
            (1.0, 0.4),
            (3.0, 0.4),
        ] {
            assert!((yaw_authority_at(&a, u) - want).abs() < 1e-12, "{u}");
        }
        // the default credits r · recovery_r_angle whatever the surge, bit for bit
        let c = Config::default();
        for u in [-1.0, -0.3, 0.0, 0.7, 1.0] {
            assert_eq!(
                c.dead_reckoned_yaw(u, 0.8).to_bits(),
                (0.8 * c.recovery_r_angle).to_bits()
            );
        }
        let mut c = Config::default();
        crate::params::set(&mut c, "yaw_authority_astern", 0.17).unwrap();
        assert!((c.dead_reckoned_yaw(-1.0, 1.0) - 0.17 * 0.5).abs() < 1e-15);
        assert!(crate::params::set(&mut c, "yaw_authority_ahead", 1.5).is_err());
    }

    #[test]
    fn tf_h_predict_codes_the_extrapolated_target_and_judges_the_seen_one() {
        let seen = |y: f64| Sensors {
            target_visible: true,
            target: [4.0, y, 0.0],
            ..sensors_at(0)
        };
        let mut cfg = Config::default();
        crate::params::set(&mut cfg, "tf_h_predict", 1.0).unwrap();
        let mut c = Controller::new(cfg).unwrap();
        let mut plain = Controller::new(Config::default()).unwrap();
        // the first sighting has no trend: both code the target seen
        c.step(&seen(0.0));
        plain.step(&seen(0.0));
        assert_eq!(
            c.learners[TF_H].chosen().unwrap().0,
            plain.learners[TF_H].chosen().unwrap().0
        );
        // moving 1 m to starboard per iteration: coded at y = 2 (yaw 26.6°), seen at y = 1 (14°)
        c.step(&seen(1.0));
        plain.step(&seen(1.0));
        let state = |y: f64| PAPER[TF_H].observe(&seen(y)).state;
        assert_eq!(c.learners[TF_H].chosen().unwrap().0, state(2.0));
        assert_eq!(plain.learners[TF_H].chosen().unwrap().0, state(1.0));
        assert_ne!(state(2.0), state(1.0));
        assert_eq!(
            c.outputs().learners[TF_H].reward,
            plain.outputs().learners[TF_H].reward
        );
        // the previous sighting is part of the state
        let back = Controller::from_bytes(&c.to_bytes()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn config_is_validated() {
        assert!(Controller::new(Config {
            epsilon: 1.5,
            ..Config::default()
        })
        .is_err());
        let mut cfg = Config::default();
        cfg.learners[TF_V].gamma = -0.1;
        let e = Controller::new(cfg).unwrap_err();
        assert!(matches!(e, ConfigError::Value { ref name, .. } if name == "tf_v_gamma"));
        assert!(Controller::new(Config {
            trace_cutoff: 1.0,
            ..Config::default()
        })
        .is_err());
    }

    /// Obstacle avoidance activated by the target's visibility (it used to reach an
    /// `unreachable!` in the parameter getters while validating), target following by a
    /// proximity, and a definition of another learner at an index: errors, not panics.
    #[test]
    fn mismatched_learner_definitions_are_config_errors() {
        use crate::learners::{Activation, Proximity};
        let mut c = Config::default();
        c.defs[OA_H].activation = Activation::TargetVisible;
        assert_eq!(
            c.validate(),
            Err(ConfigError::Learner {
                learner: "oa_h",
                problem: "a sonar percept needs a proximity activation",
            })
        );
        assert!(Controller::new(c).is_err());
        // The parameters of a missing proximity: no panic, no value.
        assert!(crate::params::REAL_PARAMS
            .iter()
            .filter(|p| p.name.starts_with("oa_h_act_"))
            .all(|p| (p.get)(&c).is_nan()));

        let mut c = Config::default();
        c.defs[TF_V].activation = Activation::Proximity(Proximity {
            range: 1.0,
            span: 1.0,
        });
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Learner { learner: "tf_v", .. })
        ));

        let mut c = Config::default();
        c.defs[OA_V] = crate::learners::TF_V;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Learner { learner: "oa_v", .. })
        ));
    }
}
