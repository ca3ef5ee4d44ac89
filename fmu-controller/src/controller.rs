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

use crate::codec::{reader, StateError, Writer};
pub use crate::config::{yaw_authority_at, Config};
use crate::coordination::{coordinate, Response};
pub use crate::error::ConfigError;
use crate::guard::EchoMemory;
use crate::learners::PAPER;
use crate::qlambda::{QLambda, QTable};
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
    use crate::coordination::Coordination;
    use crate::guard::Guard;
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
            Err(ConfigError::Learner {
                learner: "tf_v",
                ..
            })
        ));

        let mut c = Config::default();
        c.defs[OA_V] = crate::learners::TF_V;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Learner {
                learner: "oa_v",
                ..
            })
        ));
    }
}
