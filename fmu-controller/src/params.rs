//! Every number of the controller's configuration, declared once: name, unit, domain,
//! description and where it lives in [`Config`].
//!
//! The FMU face makes one FMI parameter of each entry, the configuration is serialized and
//! validated by walking the tables, and the presets ([`crate::presets`]) name entries of them.
//! The paper's value of a parameter is its value in `Config::default()`.

use crate::codec::{reader, Reader, StateError, Writer};
use crate::config::Config;
use crate::coordination::Coordination;
pub use crate::error::{ConfigError, ParamError};
use crate::learners::{OaCoding, Percept, Proximity};

/// The values a Real parameter may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// [0, 1].
    Unit,
    /// [0, 1).
    UnitOpen,
    /// [0, ∞), finite.
    NonNegative,
    /// (0, ∞), finite.
    Positive,
    /// Any finite number.
    Finite,
}

impl Domain {
    #[must_use]
    pub fn contains(self, v: f64) -> bool {
        match self {
            Self::Unit => (0.0..=1.0).contains(&v),
            Self::UnitOpen => (0.0..1.0).contains(&v),
            Self::NonNegative => v >= 0.0 && v.is_finite(),
            Self::Positive => v > 0.0 && v.is_finite(),
            Self::Finite => v.is_finite(),
        }
    }

    #[must_use]
    pub fn text(self) -> &'static str {
        match self {
            Self::Unit => "[0, 1]",
            Self::UnitOpen => "[0, 1)",
            Self::NonNegative => "[0, ∞)",
            Self::Positive => "(0, ∞)",
            Self::Finite => "the finite numbers",
        }
    }

    /// The FMI `min`/`max` attributes of the domain.
    #[must_use]
    pub fn bounds(self) -> (Option<f64>, Option<f64>) {
        match self {
            Self::Unit => (Some(0.0), Some(1.0)),
            Self::UnitOpen | Self::NonNegative | Self::Positive => (Some(0.0), None),
            Self::Finite => (None, None),
        }
    }
}

/// One Real parameter.
#[derive(Clone, Copy, Debug)]
pub struct RealParam {
    pub name: &'static str,
    pub unit: Option<&'static str>,
    pub domain: Domain,
    pub description: &'static str,
    pub get: fn(&Config) -> f64,
    pub set: fn(&mut Config, f64),
}

/// One Integer parameter; `set` checks the value.
#[derive(Clone, Copy, Debug)]
pub struct IntParam {
    pub name: &'static str,
    pub min: i32,
    pub max: i32,
    pub description: &'static str,
    pub get: fn(&Config) -> i32,
    pub set: fn(&mut Config, i32) -> Result<(), ParamError>,
}

macro_rules! real {
    ($name:expr, $unit:expr, $domain:ident, $desc:expr, |$c:ident| $place:expr) => {
        RealParam {
            name: $name,
            unit: $unit,
            domain: Domain::$domain,
            description: $desc,
            get: |$c: &Config| $place,
            set: |$c: &mut Config, v: f64| $place = v,
        }
    };
}

/// Threshold `$k` of learner `$i`'s critic (m).
macro_rules! threshold {
    ($i:literal, $k:literal, $name:expr, $desc:expr) => {
        RealParam {
            name: $name,
            unit: Some("m"),
            domain: Domain::NonNegative,
            description: $desc,
            get: |c| c.defs[$i].critic.steps()[$k].0,
            set: |c, v| *c.defs[$i].critic.threshold_mut($k) = v,
        }
    };
}

/// The proximity activation of learner `i`; a definition with another rule has none (NaN, which
/// no domain holds: [`Config::validate`] refuses the definition first).
fn proximity_of(c: &Config, i: usize) -> Proximity {
    c.defs[i].activation.proximity().unwrap_or(Proximity {
        range: f64::NAN,
        span: f64::NAN,
    })
}

/// Set a field of learner `i`'s proximity activation; a definition with another rule has none
/// to set ([`Config::validate`] refuses it).
fn set_proximity(c: &mut Config, i: usize, set: impl FnOnce(&mut Proximity)) {
    if let Some(p) = c.defs[i].activation.proximity_mut() {
        set(p);
    }
}

macro_rules! learner_q {
    ($i:literal, $p:literal, $what:literal) => {
        [
            real!(
                concat!($p, "_lambda"),
                None,
                Unit,
                concat!($what, ": trace decay λ"),
                |c| c.learners[$i].lambda
            ),
            real!(
                concat!($p, "_gamma"),
                None,
                Unit,
                concat!($what, ": discount γ"),
                |c| c.learners[$i].gamma
            ),
            real!(
                concat!($p, "_alpha"),
                None,
                Unit,
                concat!($what, ": learning rate α (scaled by the control level)"),
                |c| c.learners[$i].alpha
            ),
        ]
    };
}

macro_rules! bins_range {
    ($i:literal, $v:literal, $p:literal, $unit:literal, $what:literal) => {
        [
            real!(
                concat!($p, "_min"),
                Some($unit),
                Finite,
                concat!(
                    $what,
                    ": lower end of the binned range (values below fall into the first bin)"
                ),
                |c| c.defs[$i].vars[$v].bins.lo
            ),
            real!(
                concat!($p, "_max"),
                Some($unit),
                Finite,
                concat!(
                    $what,
                    ": upper end of the binned range (values above fall into the last bin)"
                ),
                |c| c.defs[$i].vars[$v].bins.hi
            ),
        ]
    };
}

macro_rules! oa_zone {
    ($i:literal, $p:literal, $what:literal, $q:literal) => {
        [
            RealParam {
                name: concat!($p, "_act_range"),
                unit: Some("m"),
                domain: Domain::Positive,
                description: concat!(
                    $what,
                    ": activation range: activation = clamp((range − ",
                    $q,
                    ") / span, 0, 1)"
                ),
                get: |c| proximity_of(c, $i).range,
                set: |c, v| set_proximity(c, $i, |p| p.range = v),
            },
            RealParam {
                name: concat!($p, "_act_span"),
                unit: Some("m"),
                domain: Domain::Positive,
                description: concat!(
                    $what,
                    ": activation span: the activation reaches 1 at range − span"
                ),
                get: |c| proximity_of(c, $i).span,
                set: |c, v| set_proximity(c, $i, |p| p.span = v),
            },
            threshold!(
                $i,
                0,
                concat!($p, "_critic_far"),
                concat!($what, ": reward 0 beyond this distance")
            ),
            threshold!(
                $i,
                1,
                concat!($p, "_critic_near"),
                concat!(
                    $what,
                    ": reward −1 beyond this distance (up to critic_far), −3 within it"
                )
            ),
            real!(
                concat!($p, "_echo_range"),
                Some("m"),
                Positive,
                concat!(
                    $what,
                    ": sonar readings at or beyond this range are no echo"
                ),
                |c| c.defs[$i].echo_range
            ),
        ]
    };
}

macro_rules! tf_critic {
    ($i:literal, $p:literal, $what:literal) => {
        [
            threshold!(
                $i,
                0,
                concat!($p, "_critic_far"),
                concat!($what, ": reward −7 beyond this distance")
            ),
            threshold!(
                $i,
                1,
                concat!($p, "_critic_mid"),
                concat!($what, ": reward −5 beyond this distance (up to critic_far)")
            ),
            threshold!(
                $i,
                2,
                concat!($p, "_critic_near"),
                concat!(
                    $what,
                    ": reward −3 beyond this distance (up to critic_mid), 0 within it"
                )
            ),
        ]
    };
}

const fn flatten<const N: usize>(groups: &[&[RealParam]]) -> [RealParam; N] {
    let mut out = [groups[0][0]; N];
    let (mut g, mut k) = (0, 0);
    while g < groups.len() {
        let mut i = 0;
        while i < groups[g].len() {
            out[k] = groups[g][i];
            k += 1;
            i += 1;
        }
        g += 1;
    }
    assert!(k == N, "REAL_PARAMS: wrong count");
    out
}

const GENERAL: [RealParam; 10] = [
    real!(
        "dominance_k",
        None,
        NonNegative,
        "Dominance exponent k of the hybrid nodes",
        |c| c.dominance_k
    ),
    real!(
        "epsilon",
        None,
        Unit,
        "Probability of a random action (ε-greedy) at the first iteration",
        |c| c.epsilon
    ),
    real!(
        "epsilon_end",
        None,
        Unit,
        "ε after epsilon_iterations iterations (linear schedule from epsilon); unused when epsilon_iterations = 0",
        |c| c.epsilon_end
    ),
    real!(
        "trace_cutoff",
        None,
        UnitOpen,
        "Eligibility traces at or below this are dropped (< 1)",
        |c| c.trace_cutoff
    ),
    real!(
        "guard_range",
        Some("m"),
        NonNegative,
        "Safety reflex (preprogrammed, above obstacle avoidance): full astern (ahead) when the prow (stern) sonar's echo is nearer than this; 0 = off",
        |c| c.guard.range
    ),
    real!(
        "guard_span",
        Some("m"),
        Positive,
        "Safety reflex, horizontal: its activation rises from 0 at guard_range to 1 at guard_range − guard_span",
        |c| c.guard.span
    ),
    real!(
        "guard_side_range",
        Some("m"),
        NonNegative,
        "Safety reflex, sides: stop and turn away when the nearest echo to port (−40°, −90°) or starboard (+40°, +90°) is nearer than this; 0 = off",
        |c| c.guard.side_range
    ),
    real!(
        "guard_side_span",
        Some("m"),
        Positive,
        "Safety reflex, sides: its activation rises from 0 at guard_side_range to 1 at guard_side_range − guard_side_span",
        |c| c.guard.side_span
    ),
    real!(
        "guard_down_range",
        Some("m"),
        NonNegative,
        "Safety reflex, vertical: full up when the down sonar reads less than this; 0 = off",
        |c| c.guard.down_range
    ),
    real!(
        "guard_down_span",
        Some("m"),
        Positive,
        "Safety reflex, vertical: its activation rises from 0 at guard_down_range to 1 at guard_down_range − guard_down_span",
        |c| c.guard.down_span
    ),
];

const RECOVERY: [RealParam; 5] = [
    real!(
        "recovery_r",
        None,
        Unit,
        "Target recovery: normalized yaw-rate magnitude of the spin",
        |c| c.recovery_r
    ),
    real!(
        "recovery_w",
        None,
        Unit,
        "Target recovery: normalized heave magnitude",
        |c| c.recovery_w
    ),
    real!(
        "recovery_w_distance",
        Some("m"),
        NonNegative,
        "Target recovery: vertical distance per iteration at heave set-point 1; it heaves for ceil(|Z| / (recovery_w * recovery_w_distance)) iterations after a loss, then holds depth",
        |c| c.recovery_w_distance
    ),
    real!(
        "recovery_r_angle",
        Some("rad"),
        NonNegative,
        "Target recovery: yaw angle per iteration at yaw-rate set-point 1; a whole turn of the spin takes ceil(2 pi / (recovery_r * recovery_r_angle)) iterations",
        |c| c.recovery_r_angle
    ),
    real!(
        "recovery_u",
        None,
        Unit,
        "Target recovery: normalized surge set-point after a whole turn without a sighting (search phase)",
        |c| c.recovery_u
    ),
];

/// Parameters added after the first ones, at the end so that earlier value references stay.
const GUARD_MEMORY: [RealParam; 2] = [
    real!(
        "guard_memory_width",
        Some("m"),
        Positive,
        "Safety reflex, astern from memory: half-width of the lane astern in which a remembered echo counts as a stern echo at its distance astern",
        |c| c.guard.memory_width
    ),
    real!(
        "guard_memory_step",
        Some("m"),
        NonNegative,
        "Safety reflex, astern from memory: distance the vehicle goes ahead in one iteration at surge set-point 1 (the dead reckoning that moves the remembered echoes; the yaw is recovery_r_angle per iteration at yaw-rate set-point 1)",
        |c| c.guard.memory_step
    ),
];

/// The side rule's backing off (added after the memory, at the end for the same reason).
const GUARD_SIDE_ASTERN: [RealParam; 2] = [
    real!(
        "guard_side_astern",
        None,
        Unit,
        "Safety reflex, sides: normalized surge astern of the side rule's response (stop and turn away) while the lane astern is clear; backing while turning away makes the sway of the turn (the Coriolis term) carry the hull away from the obstacle instead of towards it; 0 = stop",
        |c| c.guard.side_astern
    ),
    real!(
        "guard_side_clear",
        Some("m"),
        NonNegative,
        "Safety reflex, sides: the lane astern counts as clear for guard_side_astern when the stern sonar and every remembered echo in the lane (guard_memory_width) are farther than this",
        |c| c.guard.side_clear
    ),
];

/// The learning-rate schedule (added after the reflex's side rule, at the end for the same
/// reason).
const ALPHA_SCHEDULE: [RealParam; 1] = [real!(
    "alpha_end",
    None,
    Unit,
    "Learning-rate factor at the end of the schedule: every learner's α goes linearly from its value (oa_h_alpha …) to α·alpha_end over the first alpha_iterations iterations and stays there; unused when alpha_iterations = 0",
    |c| c.alpha_end
)];

/// The desired range of the target (added after the learning-rate schedule, at the end).
const TF_DESIRED: [RealParam; 1] = [real!(
    "tf_h_desired_x",
    Some("m"),
    Positive,
    "Target following (h): the desired body-frame X of the target (Table 2: 4 m); the critic measures the distance of the target from (tf_h_desired_x, 0)",
    |c| c.defs[2].desired[0]
)];

/// The dead reckoning's yaw authority (added after the desired range, at the end).
const YAW_AUTHORITY: [RealParam; 4] = [
    real!(
        "yaw_authority_astern",
        None,
        Unit,
        "Dead reckoning (directed search, reflex memory): share of recovery_r_angle the vehicle turns in an iteration at surge set-point -1 (the surge thrust leaves the thrusters less for the turn); linear between the points at surge -1, -0.5, 0 (1), 0.5, 1",
        |c| c.yaw_authority[0]
    ),
    real!(
        "yaw_authority_astern_half",
        None,
        Unit,
        "Dead reckoning: share of recovery_r_angle turned in an iteration at surge set-point -0.5",
        |c| c.yaw_authority[1]
    ),
    real!(
        "yaw_authority_ahead_half",
        None,
        Unit,
        "Dead reckoning: share of recovery_r_angle turned in an iteration at surge set-point 0.5",
        |c| c.yaw_authority[2]
    ),
    real!(
        "yaw_authority_ahead",
        None,
        Unit,
        "Dead reckoning: share of recovery_r_angle turned in an iteration at surge set-point 1",
        |c| c.yaw_authority[3]
    ),
];

/// The value of untried actions in the greedy choice (added after the yaw authority, at the end).
const UNTRIED: [RealParam; 4] = [
    real!(
        "oa_h_untried",
        None,
        Finite,
        "Obstacle avoidance (h): the value the greedy choice gives an action never tried in the state (0, the paper's: untried actions first; below the rewards: known acceptable actions first)",
        |c| c.untried[0]
    ),
    real!(
        "oa_v_untried",
        None,
        Finite,
        "Obstacle avoidance (v): the value the greedy choice gives an action never tried in the state",
        |c| c.untried[1]
    ),
    real!(
        "tf_h_untried",
        None,
        Finite,
        "Target following (h): the value the greedy choice gives an action never tried in the state",
        |c| c.untried[2]
    ),
    real!(
        "tf_v_untried",
        None,
        Finite,
        "Target following (v): the value the greedy choice gives an action never tried in the state",
        |c| c.untried[3]
    ),
];

/// Every Real parameter of the controller, in a fixed order (the FMU's value references and
/// the serialized configuration follow it).
pub static REAL_PARAMS: [RealParam; 69] = flatten(&[
    &GENERAL,
    &learner_q!(0, "oa_h", "Obstacle avoidance (h)"),
    &learner_q!(1, "oa_v", "Obstacle avoidance (v)"),
    &learner_q!(2, "tf_h", "Target following (h)"),
    &learner_q!(3, "tf_v", "Target following (v)"),
    &oa_zone!(0, "oa_h", "Obstacle avoidance (h)", "d"),
    &oa_zone!(1, "oa_v", "Obstacle avoidance (v)", "Z"),
    &tf_critic!(2, "tf_h", "Target following (h)"),
    &tf_critic!(3, "tf_v", "Target following (v)"),
    &bins_range!(0, 0, "oa_h_x", "m", "Obstacle avoidance (h), state X"),
    &bins_range!(0, 1, "oa_h_y", "m", "Obstacle avoidance (h), state Y"),
    &bins_range!(1, 0, "oa_v_z", "m", "Obstacle avoidance (v), state Z"),
    &bins_range!(2, 0, "tf_h_x", "m", "Target following (h), state X"),
    &bins_range!(2, 1, "tf_h_yaw", "deg", "Target following (h), state yaw"),
    &bins_range!(
        3,
        0,
        "tf_v_pitch",
        "deg",
        "Target following (v), state pitch"
    ),
    &RECOVERY,
    &GUARD_MEMORY,
    &GUARD_SIDE_ASTERN,
    &ALPHA_SCHEDULE,
    &TF_DESIRED,
    &YAW_AUTHORITY,
    &UNTRIED,
]);

/// The length of a schedule (`epsilon_iterations`, `alpha_iterations`): a count ≥ 0.
fn iterations(name: &'static str, v: i32) -> Result<u64, ParamError> {
    u64::try_from(v).map_err(|_| ParamError::Code {
        name,
        expected: "≥ 0",
        value: v,
    })
}

/// Every Integer parameter of the controller but `seed` (the face keeps the FMI value).
pub static INT_PARAMS: [IntParam; 8] = [
    IntParam {
        name: "coordination",
        min: 0,
        max: 2,
        description: "Coordinator: 0 hybrid, 1 competitive, 2 cooperative",
        get: |c| c.coordination.code(),
        set: |c, v| {
            c.coordination = Coordination::from_code(v)?;
            Ok(())
        },
    },
    IntParam {
        name: "oa_h_coding",
        min: 0,
        max: 1,
        description: "Obstacle avoidance (h) state coding: 0 X of the nearest fore/aft echo (0°, ±40°, 180°) and Y of the nearest lateral one (±40°, ±90°); 1 both of the single nearest echo",
        get: |c| match c.defs[0].percept {
            Percept::Echoes(coding) => coding.code(),
            // Not a code: `Config::validate` refuses such a definition (ConfigError::Learner),
            // and reading it back as a code fails too.
            _ => -1,
        },
        set: |c, v| {
            c.defs[0].percept = Percept::Echoes(OaCoding::from_code(v)?);
            Ok(())
        },
    },
    IntParam {
        name: "epsilon_iterations",
        min: 0,
        max: i32::MAX,
        description: "Iterations over which ε goes linearly from epsilon to epsilon_end (0 = ε is epsilon throughout)",
        get: |c| i32::try_from(c.epsilon_iterations).unwrap_or(i32::MAX),
        set: |c, v| {
            c.epsilon_iterations = iterations("epsilon_iterations", v)?;
            Ok(())
        },
    },
    IntParam {
        name: "recovery_search",
        min: 0,
        max: 1,
        description: "Target recovery's search: 0 a whole turn counted in iterations, then advance on circles of alternating direction; 1 spin until the applied yaw-rate set-points have covered a whole turn (changing direction when obstacle avoidance turns the other way), then head for the bearing of the last sighting for a whole turn's iterations, and sweep again",
        get: |c| i32::from(c.recovery_directed),
        set: |c, v| {
            c.recovery_directed = match v {
                0 => false,
                1 => true,
                _ => {
                    return Err(ParamError::Code {
                        name: "recovery_search",
                        expected: "0 or 1",
                        value: v,
                    })
                }
            };
            Ok(())
        },
    },
    IntParam {
        name: "guard_memory",
        min: 0,
        max: crate::guard::MAX_MEMORY as i32,
        description: "Safety reflex, astern from memory: iterations an echo is remembered (dead-reckoned in the body frame); when the rest of the hierarchy proposes to go astern, remembered echoes in the lane astern act like stern echoes; 0 = off",
        get: |c| i32::try_from(c.guard.memory).unwrap_or(i32::MAX),
        set: |c, v| {
            c.guard.memory = u32::try_from(v)
                .ok()
                .filter(|&m| m <= crate::guard::MAX_MEMORY)
                .ok_or(ParamError::Range {
                    name: "guard_memory",
                    max: crate::guard::MAX_MEMORY,
                    value: v,
                })?;
            Ok(())
        },
    },
    IntParam {
        name: "alpha_iterations",
        min: 0,
        max: i32::MAX,
        description: "Iterations over which every learner's α goes linearly from its value to α·alpha_end (0 = constant α, the paper's)",
        get: |c| i32::try_from(c.alpha_iterations).unwrap_or(i32::MAX),
        set: |c, v| {
            c.alpha_iterations = iterations("alpha_iterations", v)?;
            Ok(())
        },
    },
    IntParam {
        name: "tf_h_predict",
        min: 0,
        max: 1,
        description: "Target following (h): 0 codes the target seen (the paper's), 1 the target extrapolated one iteration ahead from the last two sightings, p + (p - p_prev) (the bearing's trend); the critic judges the target seen either way",
        get: |c| i32::from(c.tf_h_predict),
        set: |c, v| {
            c.tf_h_predict = match v {
                0 => false,
                1 => true,
                _ => {
                    return Err(ParamError::Code {
                        name: "tf_h_predict",
                        expected: "0 or 1",
                        value: v,
                    })
                }
            };
            Ok(())
        },
    },
    IntParam {
        name: "recovery_pursue",
        min: 0,
        max: 1000,
        description: "Target recovery, with recovery_search = 1: after a loss, first go to where the target was last seen (dead-reckoned from the set-points, guard_memory_step m per iteration at surge 1, recovery_r_angle rad at yaw rate 1) for at most this many iterations or until within 1.5 m of it, then sweep; 0 = no pursuit",
        get: |c| i32::try_from(c.recovery_pursue).unwrap_or(i32::MAX),
        set: |c, v| {
            c.recovery_pursue = u64::try_from(v).ok().filter(|&n| n <= 1000).ok_or(ParamError::Range {
                name: "recovery_pursue",
                max: 1000,
                value: v,
            })?;
            Ok(())
        },
    },
];

/// The Real parameter called `name`.
#[must_use]
pub fn real(name: &str) -> Option<&'static RealParam> {
    REAL_PARAMS.iter().find(|p| p.name == name)
}

/// The Integer parameter called `name`.
#[must_use]
pub fn int(name: &str) -> Option<&'static IntParam> {
    INT_PARAMS.iter().find(|p| p.name == name)
}

/// Sets the parameter `name` (Real or Integer) of `c` to `value`, checking its domain (an
/// Integer parameter takes only whole numbers). The cross checks of `Config::validate` are not
/// made here.
pub fn set(c: &mut Config, name: &str, value: f64) -> Result<(), ParamError> {
    if let Some(p) = real(name) {
        if !p.domain.contains(value) {
            return Err(ParamError::Domain {
                name: name.to_owned(),
                value,
                domain: p.domain.text(),
            });
        }
        (p.set)(c, value);
        Ok(())
    } else if let Some(p) = int(name) {
        if value.fract() != 0.0 || value < f64::from(p.min) || value > f64::from(p.max) {
            return Err(ParamError::NotWhole {
                name: name.to_owned(),
                value,
                min: p.min,
                max: p.max,
            });
        }
        (p.set)(c, value as i32)
    } else {
        Err(ParamError::Unknown(name.to_owned()))
    }
}

/// Walking the configuration by its parameters: bytes and validation.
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
    pub(crate) fn encode(&self, e: &mut Writer) {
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
    /// [`crate::Controller::new`] checks the orderings).
    pub(crate) fn decode(d: &mut Reader<'_>) -> Result<Self, StateError> {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_entry_reads_back_what_it_wrote() {
        let mut names: Vec<&str> = REAL_PARAMS.iter().map(|p| p.name).collect();
        names.extend(INT_PARAMS.iter().map(|p| p.name));
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n, "duplicate parameter names");
        for (k, p) in REAL_PARAMS.iter().enumerate() {
            let mut c = Config::default();
            let before = c;
            let v = 0.123 + k as f64 * 1e-3;
            (p.set)(&mut c, v);
            assert_eq!((p.get)(&c), v, "{}", p.name);
            assert_ne!(c, before, "{} changes nothing", p.name);
            // Every other parameter is unchanged: each entry has its own place.
            for q in REAL_PARAMS.iter().filter(|q| q.name != p.name) {
                assert_eq!(
                    (q.get)(&c).to_bits(),
                    (q.get)(&before).to_bits(),
                    "{} aliases {}",
                    p.name,
                    q.name
                );
            }
        }
    }

    #[test]
    fn paper_values_are_tables_1_to_3() {
        let c = Config::default();
        let get = |n: &str| (real(n).unwrap().get)(&c);
        for (name, want) in [
            ("oa_h_lambda", 0.8),
            ("oa_v_gamma", 0.7),
            ("tf_h_gamma", 0.3),
            ("tf_v_alpha", 0.1),
            ("oa_h_act_range", 6.0),
            ("oa_h_act_span", 3.0),
            ("oa_v_critic_far", 4.0),
            ("oa_h_critic_near", 2.5),
            ("oa_h_echo_range", 6.0),
            ("tf_h_critic_far", 9.0),
            ("tf_v_critic_mid", 5.0),
            ("tf_h_critic_near", 1.0),
            ("oa_h_x_min", -6.0),
            ("oa_h_y_max", 5.0),
            ("tf_h_yaw_min", -30.0),
            ("tf_v_pitch_max", 22.5),
            ("epsilon", 0.0),
        ] {
            assert_eq!(get(name), want, "{name}");
        }
        assert_eq!((int("oa_h_coding").unwrap().get)(&c), 0);
        assert_eq!((int("epsilon_iterations").unwrap().get)(&c), 0);
    }

    #[test]
    fn set_checks_domains_and_names() {
        let mut c = Config::default();
        assert!(set(&mut c, "epsilon", 1.5).is_err());
        assert!(set(&mut c, "oa_h_act_span", 0.0).is_err());
        assert!(set(&mut c, "oa_h_coding", 0.5).is_err());
        assert!(set(&mut c, "oa_h_coding", 2.0).is_err());
        let e = set(&mut c, "no_such", 1.0).unwrap_err();
        assert_eq!(e, ParamError::Unknown("no_such".into()));
        assert_eq!(e.to_string(), "the controller has no parameter 'no_such'");
        set(&mut c, "oa_h_coding", 1.0).unwrap();
        assert_eq!(c.defs[0].percept, Percept::Echoes(OaCoding::Nearest));
        set(&mut c, "tf_h_critic_mid", 4.0).unwrap();
        assert_eq!(c.defs[2].critic.steps()[1], (4.0, -5.0));
    }
}
