//! The thin FMI 2.0 face of the URIS controller: the variable list (declared once, the
//! modelDescription is generated from it), the mapping of variables onto
//! [`fmu_controller::Controller`], and `fmi2::export_fmu!`.
//!
//! Timing: at `fmi2DoStep(t, h)` the controller performs one iteration on the inputs set
//! before the call (the sensors at `t`); the outputs are then the set-points for `[t, t + h]`.
//! The master therefore steps the controller before the vehicle. Between
//! `fmi2ExitInitializationMode` and the first step the set-points are 0.

use std::path::Path;
use std::sync::LazyLock;

use fmi2::state::{Reader, Writer};
use fmi2::{
    Causality as C, DefaultExperiment, Environment, LogLevel, Logger, Model, ModelInfo,
    ModelResult, Start, Unit, ValueReference, VarType, Variability as V, Variable,
};
use fmu_controller::controller::{OA, TF, TR};
use fmu_controller::{params, Config, Controller, Sensors};

/// Value references. Inputs 0–10, outputs 100–134, parameters 200–203, 210– (Integer
/// tables), 300– (Real tables).
pub mod vr {
    use fmi2::ValueReference;
    /// The six horizontal sonars in `fmu_controller::sensors::HORIZONTAL_SONARS` order.
    pub const SONAR_H: ValueReference = 0; // 0..=5
    pub const SONAR_DOWN: ValueReference = 6;
    pub const TARGET_VISIBLE: ValueReference = 7;
    pub const TARGET_X: ValueReference = 8; // 8, 9, 10 = X, Y, Z

    pub const U: ValueReference = 100;
    pub const W: ValueReference = 101;
    pub const R: ValueReference = 102;
    /// act_oa_h, act_oa_v, act_tf_h, act_tf_v, act_tr_h, act_tr_v.
    pub const ACT: ValueReference = 103; // ..=108
    /// cl_oa_h, cl_oa_v, cl_tf_h, cl_tf_v, cl_tr_h, cl_tr_v.
    pub const CL: ValueReference = 109; // ..=114
    /// Per learner (oa_h, oa_v, tf_h, tf_v), 4 apart: reward, avg_reward, null_q, active_share.
    pub const STATS: ValueReference = 115; // ..=130
    /// act_guard_h, act_guard_v, cl_guard_h, cl_guard_v (the safety reflex).
    pub const GUARD: ValueReference = 131; // ..=134

    pub const SEED: ValueReference = 200;
    pub const LEARNING: ValueReference = 201;
    pub const Q_LOAD_FILE: ValueReference = 202;
    pub const Q_SAVE_FILE: ValueReference = 203;
    /// The Integer parameters of `fmu_controller::params::INT_PARAMS`, in order.
    pub const INT_PARAMS: ValueReference = 210;
    pub const COORDINATION: ValueReference = INT_PARAMS;
    /// The Real parameters of `fmu_controller::params::REAL_PARAMS`, in order.
    pub const REAL_PARAMS: ValueReference = 300;

    /// The value reference of the Real parameter `name`.
    #[must_use]
    pub fn real(name: &str) -> Option<ValueReference> {
        let i = fmu_controller::params::REAL_PARAMS
            .iter()
            .position(|p| p.name == name)?;
        Some(REAL_PARAMS + i as ValueReference)
    }

    /// The value reference of the Integer parameter `name` (not `seed`).
    #[must_use]
    pub fn int(name: &str) -> Option<ValueReference> {
        let i = fmu_controller::params::INT_PARAMS
            .iter()
            .position(|p| p.name == name)?;
        Some(INT_PARAMS + i as ValueReference)
    }
}

const fn sonar(name: &'static str, vr: ValueReference, description: &'static str) -> Variable {
    Variable {
        unit: Some("m"),
        ..Variable::new(
            name,
            vr,
            VarType::Real,
            C::Input,
            V::Continuous,
            Start::Real(6.0),
            description,
        )
    }
}

const fn out(name: &'static str, vr: ValueReference, description: &'static str) -> Variable {
    Variable::new(
        name,
        vr,
        VarType::Real,
        C::Output,
        V::Discrete,
        Start::None,
        description,
    )
}

/// The inputs, the outputs and the parameters that are not in the controller's tables.
static FIXED_VARIABLES: &[Variable] = &[
    // Inputs: the sensors at the start of the step.
    sonar(
        "sonar_0",
        vr::SONAR_H,
        "Sonar range at bearing 0° (prow); 6 m = no echo",
    ),
    sonar(
        "sonar_40",
        vr::SONAR_H + 1,
        "Sonar range at bearing +40° (starboard); 6 m = no echo",
    ),
    sonar(
        "sonar_m40",
        vr::SONAR_H + 2,
        "Sonar range at bearing −40° (port); 6 m = no echo",
    ),
    sonar(
        "sonar_90",
        vr::SONAR_H + 3,
        "Sonar range at bearing +90° (starboard); 6 m = no echo",
    ),
    sonar(
        "sonar_m90",
        vr::SONAR_H + 4,
        "Sonar range at bearing −90° (port); 6 m = no echo",
    ),
    sonar(
        "sonar_180",
        vr::SONAR_H + 5,
        "Sonar range at bearing 180° (stern); 6 m = no echo",
    ),
    sonar(
        "sonar_down",
        vr::SONAR_DOWN,
        "Downward sonar range; 6 m = no echo",
    ),
    Variable::new(
        "target_visible",
        vr::TARGET_VISIBLE,
        VarType::Boolean,
        C::Input,
        V::Discrete,
        Start::Boolean(false),
        "The tracking board sees the target",
    ),
    Variable {
        unit: Some("m"),
        ..Variable::new(
            "target_x",
            vr::TARGET_X,
            VarType::Real,
            C::Input,
            V::Continuous,
            Start::Real(0.0),
            "Target X in the body frame (+ ahead)",
        )
    },
    Variable {
        unit: Some("m"),
        ..Variable::new(
            "target_y",
            vr::TARGET_X + 1,
            VarType::Real,
            C::Input,
            V::Continuous,
            Start::Real(0.0),
            "Target Y in the body frame (+ starboard)",
        )
    },
    Variable {
        unit: Some("m"),
        ..Variable::new(
            "target_z",
            vr::TARGET_X + 2,
            VarType::Real,
            C::Input,
            V::Continuous,
            Start::Real(0.0),
            "Target Z in the body frame (+ down)",
        )
    },
    // Outputs.
    out(
        "u_setpoint",
        vr::U,
        "Normalized surge set-point in [−1, 1] for the coming interval",
    ),
    out(
        "w_setpoint",
        vr::W,
        "Normalized heave set-point in [−1, 1] (+ down) for the coming interval",
    ),
    out(
        "r_setpoint",
        vr::R,
        "Normalized yaw-rate set-point in [−1, 1] (+ to starboard) for the coming interval",
    ),
    out(
        "act_oa_h",
        vr::ACT,
        "Activation of obstacle avoidance, horizontal plane",
    ),
    out(
        "act_oa_v",
        vr::ACT + 1,
        "Activation of obstacle avoidance, vertical plane",
    ),
    out(
        "act_tf_h",
        vr::ACT + 2,
        "Activation of target following, horizontal plane",
    ),
    out(
        "act_tf_v",
        vr::ACT + 3,
        "Activation of target following, vertical plane",
    ),
    out(
        "act_tr_h",
        vr::ACT + 4,
        "Activation of target recovery, horizontal plane",
    ),
    out(
        "act_tr_v",
        vr::ACT + 5,
        "Activation of target recovery, vertical plane",
    ),
    out(
        "cl_oa_h",
        vr::CL,
        "Control level of obstacle avoidance, horizontal plane",
    ),
    out(
        "cl_oa_v",
        vr::CL + 1,
        "Control level of obstacle avoidance, vertical plane",
    ),
    out(
        "cl_tf_h",
        vr::CL + 2,
        "Control level of target following, horizontal plane",
    ),
    out(
        "cl_tf_v",
        vr::CL + 3,
        "Control level of target following, vertical plane",
    ),
    out(
        "cl_tr_h",
        vr::CL + 4,
        "Control level of target recovery, horizontal plane",
    ),
    out(
        "cl_tr_v",
        vr::CL + 5,
        "Control level of target recovery, vertical plane",
    ),
    out(
        "oa_h_reward",
        vr::STATS,
        "Obstacle avoidance (h): reward at this step",
    ),
    out(
        "oa_h_avg_reward",
        vr::STATS + 1,
        "Obstacle avoidance (h): average reward of the last 500 active iterations",
    ),
    out(
        "oa_h_null_q",
        vr::STATS + 2,
        "Obstacle avoidance (h): share 0..1 of Q entries never updated",
    ),
    out(
        "oa_h_active_share",
        vr::STATS + 3,
        "Obstacle avoidance (h): share 0..1 of iterations active",
    ),
    out(
        "oa_v_reward",
        vr::STATS + 4,
        "Obstacle avoidance (v): reward at this step",
    ),
    out(
        "oa_v_avg_reward",
        vr::STATS + 5,
        "Obstacle avoidance (v): average reward of the last 500 active iterations",
    ),
    out(
        "oa_v_null_q",
        vr::STATS + 6,
        "Obstacle avoidance (v): share 0..1 of Q entries never updated",
    ),
    out(
        "oa_v_active_share",
        vr::STATS + 7,
        "Obstacle avoidance (v): share 0..1 of iterations active",
    ),
    out(
        "tf_h_reward",
        vr::STATS + 8,
        "Target following (h): reward at this step",
    ),
    out(
        "tf_h_avg_reward",
        vr::STATS + 9,
        "Target following (h): average reward of the last 500 active iterations",
    ),
    out(
        "tf_h_null_q",
        vr::STATS + 10,
        "Target following (h): share 0..1 of Q entries never updated",
    ),
    out(
        "tf_h_active_share",
        vr::STATS + 11,
        "Target following (h): share 0..1 of iterations active",
    ),
    out(
        "tf_v_reward",
        vr::STATS + 12,
        "Target following (v): reward at this step",
    ),
    out(
        "tf_v_avg_reward",
        vr::STATS + 13,
        "Target following (v): average reward of the last 500 active iterations",
    ),
    out(
        "tf_v_null_q",
        vr::STATS + 14,
        "Target following (v): share 0..1 of Q entries never updated",
    ),
    out(
        "tf_v_active_share",
        vr::STATS + 15,
        "Target following (v): share 0..1 of iterations active",
    ),
    out(
        "act_guard_h",
        vr::GUARD,
        "Activation of the safety reflex, horizontal plane (0 while guard_range and guard_side_range are 0)",
    ),
    out(
        "act_guard_v",
        vr::GUARD + 1,
        "Activation of the safety reflex, vertical plane (0 while guard_down_range = 0)",
    ),
    out(
        "cl_guard_h",
        vr::GUARD + 2,
        "Control level of the safety reflex, horizontal plane",
    ),
    out(
        "cl_guard_v",
        vr::GUARD + 3,
        "Control level of the safety reflex, vertical plane",
    ),
    // Parameters not in the controller's parameter tables.
    Variable::new(
        "seed",
        vr::SEED,
        VarType::Integer,
        C::Parameter,
        V::Fixed,
        Start::Integer(0),
        "Seed of the controller's random generator (tie-breaking, ε-greedy)",
    ),
    Variable::new(
        "learning",
        vr::LEARNING,
        VarType::Boolean,
        C::Parameter,
        V::Tunable,
        Start::Boolean(true),
        "Update the Q tables (false freezes them)",
    ),
    Variable::new(
        "q_load_file",
        vr::Q_LOAD_FILE,
        VarType::String,
        C::Parameter,
        V::Fixed,
        Start::String(""),
        "Q-table file loaded at initialization (\"\" = start from empty tables)",
    ),
    Variable::new(
        "q_save_file",
        vr::Q_SAVE_FILE,
        VarType::String,
        C::Parameter,
        V::Fixed,
        Start::String(""),
        "Q-table file written at termination (\"\" = none)",
    ),
];

static UNITS: &[Unit] = &[
    Unit {
        m: 1,
        ..Unit::new("m")
    },
    Unit {
        rad: 1,
        ..Unit::new("rad")
    },
    Unit {
        rad: 1,
        factor: std::f64::consts::PI / 180.0,
        ..Unit::new("deg")
    },
];

const LOG_TABLES: &str = "logTables";

/// Every variable of the FMU: [`FIXED_VARIABLES`], then one parameter per entry of
/// `fmu_controller::params::INT_PARAMS` and `REAL_PARAMS` (declared there once, with the paper's
/// values from `Config::default()` as start values).
pub static VARIABLES: LazyLock<Vec<Variable>> = LazyLock::new(|| {
    let paper = Config::default();
    let mut v = FIXED_VARIABLES.to_vec();
    v.extend(
        params::INT_PARAMS
            .iter()
            .enumerate()
            .map(|(i, p)| Variable {
                min: Some(f64::from(p.min)),
                max: Some(f64::from(p.max)),
                ..Variable::new(
                    p.name,
                    vr::INT_PARAMS + i as ValueReference,
                    VarType::Integer,
                    C::Parameter,
                    V::Fixed,
                    Start::Integer((p.get)(&paper)),
                    p.description,
                )
            }),
    );
    v.extend(params::REAL_PARAMS.iter().enumerate().map(|(i, p)| {
        let (min, max) = p.domain.bounds();
        Variable {
            min,
            max,
            unit: p.unit,
            ..Variable::new(
                p.name,
                vr::REAL_PARAMS + i as ValueReference,
                VarType::Real,
                C::Parameter,
                V::Fixed,
                Start::Real((p.get)(&paper)),
                p.description,
            )
        }
    }));
    v
});

static INFO: LazyLock<ModelInfo> = LazyLock::new(|| {
    ModelInfo {
    model_name: "uris_controller",
    model_identifier: "uris_controller",
    description: "URIS AUV control architecture: obstacle avoidance, target following and target recovery behaviors, hybrid coordination, Q(lambda) learning",
    author: "URIS co-simulation project",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    units: UNITS,
    log_categories: &[(LOG_TABLES, "Loading and saving of Q-table files")],
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 100000.0, step_size: 1.0, tolerance: None },
    can_handle_variable_communication_step_size: true,
    model_exchange: None,
}
});

/// The controller FMU instance.
#[derive(Clone, Debug)]
pub struct ControllerFmu {
    /// Parameters as set; the controller is rebuilt from them at exit_initialization.
    config: Config,
    seed: i32,
    q_load_file: String,
    q_save_file: String,
    sensors: Sensors,
    controller: Controller,
}

impl ControllerFmu {
    /// The controller (for tests and tools linking the crate).
    #[must_use]
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
}

/// The entry of `table` a value reference in `base..base + table.len()` names.
fn entry<T>(table: &'static [T], base: ValueReference, r: ValueReference) -> Option<&'static T> {
    table.get(r.checked_sub(base)? as usize)
}

impl Model for ControllerFmu {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn new(_env: &Environment, _log: &dyn Logger) -> ModelResult<Self> {
        let config = Config::default();
        let controller = Controller::new(config).map_err(|e| e.to_string())?;
        Ok(Self {
            config,
            seed: 0,
            q_load_file: String::new(),
            q_save_file: String::new(),
            sensors: Sensors::default(),
            controller,
        })
    }

    fn get_real(&self, r: ValueReference) -> f64 {
        let o = self.controller.outputs();
        let c = &self.config;
        match r {
            _ if (vr::SONAR_H..vr::SONAR_H + 6).contains(&r) => {
                self.sensors.horizontal[(r - vr::SONAR_H) as usize]
            }
            vr::SONAR_DOWN => self.sensors.down,
            _ if (vr::TARGET_X..vr::TARGET_X + 3).contains(&r) => {
                self.sensors.target[(r - vr::TARGET_X) as usize]
            }
            vr::U => o.u,
            vr::W => o.w,
            vr::R => o.r,
            _ if (vr::ACT..vr::ACT + 6).contains(&r) => {
                let (b, plane) = (((r - vr::ACT) / 2) as usize, (r - vr::ACT) % 2);
                if plane == 0 {
                    o.act_h[[OA, TF, TR][b]]
                } else {
                    o.act_v[[OA, TF, TR][b]]
                }
            }
            _ if (vr::CL..vr::CL + 6).contains(&r) => {
                let (b, plane) = (((r - vr::CL) / 2) as usize, (r - vr::CL) % 2);
                if plane == 0 {
                    o.cl_h[[OA, TF, TR][b]]
                } else {
                    o.cl_v[[OA, TF, TR][b]]
                }
            }
            _ if (vr::GUARD..vr::GUARD + 4).contains(&r) => {
                let k = (r - vr::GUARD) as usize;
                [o.guard_act, o.guard_cl][k / 2][k % 2]
            }
            _ if (vr::STATS..vr::STATS + 16).contains(&r) => {
                let l = &o.learners[((r - vr::STATS) / 4) as usize];
                [l.reward, l.avg_reward, l.null_q, l.active_share][((r - vr::STATS) % 4) as usize]
            }
            _ => entry(&params::REAL_PARAMS, vr::REAL_PARAMS, r).map_or(f64::NAN, |p| (p.get)(c)),
        }
    }

    fn get_integer(&self, r: ValueReference) -> i32 {
        match r {
            vr::SEED => self.seed,
            _ => entry(&params::INT_PARAMS, vr::INT_PARAMS, r).map_or(0, |p| (p.get)(&self.config)),
        }
    }

    fn get_boolean(&self, r: ValueReference) -> bool {
        match r {
            vr::TARGET_VISIBLE => self.sensors.target_visible,
            vr::LEARNING => self.config.learning,
            _ => false,
        }
    }

    fn get_string(&self, r: ValueReference) -> String {
        match r {
            vr::Q_LOAD_FILE => self.q_load_file.clone(),
            vr::Q_SAVE_FILE => self.q_save_file.clone(),
            _ => String::new(),
        }
    }

    fn set_real(&mut self, r: ValueReference, v: f64) -> ModelResult {
        let c = &mut self.config;
        match r {
            _ if (vr::SONAR_H..vr::SONAR_H + 6).contains(&r) => {
                self.sensors.horizontal[(r - vr::SONAR_H) as usize] = v
            }
            vr::SONAR_DOWN => self.sensors.down = v,
            _ if (vr::TARGET_X..vr::TARGET_X + 3).contains(&r) => {
                self.sensors.target[(r - vr::TARGET_X) as usize] = v
            }
            _ => {
                let p = entry(&params::REAL_PARAMS, vr::REAL_PARAMS, r)
                    .ok_or_else(|| format!("value reference {r} is not a settable Real"))?;
                if !p.domain.contains(v) {
                    return Err(format!(
                        "{} must be in {}, not {v}",
                        p.name,
                        p.domain.text()
                    ));
                }
                (p.set)(c, v);
            }
        }
        Ok(())
    }

    fn set_integer(&mut self, r: ValueReference, v: i32) -> ModelResult {
        match r {
            vr::SEED => {
                self.seed = v;
                self.config.seed = i64::from(v) as u64;
            }
            _ => {
                let p = entry(&params::INT_PARAMS, vr::INT_PARAMS, r)
                    .ok_or_else(|| format!("value reference {r} is not a settable Integer"))?;
                (p.set)(&mut self.config, v)?;
            }
        }
        Ok(())
    }

    fn set_boolean(&mut self, r: ValueReference, v: bool) -> ModelResult {
        match r {
            vr::TARGET_VISIBLE => self.sensors.target_visible = v,
            vr::LEARNING => {
                self.config.learning = v;
                self.controller.set_learning(v);
            }
            _ => return Err(format!("value reference {r} is not a settable Boolean")),
        }
        Ok(())
    }

    fn set_string(&mut self, r: ValueReference, v: &str) -> ModelResult {
        match r {
            vr::Q_LOAD_FILE => self.q_load_file = v.to_string(),
            vr::Q_SAVE_FILE => self.q_save_file = v.to_string(),
            _ => return Err(format!("value reference {r} is not a settable String")),
        }
        Ok(())
    }

    fn exit_initialization(&mut self, log: &dyn Logger) -> ModelResult {
        self.controller = Controller::new(self.config).map_err(|e| e.to_string())?;
        if !self.q_load_file.is_empty() {
            self.controller
                .load_tables(Path::new(&self.q_load_file))
                .map_err(|e| e.to_string())?;
            let null: Vec<String> = self
                .controller
                .outputs()
                .learners
                .iter()
                .map(|l| format!("{:.1} %", 100.0 * l.null_q))
                .collect();
            log.log(
                LogLevel::Ok,
                LOG_TABLES,
                &format!(
                    "loaded Q tables from '{}' (never-updated entries: {})",
                    self.q_load_file,
                    null.join(", ")
                ),
            );
        }
        Ok(())
    }

    fn do_step(&mut self, _t: f64, _h: f64, _log: &dyn Logger) -> ModelResult {
        self.controller.step(&self.sensors);
        Ok(())
    }

    fn terminate(&mut self, log: &dyn Logger) -> ModelResult {
        if !self.q_save_file.is_empty() {
            self.controller
                .save_tables(Path::new(&self.q_save_file))
                .map_err(|e| e.to_string())?;
            log.log(
                LogLevel::Ok,
                LOG_TABLES,
                &format!("saved Q tables to '{}'", self.q_save_file),
            );
        }
        Ok(())
    }

    fn serialize(&self, out: &mut Writer) {
        out.raw(&self.config.to_bytes());
        out.i32(self.seed);
        out.str(&self.q_load_file);
        out.str(&self.q_save_file);
        let s = &self.sensors;
        for &v in s.horizontal.iter().chain([&s.down]).chain(&s.target) {
            out.f64(v);
        }
        out.bool(s.target_visible);
        out.raw(&self.controller.to_bytes());
    }

    fn deserialize(&mut self, input: &mut Reader<'_>) -> ModelResult {
        let config = Config::from_bytes(input.raw()?)?;
        let seed = input.i32()?;
        let q_load_file = input.str()?;
        let q_save_file = input.str()?;
        let mut sensors = Sensors::default();
        for v in sensors.horizontal.iter_mut() {
            *v = input.f64()?;
        }
        sensors.down = input.f64()?;
        for v in sensors.target.iter_mut() {
            *v = input.f64()?;
        }
        sensors.target_visible = input.bool()?;
        let controller = Controller::from_bytes(input.raw()?)?;
        *self = Self {
            config,
            seed,
            q_load_file,
            q_save_file,
            sensors,
            controller,
        };
        Ok(())
    }
}

/// The rows of the parameter table in `documentation/index.html` (between its
/// `parameters:begin`/`parameters:end` markers), made from [`VARIABLES`]; a test checks the
/// committed page.
#[must_use]
pub fn parameter_table_html() -> String {
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mission = fmu_controller::presets::MISSION;
    let mut out = String::from(
        "<table>\n<tr><th>name</th><th>type</th><th>unit</th><th>paper (default)</th><th>mission</th><th>min</th><th>max</th><th>meaning</th></tr>\n",
    );
    for v in VARIABLES.iter().filter(|v| v.causality == C::Parameter) {
        let start = match v.start {
            Start::Real(x) => format!("{x}"),
            Start::Integer(i) => format!("{i}"),
            Start::Boolean(b) => format!("{b}"),
            Start::String(s) => format!("\"{}\"", esc(s)),
            Start::None => String::new(),
        };
        let preset = mission
            .changes()
            .find(|c| c.name == v.name)
            .map_or(String::new(), |c| format!("{}", c.value));
        let bound = |b: Option<f64>| b.map_or(String::new(), |x| format!("{x}"));
        out.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}{}</td><td>{}</td><td>{start}</td><td>{preset}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.ty.name(),
            if v.variability == V::Tunable { ", tunable" } else { "" },
            v.unit.unwrap_or(""),
            bound(v.min),
            bound(v.max),
            esc(v.description),
        ));
    }
    out.push_str("</table>\n");
    out
}

fmi2::export_fmu!(ControllerFmu);
