//! The four learned behaviors of the paper's Tables 1 and 2, written as data.
//!
//! [`PAPER`] holds the definitions as the paper gives them; the controller's configuration
//! holds a copy whose numbers (ranges, critic thresholds, activation range and span, the sonar
//! range OA uses) are FMU parameters ([`crate::params`]). Bin counts and action sets are the
//! shape of the tables and stay as the paper gives them.
//!
//! Each [`LearnerDef`] says what it perceives, how the perception is coded into a state, which
//! set-points its actions drive and with which values, its critic (reward) thresholds and its
//! activation rule. The controller is written against these definitions only; no other file
//! holds a bin count, a range, an action value or a reward threshold.
//!
//! Readings made where the paper is terse (also in `documentation/index.html`):
//! - bins are equal-width over the stated range, values outside fall into the edge bin
//!   ([`crate::coding::Bins`]);
//! - OA-h codes X as the body-X of the nearest echo among the fore/aft sonars (0°, ±40°, 180°)
//!   and Y as the body-Y of the nearest echo among the lateral ones (±40°, ±90°); a coordinate
//!   without an echo falls into its upper edge bin ([`OaCoding::Split`], SPEC §3). The reward and
//!   the activation use `d`, the range of the nearest echo among all six. The earlier reading,
//!   both coordinates of the single nearest echo (no echo: (6, 0) m), is [`OaCoding::Nearest`];
//! - an obstacle-avoidance learner counts a sonar reading at or beyond its `echo_range` as no
//!   echo (the paper: the sonars' 6 m);
//! - OA-v activation is `clamp((6 − Z)/3, 0, 1)` like its horizontal twin (the paper prints
//!   `Z/3`, which contradicts "proportional to the proximity of obstacles");
//! - TF-h's critic distance is that of the target from the desired position (4, 0, 0) in the
//!   horizontal plane, `√((X − 4)² + Y²)`; TF-v's critic is on `|Z|`;
//! - when the target is not visible the camera gives no position (the inputs read 0): target
//!   following's critic then gives its worst reward (−7, the target is beyond every threshold)
//!   and the transition into "lost" ends the learner's experience: its control level is 0 from
//!   then on, so it neither acts nor learns until the target is seen again. The update of that
//!   transition bootstraps from the value of staying lost, the worst reward at every step,
//!   `V(lost) = worst / (1 − γ)` ([`LearnerDef::lost_value`]; 0 for γ = 1, where the sum
//!   diverges and the transition is taken as terminal). With `V(lost) = 0` instead, losing the
//!   target (−7 once) was worth more than following it far away (−5 or −7 at every step:
//!   −7.1 or −10 with γ = 0.3), and the learner was rewarded for letting the target go;
//! - angles are coded in degrees; `yaw = atan2(Y, X)`, `pitch = atan2(Z, X)`;
//! - an action index is mixed radix over the action variables in the order listed (u before
//!   r), a state index likewise over the state variables (X before Y / yaw).

use crate::coding::{mixed_index, Bins};
use crate::error::ParamError;
use crate::sensors::{Sensors, SONAR_MAX_RANGE};

/// The desired position of the target in the body frame (m), Table 2.
pub const TARGET_DESIRED: [f64; 3] = [4.0, 0.0, 0.0];

/// Which coordination plane a learner answers in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plane {
    /// Set-points (u, r).
    Horizontal,
    /// Set-point w.
    Vertical,
}

/// A normalized set-point of the vehicle's velocity controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setpoint {
    U,
    W,
    R,
}

/// How obstacle avoidance codes the six horizontal sonars into (X, Y) (FMU parameter
/// `oa_h_coding`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OaCoding {
    /// X = body-X of the nearest echo among the fore/aft sonars (0°, ±40°, 180°), Y = body-Y of
    /// the nearest echo among the lateral ones (±40°, ±90°); a coordinate without an echo is in
    /// its upper edge bin (code 0, SPEC §3).
    #[default]
    Split,
    /// Both coordinates of the single nearest echo; no echo is (6, 0) m (code 1, the earlier
    /// reading: (X, Y) can only lie on the six sonar bearings).
    Nearest,
}

impl OaCoding {
    /// From the FMI Integer code.
    pub fn from_code(code: i32) -> Result<Self, ParamError> {
        match code {
            0 => Ok(Self::Split),
            1 => Ok(Self::Nearest),
            _ => Err(ParamError::Code {
                name: "oa_h_coding",
                expected: "0 (fore/aft X, lateral Y) or 1 (single nearest echo)",
                value: code,
            }),
        }
    }

    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            Self::Split => 0,
            Self::Nearest => 1,
        }
    }
}

/// What a learner perceives: the quantities coded into its state, judged by its critic and
/// driving its activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Percept {
    /// State (X, Y) of the horizontal echoes ([`OaCoding`]); critic and activation on the range
    /// `d` of the nearest of the six.
    Echoes(OaCoding),
    /// State Z = the down sonar's range; critic and activation on Z.
    DownSonar,
    /// State (X, yaw = atan2(Y, X) in °) of the target; critic on the horizontal distance from
    /// [`TARGET_DESIRED`]; activation from visibility.
    TargetHorizontal,
    /// State pitch = atan2(Z, X) in ° of the target; critic on |Z − Z_desired|; activation
    /// from visibility.
    TargetVertical,
}

/// One coded state variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateVar {
    pub name: &'static str,
    pub unit: &'static str,
    pub bins: Bins,
}

/// One action variable: the set-point it drives and its discrete values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionVar {
    pub setpoint: Setpoint,
    pub values: &'static [f64],
}

/// Most reward steps a critic has.
pub const MAX_CRITIC_STEPS: usize = 3;

/// Reward rule: the first `(threshold, reward)` of [`Critic::steps`] with
/// `quantity > threshold` gives the reward, else `otherwise`. Thresholds decrease.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Critic {
    step: [(f64, f64); MAX_CRITIC_STEPS],
    n: usize,
    pub otherwise: f64,
}

impl Critic {
    /// A critic of up to [`MAX_CRITIC_STEPS`] steps (more are a programming error).
    #[must_use]
    pub const fn new(steps: &[(f64, f64)], otherwise: f64) -> Self {
        assert!(steps.len() <= MAX_CRITIC_STEPS);
        let mut step = [(0.0, 0.0); MAX_CRITIC_STEPS];
        let mut i = 0;
        while i < steps.len() {
            step[i] = steps[i];
            i += 1;
        }
        Self {
            step,
            n: steps.len(),
            otherwise,
        }
    }

    #[must_use]
    pub fn steps(&self) -> &[(f64, f64)] {
        &self.step[..self.n]
    }

    /// The threshold of step `i` (a parameter; see [`crate::params`]).
    pub fn threshold_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.step[..self.n][i].0
    }

    /// The lowest reward the critic gives.
    #[must_use]
    pub fn worst(&self) -> f64 {
        self.steps()
            .iter()
            .map(|&(_, r)| r)
            .fold(self.otherwise, f64::min)
    }

    #[must_use]
    pub fn reward(&self, quantity: f64) -> f64 {
        self.steps()
            .iter()
            .find(|&&(threshold, _)| quantity > threshold)
            .map_or(self.otherwise, |&(_, r)| r)
    }
}

/// A proximity activation, obstacle avoidance's: `clamp((range − quantity)/span, 0, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// The range (m) below which the activation is above 0.
    pub range: f64,
    /// The activation reaches 1 at `range − span` (m).
    pub span: f64,
}

impl Proximity {
    /// The activation at `quantity` (0 for no reading, an infinite one).
    #[must_use]
    pub fn level(self, quantity: f64) -> f64 {
        if quantity.is_finite() {
            ((self.range - quantity) / self.span).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// Activation rule: a sonar percept ([`Percept::Echoes`], [`Percept::DownSonar`]) has a
/// [`Proximity`], a target percept the visibility rule ([`Config::validate`] refuses a
/// definition whose rule is not its percept's).
///
/// [`Config::validate`]: crate::Config::validate
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    /// Proportional to the proximity of obstacles.
    Proximity(Proximity),
    /// 1 when the target is visible, else 0.
    TargetVisible,
}

impl Activation {
    /// The proximity rule, if this is one.
    #[must_use]
    pub fn proximity(self) -> Option<Proximity> {
        match self {
            Self::Proximity(p) => Some(p),
            Self::TargetVisible => None,
        }
    }

    /// The proximity rule to edit, if this is one.
    pub fn proximity_mut(&mut self) -> Option<&mut Proximity> {
        match self {
            Self::Proximity(p) => Some(p),
            Self::TargetVisible => None,
        }
    }
}

impl Percept {
    /// Whether the percept is a sonar's (its activation a [`Proximity`]), not the target's.
    #[must_use]
    pub fn is_sonar(self) -> bool {
        matches!(self, Self::Echoes(_) | Self::DownSonar)
    }
}

/// One learned behavior in one plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearnerDef {
    /// Prefix of its FMI variables and its name in table files: `oa_h`, `oa_v`, `tf_h`, `tf_v`.
    pub name: &'static str,
    pub title: &'static str,
    pub plane: Plane,
    pub percept: Percept,
    /// The coded state variables; the first [`LearnerDef::dims`] are used.
    pub vars: [StateVar; 2],
    pub dims: usize,
    pub actions: &'static [ActionVar],
    pub critic: Critic,
    pub activation: Activation,
    /// Sonar percepts: a reading at or beyond this range (m) is no echo.
    pub echo_range: f64,
    /// Target percepts: the desired position of the target in the body frame (m) that the
    /// critic measures the distance from; Table 2's [`TARGET_DESIRED`].
    pub desired: [f64; 3],
}

/// The result of perceiving the sensors through one learner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    pub state: usize,
    /// The critic's reward for being here (the reward of the previous action).
    pub reward: f64,
    pub activation: f64,
    /// The percept is gone (target following without a visible target): the reward is the
    /// critic's worst and the transition into this observation ends the learner's episode.
    pub lost: bool,
}

/// A learner's chosen action as set-point values (only those of its plane are meaningful).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActionValue {
    pub u: f64,
    pub w: f64,
    pub r: f64,
}

const OA_SPEEDS: &[f64] = &[-1.0, -0.5, 0.0, 0.5, 1.0];
const OA_HEAVE: &[f64] = &[-1.0, -0.6, -0.3, 0.0, 0.3, 0.6, 1.0];
const TF_SURGE: &[f64] = &[-1.0, -0.5, 0.0, 0.5, 1.0];
const TF_YAW: &[f64] = &[-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0];
const TF_HEAVE: &[f64] = &[-1.0, -0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0];

const OA_CRITIC: Critic = Critic::new(&[(4.0, 0.0), (2.5, -1.0)], -3.0);
const TF_CRITIC: Critic = Critic::new(&[(9.0, -7.0), (5.0, -5.0), (1.0, -3.0)], 0.0);
const OA_ACTIVATION: Activation = Activation::Proximity(Proximity {
    range: SONAR_MAX_RANGE,
    span: 3.0,
});
const UNUSED: StateVar = StateVar {
    name: "",
    unit: "",
    bins: Bins::new(1, 0.0, 1.0),
};

/// Obstacle avoidance, horizontal (Table 1): 143 states × 25 actions = 3575.
pub const OA_H: LearnerDef = LearnerDef {
    name: "oa_h",
    title: "obstacle avoidance, horizontal",
    plane: Plane::Horizontal,
    percept: Percept::Echoes(OaCoding::Split),
    vars: [
        StateVar {
            name: "X",
            unit: "m",
            bins: Bins::new(13, -6.0, 6.0),
        },
        StateVar {
            name: "Y",
            unit: "m",
            bins: Bins::new(11, -5.0, 5.0),
        },
    ],
    dims: 2,
    actions: &[
        ActionVar {
            setpoint: Setpoint::U,
            values: OA_SPEEDS,
        },
        ActionVar {
            setpoint: Setpoint::R,
            values: OA_SPEEDS,
        },
    ],
    critic: OA_CRITIC,
    activation: OA_ACTIVATION,
    echo_range: SONAR_MAX_RANGE,
    desired: TARGET_DESIRED,
};

/// Obstacle avoidance, vertical (Table 1): 13 states × 7 actions = 91.
pub const OA_V: LearnerDef = LearnerDef {
    name: "oa_v",
    title: "obstacle avoidance, vertical",
    plane: Plane::Vertical,
    percept: Percept::DownSonar,
    vars: [
        StateVar {
            name: "Z",
            unit: "m",
            bins: Bins::new(13, 0.0, 6.0),
        },
        UNUSED,
    ],
    dims: 1,
    actions: &[ActionVar {
        setpoint: Setpoint::W,
        values: OA_HEAVE,
    }],
    critic: OA_CRITIC,
    activation: OA_ACTIVATION,
    echo_range: SONAR_MAX_RANGE,
    desired: TARGET_DESIRED,
};

/// Target following, horizontal (Table 2): 220 states × 45 actions = 9900.
pub const TF_H: LearnerDef = LearnerDef {
    name: "tf_h",
    title: "target following, horizontal",
    plane: Plane::Horizontal,
    percept: Percept::TargetHorizontal,
    vars: [
        StateVar {
            name: "X",
            unit: "m",
            bins: Bins::new(20, 0.0, 20.0),
        },
        StateVar {
            name: "yaw",
            unit: "deg",
            bins: Bins::new(11, -30.0, 30.0),
        },
    ],
    dims: 2,
    actions: &[
        ActionVar {
            setpoint: Setpoint::U,
            values: TF_SURGE,
        },
        ActionVar {
            setpoint: Setpoint::R,
            values: TF_YAW,
        },
    ],
    critic: TF_CRITIC,
    activation: Activation::TargetVisible,
    echo_range: SONAR_MAX_RANGE,
    desired: TARGET_DESIRED,
};

/// Target following, vertical (Table 2): 11 states × 11 actions = 121.
pub const TF_V: LearnerDef = LearnerDef {
    name: "tf_v",
    title: "target following, vertical",
    plane: Plane::Vertical,
    percept: Percept::TargetVertical,
    vars: [
        StateVar {
            name: "pitch",
            unit: "deg",
            bins: Bins::new(11, -22.5, 22.5),
        },
        UNUSED,
    ],
    dims: 1,
    actions: &[ActionVar {
        setpoint: Setpoint::W,
        values: TF_HEAVE,
    }],
    critic: TF_CRITIC,
    activation: Activation::TargetVisible,
    echo_range: SONAR_MAX_RANGE,
    desired: TARGET_DESIRED,
};

/// The four learners as the paper defines them, in the order used everywhere (outputs, table
/// files, RNG use).
pub const PAPER: [LearnerDef; 4] = [OA_H, OA_V, TF_H, TF_V];

/// The four learners as the paper defines them, by reference: names, table shapes and the
/// paper's numbers (a configuration's own numbers are in `Config::defs`).
pub const LEARNERS: [&LearnerDef; 4] = [&OA_H, &OA_V, &TF_H, &TF_V];

impl LearnerDef {
    /// The coded state variables.
    #[must_use]
    pub fn state(&self) -> &[StateVar] {
        &self.vars[..self.dims]
    }

    #[must_use]
    pub fn n_states(&self) -> usize {
        self.state().iter().map(|s| s.bins.n).product()
    }

    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.actions.iter().map(|a| a.values.len()).product()
    }

    #[must_use]
    pub fn table_size(&self) -> usize {
        self.n_states() * self.n_actions()
    }

    /// The state index of raw state values (one per [`LearnerDef::state`] entry).
    #[must_use]
    pub fn state_index(&self, values: &[f64]) -> usize {
        mixed_index(
            self.state()
                .iter()
                .zip(values)
                .map(|(s, &v)| (s.bins.index(v), s.bins.n)),
        )
    }

    /// The set-point values of action `a`.
    #[must_use]
    pub fn action(&self, a: usize) -> ActionValue {
        let mut out = ActionValue::default();
        let mut rest = a;
        for var in self.actions.iter().rev() {
            let n = var.values.len();
            let v = var.values[rest % n];
            rest /= n;
            match var.setpoint {
                Setpoint::U => out.u = v,
                Setpoint::W => out.w = v,
                Setpoint::R => out.r = v,
            }
        }
        out
    }

    /// The raw state values, the critic quantity and the activation of the sensors. A sonar
    /// percept without an echo has quantity +∞ (reward of the farthest step, activation 0).
    #[must_use]
    pub fn perceive(&self, s: &Sensors) -> ([f64; 2], f64, f64) {
        let (state, quantity) = match self.percept {
            Percept::Echoes(coding) => {
                let echoes = s.echoes(self.echo_range);
                match coding {
                    OaCoding::Split => (echoes.split(), echoes.nearest_range()),
                    OaCoding::Nearest => match echoes.nearest() {
                        Some([x, y]) => ([x, y], x.hypot(y)),
                        None => ([SONAR_MAX_RANGE, 0.0], f64::INFINITY),
                    },
                }
            }
            Percept::DownSonar => {
                let z = s.down.max(0.0);
                let z = if z < self.echo_range {
                    z
                } else {
                    f64::INFINITY
                };
                ([z, 0.0], z)
            }
            Percept::TargetHorizontal => {
                let [x, y, _] = s.target;
                (
                    [x, y.atan2(x).to_degrees()],
                    (x - self.desired[0]).hypot(y - self.desired[1]),
                )
            }
            Percept::TargetVertical => {
                let [x, _, z] = s.target;
                ([z.atan2(x).to_degrees(), 0.0], (z - self.desired[2]).abs())
            }
        };
        let activation = match self.activation {
            Activation::Proximity(p) => p.level(quantity),
            Activation::TargetVisible => f64::from(u8::from(s.target_visible)),
        };
        (state, quantity, activation)
    }

    /// The value of the "percept lost" state for discount `gamma`: the critic's worst reward at
    /// every step, `worst / (1 − γ)`; 0 when `γ ≥ 1` (then losing is terminal).
    #[must_use]
    pub fn lost_value(&self, gamma: f64) -> f64 {
        if gamma < 1.0 {
            self.critic.worst() / (1.0 - gamma)
        } else {
            0.0
        }
    }

    /// State index, reward and activation of the sensors.
    #[must_use]
    pub fn observe(&self, s: &Sensors) -> Observation {
        let (values, quantity, activation) = self.perceive(s);
        let lost = self.activation == Activation::TargetVisible && !s.target_visible;
        Observation {
            state: self.state_index(&values[..self.dims]),
            reward: if lost {
                self.critic.worst()
            } else {
                self.critic.reward(quantity)
            },
            activation,
            lost,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_sizes() {
        let sizes: Vec<_> = LEARNERS
            .iter()
            .map(|d| (d.n_states(), d.n_actions(), d.table_size()))
            .collect();
        assert_eq!(
            sizes,
            [(143, 25, 3575), (13, 7, 91), (220, 45, 9900), (11, 11, 121)]
        );
    }

    #[test]
    fn action_decoding() {
        assert_eq!(
            OA_H.action(0),
            ActionValue {
                u: -1.0,
                w: 0.0,
                r: -1.0
            }
        );
        assert_eq!(
            OA_H.action(24),
            ActionValue {
                u: 1.0,
                w: 0.0,
                r: 1.0
            }
        );
        assert_eq!(
            OA_H.action(1),
            ActionValue {
                u: -1.0,
                w: 0.0,
                r: -0.5
            }
        );
        assert_eq!(
            TF_H.action(44),
            ActionValue {
                u: 1.0,
                w: 0.0,
                r: 1.0
            }
        );
        assert_eq!(
            TF_H.action(9 * 2 + 4),
            ActionValue {
                u: 0.0,
                w: 0.0,
                r: 0.0
            }
        );
        assert_eq!(OA_V.action(3).w, 0.0);
        assert_eq!(TF_V.action(10).w, 1.0);
        for d in LEARNERS {
            for a in 0..d.n_actions() {
                let v = d.action(a);
                assert!([v.u, v.w, v.r].iter().all(|x| (-1.0..=1.0).contains(x)));
            }
        }
    }

    fn sensors() -> Sensors {
        Sensors::default()
    }

    /// OA-h with the single-nearest-echo coding (`oa_h_coding` = 1, the earlier reading).
    #[test]
    fn oa_h_nearest_coding_on_edges() {
        let mut def = OA_H;
        def.percept = Percept::Echoes(OaCoding::Nearest);
        let check =
            |sonar: usize, range: f64, want: (usize, usize), reward: f64, activation: f64| {
                let mut s = sensors();
                s.horizontal[sonar] = range;
                let o = def.observe(&s);
                assert_eq!(o.state, want.0 * 11 + want.1, "sonar {sonar} at {range}");
                assert_eq!(o.reward, reward);
                assert!(
                    (o.activation - activation).abs() < 1e-12,
                    "{} vs {activation}",
                    o.activation
                );
            };
        check(0, 0.0, (6, 5), -3.0, 1.0); // touching, straight ahead
        check(0, 5.99, (12, 5), 0.0, 0.01 / 3.0); // X edge bin
        check(5, 5.99, (0, 5), 0.0, 0.01 / 3.0); // astern: X = −5.99 → bin 0
        check(3, 5.5, (6, 10), 0.0, 0.5 / 3.0); // starboard, Y = 5.5 > 5 → edge bin 10
        check(4, 5.5, (6, 0), 0.0, 0.5 / 3.0); // port, Y = −5.5 → edge bin 0
        check(0, 2.5, (9, 5), -3.0, 1.0); // d = 2.5 is not > 2.5
        check(0, 2.6, (9, 5), -1.0, 1.0);
        check(0, 4.0, (10, 5), -1.0, 2.0 / 3.0);
        check(0, 4.1, (10, 5), 0.0, 1.9 / 3.0);
        // No echo at all: (6, 0), reward 0, activation 0.
        let o = def.observe(&sensors());
        assert_eq!((o.state, o.reward, o.activation), (12 * 11 + 5, 0.0, 0.0));
    }

    /// The default OA-h coding on hand-made sonar readings: X from the fore/aft sonars, Y from
    /// the lateral ones, d from all six.
    #[test]
    fn oa_h_split_coding_on_hand_made_readings() {
        let observe = |readings: &[(usize, f64)]| {
            let mut s = sensors();
            for &(k, r) in readings {
                s.horizontal[k] = r;
            }
            let o = OA_H.observe(&s);
            ((o.state / 11, o.state % 11), o.reward, o.activation)
        };
        let c40 = 40f64.to_radians().cos();
        let s40 = 40f64.to_radians().sin();
        // Nothing in range: both coordinates in their upper edge bins; reward 0, activation 0.
        assert_eq!(observe(&[]), ((12, 10), 0.0, 0.0));
        // A wall straight ahead at 2 m (the ±40° beams meet it at 2/cos 40° = 2.61 m): X = 2 m
        // (bin 8); the nearest lateral echo is the +40° one, Y = 2.61·sin 40° = 1.68 m (bin 7).
        let w = 2.0 / c40;
        assert_eq!(observe(&[(0, 2.0), (1, w), (2, w)]), ((8, 7), -3.0, 1.0));
        // A corner: the wall ahead at 3 m, a wall to port at 1.5 m. The −40° beam meets the
        // port wall first, at 1.5/sin 40° = 2.33 m: X = 2.33·cos 40° = 1.79 m (bin 8), Y = −1.5
        // m from the −90° beam (bin 3); d = 1.5 m.
        let port = 1.5 / s40;
        assert_eq!(
            observe(&[(0, 3.0), (2, port), (4, 1.5)]),
            ((8, 3), -3.0, 1.0)
        );
        // The single nearest echo would code the same corner as a wall abeam only, X = 0.
        let mut nearest = OA_H;
        nearest.percept = Percept::Echoes(OaCoding::Nearest);
        let mut s = sensors();
        (s.horizontal[0], s.horizontal[2], s.horizontal[4]) = (3.0, port, 1.5);
        assert_eq!(nearest.observe(&s).state, 6 * 11 + 3);
        // Only a wall astern at 4.5 m: X = −4.5 (bin 1), no lateral echo: Y edge; d = 4.5 m.
        assert_eq!(observe(&[(5, 4.5)]), ((1, 10), 0.0, 0.5));
        // Only a wall abeam to starboard at 2.6 m: X edge, Y = 2.6 (bin 8); reward −1; (6 − 2.6)/3
        // > 1: activation 1.
        assert_eq!(observe(&[(3, 2.6)]), ((12, 8), -1.0, 1.0));
        // A shorter echo range ignores farther readings.
        let mut short = OA_H;
        short.echo_range = 2.0;
        let mut s = sensors();
        s.horizontal[0] = 2.5;
        assert_eq!(short.observe(&s).state, 12 * 11 + 10);
        s.horizontal[0] = 1.5;
        assert_eq!(short.observe(&s).state / 11, 8);
    }

    #[test]
    fn oa_v_coding_on_edges() {
        for (z, bin, reward, act) in [
            (-0.1, 0, -3.0, 1.0),
            (0.0, 0, -3.0, 1.0),
            (2.5, 5, -3.0, 1.0),
            (3.0, 6, -1.0, 1.0),
            (4.5, 9, 0.0, 0.5),
            (6.0, 12, 0.0, 0.0),
            (9.0, 12, 0.0, 0.0),
        ] {
            let mut s = sensors();
            s.down = z;
            let o = OA_V.observe(&s);
            assert_eq!((o.state, o.reward), (bin, reward), "z = {z}");
            assert!((o.activation - act).abs() < 1e-12, "z = {z}");
        }
    }

    #[test]
    fn tf_coding_on_edges() {
        let check = |target: [f64; 3], h: (usize, usize, f64), v: (usize, f64)| {
            let s = Sensors {
                target_visible: true,
                target,
                ..sensors()
            };
            let oh = TF_H.observe(&s);
            let ov = TF_V.observe(&s);
            assert_eq!(
                (oh.state, oh.reward, oh.activation),
                (h.0 * 11 + h.1, h.2, 1.0),
                "{target:?}"
            );
            assert_eq!(
                (ov.state, ov.reward, ov.activation),
                (v.0, v.1, 1.0),
                "{target:?}"
            );
        };
        check([4.0, 0.0, 0.0], (4, 5, 0.0), (5, 0.0)); // at the desired position
        check([4.5, 0.2, -0.3], (4, 5, 0.0), (4, 0.0)); // d = 0.54: reward 0
        check([25.0, 0.0, 0.0], (19, 5, -7.0), (5, 0.0)); // beyond 20 m → edge bin
        check([-1.0, 0.0, 0.0], (0, 10, -3.0), (10, 0.0)); // behind: X bin 0, yaw 180° → edge; d = 5 is not > 5
        check([10.0, 10.0, 10.0], (10, 10, -7.0), (10, -7.0)); // yaw 45° → edge, |Z| > 9
        check([10.0, -10.0, -6.0], (10, 0, -7.0), (0, -5.0));
        check([6.0, 0.0, 1.5], (6, 5, -3.0), (8, -3.0)); // pitch 14.0° → bin 8
                                                         // Not visible: activation 0.
        let o = TF_H.observe(&sensors());
        assert_eq!(o.activation, 0.0);
        assert_eq!(TF_V.observe(&sensors()).activation, 0.0);
    }

    #[test]
    fn the_desired_range_moves_target_followings_critic_only() {
        let at = |x: f64| Sensors {
            target_visible: true,
            target: [x, 0.0, 0.0],
            ..sensors()
        };
        let mut near = TF_H;
        near.desired[0] = 2.5;
        // 4 m: d = 1.5 from 2.5 m (reward -3), 0 from Table 2's 4 m; the state is the same
        assert_eq!(near.observe(&at(4.0)).reward, -3.0);
        assert_eq!(TF_H.observe(&at(4.0)).reward, 0.0);
        assert_eq!(near.observe(&at(2.5)).reward, 0.0);
        assert_eq!(near.observe(&at(4.0)).state, TF_H.observe(&at(4.0)).state);
        let mut c = crate::Config::default();
        crate::params::set(&mut c, "tf_h_desired_x", 2.5).unwrap();
        assert_eq!(c.defs[2], near);
        assert!(crate::params::set(&mut c, "tf_h_desired_x", 0.0).is_err());
    }

    #[test]
    fn critic_thresholds_are_strict() {
        assert_eq!(TF_CRITIC.reward(9.0), -5.0);
        assert_eq!(TF_CRITIC.reward(9.000001), -7.0);
        assert_eq!(TF_CRITIC.reward(5.0), -3.0);
        assert_eq!(TF_CRITIC.reward(1.0), 0.0);
        assert_eq!(OA_CRITIC.reward(4.0), -1.0);
    }
}
