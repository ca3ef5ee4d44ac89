//! Named parameter sets of the controller (SPEC §3, presets).
//!
//! - `paper`: the behaviors as Tables 1–3 give them (the reproduction): every parameter at its
//!   default, i.e. no changes.
//! - `mission`: the configuration that carries out the mission (target in view, no
//!   collisions), found by measurement; every difference from `paper` is listed here with its
//!   reason, and measured one by one in the ablation table of `docs/experiment`.
//!
//! A preset is a list of `(parameter, value)` changes from the defaults, each naming a
//! parameter of [`crate::params`]; masters apply it as ordinary parameter values, so an FMU user
//! can apply the same list by hand.

use crate::config::Config;
use crate::error::{ConfigError, ParamError};
use crate::params;

/// Why a preset does not make a configuration: a change the parameter refuses, or values that
/// do not fit together.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PresetError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// One parameter value of a preset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    pub name: &'static str,
    pub value: f64,
}

/// A named preset: its changes from the paper's configuration, grouped into the steps of the
/// ablation (each step one reason).
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    pub steps: &'static [Step],
}

/// One step of a preset: a group of changes made for one reason.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    pub label: &'static str,
    pub reason: &'static str,
    pub changes: &'static [Change],
}

const fn ch(name: &'static str, value: f64) -> Change {
    Change { name, value }
}

pub const PAPER: Preset = Preset {
    name: "paper",
    description: "the behaviors as the paper's Tables 1-3 give them (the reproduction)",
    steps: &[],
};

/// Obstacle avoidance's zone halved in both planes: critic 0 beyond 2 m, −1 beyond 1.25 m, −3
/// within; activation clamp((2 − d)/0.75, 0, 1). Vertically it lies above the reflex's backstop
/// of 1.25 m (step 3), so the learned vertical avoidance acts.
const OA_ZONE: &[Change] = &[
    ch("oa_h_critic_far", 2.0),
    ch("oa_h_critic_near", 1.25),
    ch("oa_h_act_range", 2.0),
    ch("oa_h_act_span", 0.75),
    ch("oa_v_critic_far", 2.0),
    ch("oa_v_critic_near", 1.25),
    ch("oa_v_act_range", 2.0),
    ch("oa_v_act_span", 0.75),
];

/// Target following looks further ahead: γ 0.7, λ 0.8 in both planes.
const TF_HORIZON: &[Change] = &[
    ch("tf_h_gamma", 0.7),
    ch("tf_h_lambda", 0.8),
    ch("tf_v_gamma", 0.7),
    ch("tf_v_lambda", 0.8),
];

/// The safety reflex above obstacle avoidance ([`crate::guard`]): full astern from 1.2 m ahead
/// (full at 0.8 m); stop and turn away from 0.6 m to a side (full at 0.4 m, `guard_side_span`
/// 0.2); full up from 1.25 m above what the down sonar sees (full at 0.75 m, `guard_down_span`
/// 0.5), a backstop below the learned vertical avoidance's 2 m zone (step 1).
const GUARD: &[Change] = &[
    ch("guard_range", 1.2),
    ch("guard_span", 0.4),
    ch("guard_side_range", 0.6),
    ch("guard_down_range", 1.25),
];

/// Target recovery's directed search ([`crate::recovery::Directed`]).
const RECOVERY_SEARCH: &[Change] = &[ch("recovery_search", 1.0)];

/// The reflex remembers echoes for 30 iterations and stops going astern into them
/// ([`crate::guard`], astern from memory).
const GUARD_MEMORY: &[Change] = &[ch("guard_memory", 30.0)];

/// The reflex's side rule backs off at half speed while it turns away, when the lane astern is
/// clear ([`crate::guard`], backing off).
const GUARD_SIDE_ASTERN: &[Change] = &[ch("guard_side_astern", 0.5)];

/// Every learner's α decays linearly to a tenth of its value over the first 80,000 iterations
/// (then stays there): the learning-rate schedule of [`crate::controller::Config`], for the
/// paper's episode of 100,000 iterations (a longer episode wants a longer schedule).
const ALPHA_DECAY: &[Change] = &[ch("alpha_end", 0.1), ch("alpha_iterations", 80_000.0)];

/// Target following keeps the target 2.5 m ahead instead of Table 2's 4 m.
const TF_CLOSER: &[Change] = &[ch("tf_h_desired_x", 2.5)];

pub const MISSION: Preset = Preset {
    name: "mission",
    description: "the configuration that carries out the mission, found by measurement",
    steps: &[
        Step {
            label: "OA zone halved",
            reason: "in the paper's 4-6 m band OA's reward is 0 for every action while its activation reaches 2/3: it takes control where it has nothing to learn and the target is lost; vertically the halved zone lies above the reflex's 1.25 m backstop, so the learned vertical avoidance acts (with the reflex's former 3 m down rule it never did: 100 % Null Q; a 3 m zone took the vertical plane from target following in pools whose target passes 2 m above the bottom)",
            changes: OA_ZONE,
        },
        Step {
            label: "TF gamma 0.7, lambda 0.8",
            reason: "with gamma 0.3 target following sees the loss of the target one step ahead only and had not learned to turn towards it after 100,000 iterations",
            changes: TF_HORIZON,
        },
        Step {
            label: "safety reflex",
            reason: "the learned OA, greedy on Q tables that start at 0, still tries untried actions next to obstacles late in an episode (full ahead with an obstacle 0.7 m dead ahead, a turn towards a wall 0.2 m abeam), and target following backs into what the sonars do not see; the reflex overrides them only where a collision is imminent (vertically below 1.25 m, a backstop under the learned avoidance's 2 m zone)",
            changes: GUARD,
        },
        Step {
            label: "directed recovery search",
            reason: "most of the time out of view in the episodes below 90 % was spent in recoveries of more than 10 iterations with the target outside the field of view: the count-based search took a spin cancelled by obstacle avoidance for a whole turn and then advanced on circles that drifted into walls and corners while the target was beyond the camera's 20 m range or behind a pillar; the directed search measures the turn by the applied yaw-rate set-points, changes the spin's direction when obstacle avoidance turns the other way, and then heads for the bearing of the last sighting",
            changes: RECOVERY_SEARCH,
        },
        Step {
            label: "reflex memory astern",
            reason: "the late collisions left were on the blind stern quarters: target following backed for 3-6 iterations into a pillar that no beam saw then, which the stern or a side beam had seen 4-15 iterations before, until obstacle avoidance or the vehicle's turn took it out of the beams; the reflex remembers the echoes of the last 30 iterations, dead-reckoned from the set-points, and when the rest of the hierarchy proposes to go astern into one of them it stops the astern motion and keeps the turn",
            changes: GUARD_MEMORY,
        },
        Step {
            label: "reflex backs off at a side",
            reason: "most late collisions left were creeping contacts on a quarter while the reflex's side rule had full control: sway is not actuated, and turning away while still going ahead makes the Coriolis sway carry the hull towards the obstacle; backing at half speed while turning away reverses it, whenever the stern sonar and the remembered echoes show the lane astern clear for 1.5 m",
            changes: GUARD_SIDE_ASTERN,
        },
        Step {
            label: "learning rate decays",
            reason: "with a constant alpha the tables never settle: late in an episode the share of iterations with the target in view moved by 5-10 points from one block of 10,000 to the next, as greedy choices between actions whose Q values differed by less than their fluctuation changed, and whether an episode's last 10,000 iterations met the goal was largely a draw; every learner's alpha decays linearly to a tenth over the first 80,000 iterations of the 100,000-iteration episode, so the tables average over more experience and the greedy policy holds",
            changes: ALPHA_DECAY,
        },
        Step {
            label: "TF keeps 2.5 m behind",
            reason: "4 m behind the target the vehicle cuts inside the turns of the target's path (a follower's pursuit curve is tighter than the path it follows): in pools with a pillar inside a turn it meets the pillar, obstacle avoidance backs it away and the pillar hides the target; 2.5 m keeps the vehicle nearer the target's own path, where the line of sight stays clear",
            changes: TF_CLOSER,
        },
    ],
};

/// Every preset.
pub const PRESETS: [&Preset; 2] = [&PAPER, &MISSION];

impl Preset {
    /// The preset called `name`.
    #[must_use]
    pub fn named(name: &str) -> Option<&'static Preset> {
        PRESETS.iter().copied().find(|p| p.name == name)
    }

    /// Every change of the preset, in step order.
    pub fn changes(&self) -> impl Iterator<Item = &'static Change> {
        self.steps.iter().flat_map(|s| s.changes.iter())
    }

    /// The configuration of the preset (on the paper's defaults).
    pub fn config(&self) -> Result<Config, PresetError> {
        let mut c = Config::default();
        self.apply(&mut c)?;
        Ok(c)
    }

    /// Apply the preset's changes to `c`.
    pub fn apply(&self, c: &mut Config) -> Result<(), PresetError> {
        for change in self.changes() {
            params::set(c, change.name, change.value)?;
        }
        Ok(c.validate()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params;

    #[test]
    fn paper_is_the_default_configuration() {
        assert_eq!(PAPER.config().unwrap(), Config::default());
        assert_eq!(PAPER.changes().count(), 0);
    }

    #[test]
    fn mission_names_real_parameters_and_changes_each_once() {
        let c = MISSION.config().unwrap();
        let mut names: Vec<&str> = MISSION.changes().map(|ch| ch.name).collect();
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n, "a parameter changed twice");
        for ch in MISSION.changes() {
            let get = |c: &Config| match (params::real(ch.name), params::int(ch.name)) {
                (Some(p), _) => (p.get)(c),
                (None, Some(p)) => f64::from((p.get)(c)),
                (None, None) => panic!("{} is no parameter", ch.name),
            };
            assert_eq!(get(&c), ch.value, "{}", ch.name);
            assert_ne!(
                get(&Config::default()),
                ch.value,
                "{} is no change",
                ch.name
            );
        }
        // The values the closing note and the ablation describe.
        assert_eq!(c.defs[0].critic.steps(), &[(2.0, 0.0), (1.25, -1.0)]);
        assert_eq!(c.defs[1].critic.steps(), &[(2.0, 0.0), (1.25, -1.0)]);
        assert_eq!((c.learners[2].gamma, c.learners[3].lambda), (0.7, 0.8));
        assert_eq!(
            (c.guard.range, c.guard.side_range, c.guard.down_range),
            (1.2, 0.6, 1.25)
        );
        assert!(c.recovery_directed);
        assert_eq!(c.guard.memory, 30);
        assert_eq!((c.guard.side_astern, c.guard.side_clear), (0.5, 1.5));
        assert_eq!((c.alpha_end, c.alpha_iterations), (0.1, 80_000));
        assert_eq!(c.defs[2].desired, [2.5, 0.0, 0.0]);
        assert_eq!(c.epsilon, 0.0);
    }

    #[test]
    fn presets_are_found_by_name() {
        assert_eq!(Preset::named("mission").unwrap().name, "mission");
        assert!(Preset::named("best").is_none());
    }
}
