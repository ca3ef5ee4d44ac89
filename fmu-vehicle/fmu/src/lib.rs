//! The FMI 2.0 face of the URIS vehicle: the variable list (declared once; the
//! modelDescription is generated from it) and the [`fmi2::Model`] implementation, which
//! delegates everything to the pure `fmu_vehicle` library.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2::state::{Reader, Writer};
use fmi2::{
    Causality, DefaultExperiment, Environment, EventUpdate, LogLevel, Logger, Model,
    ModelExchangeInfo, ModelInfo, ModelResult, Start, Unit, ValueReference, VarType, Variability,
    Variable,
};
use fmu_vehicle::exchange::N_EVENT_INDICATORS;
use fmu_vehicle::params::NOMINAL;
use fmu_vehicle::sensors::N_SONARS;
use fmu_vehicle::thrusters::Band;
use fmu_vehicle::N_STATES;
use fmu_vehicle::{
    Drive, Scenario, SensorReadings, Setpoints, State, Vehicle, VehicleConfig, VehicleParams,
    VehicleSnapshot,
};

/// Value references, one constant per variable.
pub mod vr {
    use fmi2::ValueReference;
    pub const U_SETPOINT: ValueReference = 1;
    pub const W_SETPOINT: ValueReference = 2;
    pub const R_SETPOINT: ValueReference = 3;
    /// `sonar_0` … `sonar_down` are `SONAR_0 + i`, i in the order of `sensors::SONAR_BEARINGS_DEG`.
    pub const SONAR_0: ValueReference = 10;
    pub const TARGET_X: ValueReference = 17;
    pub const TARGET_Y: ValueReference = 18;
    pub const TARGET_Z: ValueReference = 19;
    pub const X: ValueReference = 20;
    pub const Y: ValueReference = 21;
    pub const Z: ValueReference = 22;
    pub const PSI: ValueReference = 23;
    pub const U: ValueReference = 24;
    pub const V: ValueReference = 25;
    pub const W: ValueReference = 26;
    pub const R: ValueReference = 27;
    pub const TARGET_WORLD_X: ValueReference = 28;
    pub const TARGET_WORLD_Y: ValueReference = 29;
    pub const TARGET_WORLD_Z: ValueReference = 30;
    /// `thrust_port`, `thrust_stbd`, `thrust_vert_port`, `thrust_vert_stbd` are `THRUST + i`.
    pub const THRUST: ValueReference = 31;
    pub const TARGET_VISIBLE: ValueReference = 40;
    pub const COLLISIONS: ValueReference = 41;
    /// Controller integrators `integ_u`, `integ_w`, `integ_r` are `INTEG + i` (local states).
    pub const INTEG: ValueReference = 50;
    /// `x_disp`, `y_disp`, `z_disp`: the position states of Model Exchange, as displacements
    /// from the start position (so that a solver's relative tolerance does not loosen with the
    /// distance from the pool's corner).
    pub const DISP: ValueReference = 53;
    /// `der(<state>)` of the i-th continuous state (in `State::to_array` order) is `DER + i`.
    pub const DER: ValueReference = 60;
    pub const SEED: ValueReference = 100;
    pub const SCENARIO: ValueReference = 101;
    pub const INTERNAL_STEP: ValueReference = 110;
    pub const SENSOR_PERIOD: ValueReference = 111;
    /// Physical parameters start here (see `param_field`).
    pub const FIRST_PHYSICAL: ValueReference = 120;
}

const fn input(
    name: &'static str,
    vr: ValueReference,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    Variable {
        start: Start::Real(0.0),
        unit: Some(unit),
        min: Some(-1.0),
        max: Some(1.0),
        ..Variable::real(
            name,
            vr,
            Causality::Input,
            Variability::Continuous,
            description,
        )
    }
}

const fn output(
    name: &'static str,
    vr: ValueReference,
    variability: Variability,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    Variable {
        unit: Some(unit),
        ..Variable::real(name, vr, Causality::Output, variability, description)
    }
}

const fn param(
    name: &'static str,
    vr: ValueReference,
    start: f64,
    unit: Option<&'static str>,
    description: &'static str,
) -> Variable {
    Variable {
        initial: None,
        start: Start::Real(start),
        unit,
        ..Variable::real(
            name,
            vr,
            Causality::Parameter,
            Variability::Fixed,
            description,
        )
    }
}

const fn local(
    name: &'static str,
    vr: ValueReference,
    unit: &'static str,
    description: &'static str,
) -> Variable {
    Variable {
        unit: Some(unit),
        ..Variable::real(
            name,
            vr,
            Causality::Local,
            Variability::Continuous,
            description,
        )
    }
}

const fn der(name: &'static str, index: u32, of: ValueReference, unit: &'static str) -> Variable {
    Variable {
        unit: Some(unit),
        derivative_of: Some(of),
        ..Variable::real(
            name,
            vr::DER + index,
            Causality::Local,
            Variability::Continuous,
            "State derivative",
        )
    }
}

use Variability::{Continuous, Discrete};

/// Every variable of the vehicle FMU.
pub static VARIABLES: &[Variable] = &[
    input("u_setpoint", vr::U_SETPOINT, "1", "Surge set-point, normalized: 1 = u_max forward"),
    input("w_setpoint", vr::W_SETPOINT, "1", "Heave set-point, normalized: 1 = w_max downwards"),
    input("r_setpoint", vr::R_SETPOINT, "1", "Yaw-rate set-point, normalized: 1 = r_max to starboard"),
    output("sonar_0", vr::SONAR_0, Discrete, "m", "Sonar range, body bearing 0 deg (ahead)"),
    output("sonar_40", vr::SONAR_0 + 1, Discrete, "m", "Sonar range, body bearing +40 deg (starboard bow)"),
    output("sonar_m40", vr::SONAR_0 + 2, Discrete, "m", "Sonar range, body bearing -40 deg (port bow)"),
    output("sonar_90", vr::SONAR_0 + 3, Discrete, "m", "Sonar range, body bearing +90 deg (starboard)"),
    output("sonar_m90", vr::SONAR_0 + 4, Discrete, "m", "Sonar range, body bearing -90 deg (port)"),
    output("sonar_180", vr::SONAR_0 + 5, Discrete, "m", "Sonar range, body bearing 180 deg (astern)"),
    output("sonar_down", vr::SONAR_0 + 6, Discrete, "m", "Sonar range, pointing down"),
    output("target_x", vr::TARGET_X, Discrete, "m", "Target X in the body frame (camera), 0 when not visible"),
    output("target_y", vr::TARGET_Y, Discrete, "m", "Target Y in the body frame (camera), 0 when not visible"),
    output("target_z", vr::TARGET_Z, Discrete, "m", "Target Z in the body frame (camera), 0 when not visible"),
    output("x", vr::X, Continuous, "m", "Ground truth: north position"),
    output("y", vr::Y, Continuous, "m", "Ground truth: east position"),
    output("z", vr::Z, Continuous, "m", "Ground truth: depth (positive down)"),
    output("psi", vr::PSI, Continuous, "rad", "Ground truth: heading (not wrapped)"),
    output("u", vr::U, Continuous, "m/s", "Ground truth: surge velocity"),
    output("v", vr::V, Continuous, "m/s", "Ground truth: sway velocity"),
    output("w", vr::W, Continuous, "m/s", "Ground truth: heave velocity (positive down)"),
    output("r", vr::R, Continuous, "rad/s", "Ground truth: yaw rate"),
    output("target_world_x", vr::TARGET_WORLD_X, Continuous, "m", "Ground truth: target north position"),
    output("target_world_y", vr::TARGET_WORLD_Y, Continuous, "m", "Ground truth: target east position"),
    output("target_world_z", vr::TARGET_WORLD_Z, Continuous, "m", "Ground truth: target depth"),
    output("thrust_port", vr::THRUST, Continuous, "N", "Thrust of the port horizontal thruster"),
    output("thrust_stbd", vr::THRUST + 1, Continuous, "N", "Thrust of the starboard horizontal thruster"),
    output("thrust_vert_port", vr::THRUST + 2, Continuous, "N", "Thrust of the port vertical thruster (+ pushes down)"),
    output("thrust_vert_stbd", vr::THRUST + 3, Continuous, "N", "Thrust of the starboard vertical thruster (+ pushes down)"),
    Variable {
        ty: VarType::Boolean,
        unit: None,
        ..Variable::real("target_visible", vr::TARGET_VISIBLE, Causality::Output, Discrete, "The camera sees the target")
    },
    Variable {
        ty: VarType::Integer,
        unit: None,
        ..Variable::real("collisions", vr::COLLISIONS, Causality::Output, Discrete, "Number of collisions so far: new contacts with a wall, the bottom or an obstacle (the water surface is not a collision)")
    },
    Variable {
        ty: VarType::Integer,
        start: Start::Integer(0),
        ..Variable::real("seed", vr::SEED, Causality::Parameter, Variability::Fixed, "Seed of the sensor noise generator")
    },
    Variable {
        ty: VarType::String,
        start: Start::String(""),
        ..Variable::real(
            "scenario",
            vr::SCENARIO,
            Causality::Parameter,
            Variability::Fixed,
            "Scenario JSON file, absolute or relative to the resources directory; empty = resources/scenario.json, else the built-in default",
        )
    },
    param("internal_step", vr::INTERNAL_STEP, 0.01, Some("s"), "Internal RK4 step"),
    param("sensor_period", vr::SENSOR_PERIOD, 1.0, Some("s"), "Sensors are sampled at t0 + k*sensor_period and held"),
    param("mass", 120, NOMINAL.mass, Some("kg"), "Rigid-body mass m"),
    param("buoyancy_margin", 121, NOMINAL.buoyancy_margin, Some("N"), "Buoyancy margin B - W (positive floats)"),
    param("X_udot", 122, NOMINAL.x_udot, Some("kg"), "Added mass in surge"),
    param("Y_vdot", 123, NOMINAL.y_vdot, Some("kg"), "Added mass in sway"),
    param("Z_wdot", 124, NOMINAL.z_wdot, Some("kg"), "Added mass in heave"),
    param("I_z", 125, NOMINAL.i_z, Some("kg.m2"), "Moment of inertia about the body z axis"),
    param("N_rdot", 126, NOMINAL.n_rdot, Some("kg.m2"), "Added inertia in yaw"),
    param("X_u", 127, NOMINAL.x_u, Some("kg/s"), "Linear damping in surge"),
    param("Y_v", 128, NOMINAL.y_v, Some("kg/s"), "Linear damping in sway"),
    param("Z_w", 129, NOMINAL.z_w, Some("kg/s"), "Linear damping in heave"),
    param("X_uabsu", 130, NOMINAL.x_uu, Some("kg/m"), "Quadratic damping in surge X_u|u|"),
    param("Y_vabsv", 131, NOMINAL.y_vv, Some("kg/m"), "Quadratic damping in sway Y_v|v|"),
    param("Z_wabsw", 132, NOMINAL.z_ww, Some("kg/m"), "Quadratic damping in heave Z_w|w|"),
    param("N_r", 133, NOMINAL.n_r, Some("N.m.s"), "Linear damping in yaw"),
    param("N_rabsr", 134, NOMINAL.n_rr, Some("N.m.s2"), "Quadratic damping in yaw N_r|r|"),
    param("thruster_arm", 135, NOMINAL.thruster_arm, Some("m"), "Lateral offset of each horizontal thruster"),
    param("thrust_fwd", 136, NOMINAL.thrust_fwd, Some("N"), "Thrust at command +1"),
    param("thrust_rev", 137, NOMINAL.thrust_rev, Some("N"), "Thrust magnitude at command -1"),
    param("dead_zone", 138, NOMINAL.dead_zone, None, "Commands with |c| below this give no thrust"),
    param("thruster_tau", 139, NOMINAL.thruster_tau, Some("s"), "Time constant of the thrust lag"),
    param("u_max", 140, NOMINAL.u_max, Some("m/s"), "Surge speed of set-point 1"),
    param("w_max", 141, NOMINAL.w_max, Some("m/s"), "Heave speed of set-point 1"),
    param("r_max", 142, NOMINAL.r_max, Some("rad/s"), "Yaw rate of set-point 1"),
    param("Kp_u", 143, NOMINAL.kp_u, Some("kg/s"), "Surge loop proportional gain (N per m/s)"),
    param("Ki_u", 144, NOMINAL.ki_u, Some("kg/s2"), "Surge loop integral gain (N per m)"),
    param("Kp_w", 145, NOMINAL.kp_w, Some("kg/s"), "Heave loop proportional gain (N per m/s)"),
    param("Ki_w", 146, NOMINAL.ki_w, Some("kg/s2"), "Heave loop integral gain (N per m)"),
    param("Kp_r", 147, NOMINAL.kp_r, Some("N.m.s"), "Yaw loop proportional gain (N.m per rad/s)"),
    param("Ki_r", 148, NOMINAL.ki_r, Some("N.m"), "Yaw loop integral gain (N.m per rad)"),
    param("aw_tau", 149, NOMINAL.aw_tau, Some("s"), "Anti-windup tracking time constant"),
    param("radius", 150, NOMINAL.radius, Some("m"), "Collision sphere radius"),
    param("sonar_max_range", 151, NOMINAL.sonar_max_range, Some("m"), "Sonar maximum range (no echo reads this)"),
    param("sonar_half_angle", 152, NOMINAL.sonar_half_angle, Some("rad"), "Half-angle of the sonar beams (down: cone; horizontal: fan in yaw)"),
    param("sonar_noise_sd", 153, NOMINAL.sonar_noise_sd, Some("m"), "Standard deviation of the sonar noise"),
    param("camera_range", 154, NOMINAL.camera_range, Some("m"), "Camera range"),
    param("camera_fov_h", 155, NOMINAL.camera_fov_h, Some("rad"), "Camera half field of view, horizontal"),
    param("camera_fov_v", 156, NOMINAL.camera_fov_v, Some("rad"), "Camera half field of view, vertical"),
    param("camera_noise_rel", 157, NOMINAL.camera_noise_rel, None, "Camera noise standard deviation relative to the distance"),
    local("integ_u", vr::INTEG, "m", "Onboard controller: surge integrator"),
    local("integ_w", vr::INTEG + 1, "m", "Onboard controller: heave integrator"),
    local("integ_r", vr::INTEG + 2, "rad", "Onboard controller: yaw integrator"),
    local("x_disp", vr::DISP, "m", "Displacement north from the start position (the state behind x)"),
    local("y_disp", vr::DISP + 1, "m", "Displacement east from the start position (the state behind y)"),
    local("z_disp", vr::DISP + 2, "m", "Displacement down from the start position (the state behind z)"),
    der("der(x_disp)", 0, vr::DISP, "m/s"),
    der("der(y_disp)", 1, vr::DISP + 1, "m/s"),
    der("der(z_disp)", 2, vr::DISP + 2, "m/s"),
    der("der(psi)", 3, vr::PSI, "rad/s"),
    der("der(u)", 4, vr::U, "m/s2"),
    der("der(v)", 5, vr::V, "m/s2"),
    der("der(w)", 6, vr::W, "m/s2"),
    der("der(r)", 7, vr::R, "rad/s2"),
    der("der(thrust_port)", 8, vr::THRUST, "N/s"),
    der("der(thrust_stbd)", 9, vr::THRUST + 1, "N/s"),
    der("der(thrust_vert_port)", 10, vr::THRUST + 2, "N/s"),
    der("der(thrust_vert_stbd)", 11, vr::THRUST + 3, "N/s"),
    der("der(integ_u)", 12, vr::INTEG, "m/s"),
    der("der(integ_w)", 13, vr::INTEG + 1, "m/s"),
    der("der(integ_r)", 14, vr::INTEG + 2, "rad/s"),
];

/// The physical parameter with value reference `vr`.
fn param_field(p: &mut VehicleParams, vr: ValueReference) -> Option<&mut f64> {
    Some(match vr {
        120 => &mut p.mass,
        121 => &mut p.buoyancy_margin,
        122 => &mut p.x_udot,
        123 => &mut p.y_vdot,
        124 => &mut p.z_wdot,
        125 => &mut p.i_z,
        126 => &mut p.n_rdot,
        127 => &mut p.x_u,
        128 => &mut p.y_v,
        129 => &mut p.z_w,
        130 => &mut p.x_uu,
        131 => &mut p.y_vv,
        132 => &mut p.z_ww,
        133 => &mut p.n_r,
        134 => &mut p.n_rr,
        135 => &mut p.thruster_arm,
        136 => &mut p.thrust_fwd,
        137 => &mut p.thrust_rev,
        138 => &mut p.dead_zone,
        139 => &mut p.thruster_tau,
        140 => &mut p.u_max,
        141 => &mut p.w_max,
        142 => &mut p.r_max,
        143 => &mut p.kp_u,
        144 => &mut p.ki_u,
        145 => &mut p.kp_w,
        146 => &mut p.ki_w,
        147 => &mut p.kp_r,
        148 => &mut p.ki_r,
        149 => &mut p.aw_tau,
        150 => &mut p.radius,
        151 => &mut p.sonar_max_range,
        152 => &mut p.sonar_half_angle,
        153 => &mut p.sonar_noise_sd,
        154 => &mut p.camera_range,
        155 => &mut p.camera_fov_h,
        156 => &mut p.camera_fov_v,
        157 => &mut p.camera_noise_rel,
        _ => return None,
    })
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> Unit {
    Unit {
        name,
        kg,
        m,
        s,
        a: 0,
        k: 0,
        mol: 0,
        cd: 0,
        rad,
        factor: 1.0,
        offset: 0.0,
    }
}

static UNITS: &[Unit] = &[
    unit("1", 0, 0, 0, 0),
    unit("m", 0, 1, 0, 0),
    unit("s", 0, 0, 1, 0),
    unit("rad", 0, 0, 0, 1),
    unit("m/s", 0, 1, -1, 0),
    unit("rad/s", 0, 0, -1, 1),
    unit("N", 1, 1, -2, 0),
    unit("N.m", 1, 2, -2, 0),
    unit("kg", 1, 0, 0, 0),
    unit("kg.m2", 1, 2, 0, 0),
    unit("kg/s", 1, 0, -1, 0),
    unit("kg/s2", 1, 0, -2, 0),
    unit("kg/m", 1, -1, 0, 0),
    unit("N.m.s", 1, 2, -1, 0),
    unit("N.m.s2", 1, 2, 0, 0),
    unit("m/s2", 0, 1, -2, 0),
    unit("rad/s2", 0, 0, -2, 1),
    unit("N/s", 1, 1, -3, 0),
];

/// Log category of the model's own messages.
const LOG_EVENTS: &str = "logEvents";

static INFO: ModelInfo = ModelInfo {
    model_name: "uris_vehicle",
    model_identifier: "uris_vehicle",
    description: "URIS AUV: 4-DOF dynamics, thrusters, onboard velocity controller, pool with obstacles and a moving target, 7 sonars and a tracking camera with seeded noise",
    author: "",
    version: env!("CARGO_PKG_VERSION"),
    variables: VARIABLES,
    units: UNITS,
    log_categories: &[
        (LOG_EVENTS, "Scenario loading, collisions"),
        ("logStatusWarning", "Warnings"),
        ("logStatusError", "Errors"),
    ],
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 100_000.0, step_size: 1.0, tolerance: None },
    can_handle_variable_communication_step_size: true,
    model_exchange: Some(ModelExchangeInfo { number_of_event_indicators: N_EVENT_INDICATORS }),
};

/// The vehicle as an FMU instance: parameters until initialization, then the simulator.
#[derive(Clone, Debug)]
pub struct VehicleFmu {
    config: VehicleConfig,
    scenario_param: String,
    resource_dir: Option<PathBuf>,
    setpoints: Setpoints,
    start_time: f64,
    vehicle: Option<Vehicle>,
}

impl VehicleFmu {
    /// Where the scenario comes from: the `scenario` parameter (absolute, or relative to the
    /// resource directory), else `<resources>/scenario.json` if present, else built in.
    fn scenario_source(&self) -> Option<PathBuf> {
        if !self.scenario_param.is_empty() {
            let p = Path::new(&self.scenario_param);
            return Some(match (&self.resource_dir, p.is_absolute()) {
                (Some(dir), false) => dir.join(p),
                _ => p.to_path_buf(),
            });
        }
        let default = self.resource_dir.as_ref()?.join("scenario.json");
        default.is_file().then_some(default)
    }

    fn load_scenario(&self) -> Result<(Arc<Scenario>, String), String> {
        match self.scenario_source() {
            Some(path) => {
                let s = Scenario::from_file(&path).map_err(|e| e.to_string())?;
                Ok((Arc::new(s), path.display().to_string()))
            }
            None => Ok((
                Scenario::default_shared(),
                "the built-in default".to_string(),
            )),
        }
    }

    fn build(&self) -> Result<Vehicle, String> {
        let (scenario, _) = self.load_scenario()?;
        let mut v = Vehicle::new(self.config, scenario, self.start_time)?;
        v.set_setpoints(self.setpoints);
        Ok(v)
    }

    /// Output values before initialization has finished come from a provisional vehicle at the
    /// initial pose (zeros if the configuration cannot be built yet).
    fn with_vehicle<T>(&self, f: impl Fn(&Vehicle) -> T, fallback: T) -> T {
        match &self.vehicle {
            Some(v) => f(v),
            None => self.build().map_or(fallback, |v| f(&v)),
        }
    }

    fn real_output(v: &Vehicle, r: ValueReference) -> f64 {
        let s = v.state();
        let sensors = v.sensors();
        match r {
            _ if (vr::SONAR_0..vr::SONAR_0 + N_SONARS as u32).contains(&r) => {
                sensors.sonar[(r - vr::SONAR_0) as usize]
            }
            vr::TARGET_X => sensors.target_body[0],
            vr::TARGET_Y => sensors.target_body[1],
            vr::TARGET_Z => sensors.target_body[2],
            vr::X => s.x,
            vr::Y => s.y,
            vr::Z => s.z,
            vr::PSI => s.psi,
            vr::U => s.u,
            vr::V => s.v,
            vr::W => s.w,
            vr::R => s.r,
            vr::TARGET_WORLD_X => v.target_position().x,
            vr::TARGET_WORLD_Y => v.target_position().y,
            vr::TARGET_WORLD_Z => v.target_position().z,
            _ if (vr::THRUST..vr::THRUST + 4).contains(&r) => s.thrust[(r - vr::THRUST) as usize],
            _ if (vr::INTEG..vr::INTEG + 3).contains(&r) => s.integ[(r - vr::INTEG) as usize],
            _ if (vr::DISP..vr::DISP + 3).contains(&r) => {
                let start = v.scenario().start_position;
                [s.x - start.x, s.y - start.y, s.z - start.z][(r - vr::DISP) as usize]
            }
            _ if (vr::DER..vr::DER + N_STATES as u32).contains(&r) => {
                v.me_derivatives().to_array()[(r - vr::DER) as usize]
            }
            _ => 0.0,
        }
    }
}

const SNAPSHOT_VERSION: u32 = 3;

fn band_code(b: Band) -> u32 {
    match b {
        Band::Reverse => 0,
        Band::Inside => 1,
        Band::Forward => 2,
    }
}

fn band_of_code(code: u32) -> ModelResult<Band> {
    match code {
        0 => Ok(Band::Reverse),
        1 => Ok(Band::Inside),
        2 => Ok(Band::Forward),
        _ => Err(format!("vehicle state corrupt: thruster band {code}")),
    }
}

fn write_state(w: &mut Writer, s: &State) {
    for x in s.to_array() {
        w.f64(x);
    }
}

fn read_state(r: &mut Reader<'_>) -> ModelResult<State> {
    let mut a = [0.0; fmu_vehicle::N_STATES];
    for x in &mut a {
        *x = r.f64()?;
    }
    Ok(State::from_array(&a))
}

impl Model for VehicleFmu {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn new(env: &Environment, _log: &dyn Logger) -> ModelResult<Self> {
        Ok(Self {
            config: VehicleConfig::default(),
            scenario_param: String::new(),
            resource_dir: env.resource_dir.clone(),
            setpoints: Setpoints::default(),
            start_time: 0.0,
            vehicle: None,
        })
    }

    fn get_real(&self, r: ValueReference) -> f64 {
        match r {
            vr::U_SETPOINT => self.setpoints.u,
            vr::W_SETPOINT => self.setpoints.w,
            vr::R_SETPOINT => self.setpoints.r,
            vr::INTERNAL_STEP => self.config.internal_step,
            vr::SENSOR_PERIOD => self.config.sensor_period,
            _ => {
                let mut p = self.config.params;
                if let Some(f) = param_field(&mut p, r) {
                    *f
                } else {
                    self.with_vehicle(|v| Self::real_output(v, r), 0.0)
                }
            }
        }
    }

    fn get_integer(&self, r: ValueReference) -> i32 {
        match r {
            vr::SEED => self.config.seed,
            vr::COLLISIONS => {
                self.with_vehicle(|v| i32::try_from(v.collisions()).unwrap_or(i32::MAX), 0)
            }
            _ => 0,
        }
    }

    fn get_boolean(&self, r: ValueReference) -> bool {
        match r {
            vr::TARGET_VISIBLE => self.with_vehicle(|v| v.sensors().target_visible, false),
            _ => false,
        }
    }

    fn get_string(&self, r: ValueReference) -> String {
        match r {
            vr::SCENARIO => self.scenario_param.clone(),
            _ => String::new(),
        }
    }

    fn set_real(&mut self, r: ValueReference, value: f64) -> ModelResult {
        match r {
            vr::U_SETPOINT | vr::W_SETPOINT | vr::R_SETPOINT => {
                match r {
                    vr::U_SETPOINT => self.setpoints.u = value,
                    vr::W_SETPOINT => self.setpoints.w = value,
                    _ => self.setpoints.r = value,
                }
                if let Some(v) = &mut self.vehicle {
                    v.set_setpoints(self.setpoints);
                }
            }
            vr::INTERNAL_STEP => self.config.internal_step = value,
            vr::SENSOR_PERIOD => self.config.sensor_period = value,
            _ => match param_field(&mut self.config.params, r) {
                Some(f) => *f = value,
                None => return Err(format!("value reference {r} cannot be set")),
            },
        }
        Ok(())
    }

    fn set_integer(&mut self, r: ValueReference, value: i32) -> ModelResult {
        match r {
            vr::SEED => {
                self.config.seed = value;
                Ok(())
            }
            _ => Err(format!("value reference {r} cannot be set")),
        }
    }

    fn set_boolean(&mut self, r: ValueReference, _value: bool) -> ModelResult {
        Err(format!("value reference {r} cannot be set"))
    }

    fn set_string(&mut self, r: ValueReference, value: &str) -> ModelResult {
        match r {
            vr::SCENARIO => {
                self.scenario_param = value.to_string();
                Ok(())
            }
            _ => Err(format!("value reference {r} cannot be set")),
        }
    }

    fn enter_initialization(&mut self, start_time: f64, _log: &dyn Logger) -> ModelResult {
        self.start_time = start_time;
        Ok(())
    }

    fn exit_initialization(&mut self, log: &dyn Logger) -> ModelResult {
        self.config.validate()?;
        let (scenario, origin) = self.load_scenario()?;
        log.log(
            LogLevel::Ok,
            LOG_EVENTS,
            &format!("scenario loaded from {origin}"),
        );
        let mut v = Vehicle::new(self.config, scenario, self.start_time)?;
        v.set_setpoints(self.setpoints);
        v.update_bands();
        self.vehicle = Some(v);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> ModelResult {
        let v = self
            .vehicle
            .as_mut()
            .ok_or("the vehicle is not initialized")?;
        let before = v.collisions();
        v.step(t, h)?;
        if v.collisions() > before {
            log.log(
                LogLevel::Ok,
                LOG_EVENTS,
                &format!(
                    "collision at t in ({t}, {}]: {} in all",
                    t + h,
                    v.collisions()
                ),
            );
        }
        Ok(())
    }

    fn number_of_states(&self) -> usize {
        N_STATES
    }

    fn set_time(&mut self, t: f64) {
        if let Some(v) = &mut self.vehicle {
            v.set_time(t);
        }
    }

    /// The state vector is `State::to_array` with the position replaced by the displacement
    /// from the start position (`x_disp`, `y_disp`, `z_disp`).
    fn get_states(&self, x: &mut [f64]) {
        let a = self.with_vehicle(
            |v| {
                let mut a = v.state().to_array();
                let start = v.scenario().start_position;
                a[0] -= start.x;
                a[1] -= start.y;
                a[2] -= start.z;
                a
            },
            [0.0; N_STATES],
        );
        x.copy_from_slice(&a);
    }

    fn set_states(&mut self, x: &[f64]) {
        if let (Some(v), Ok(mut a)) = (&mut self.vehicle, <[f64; N_STATES]>::try_from(x)) {
            let start = v.scenario().start_position;
            a[0] += start.x;
            a[1] += start.y;
            a[2] += start.z;
            v.set_state(State::from_array(&a));
        }
    }

    /// Nominals stay at the standard's default of 1 for every state: solvers scale their absolute
    /// tolerance by them (fmpy: atol = rtol·nominal), and positions are wanted to well below a
    /// millimetre over a pool tens of metres wide.
    fn get_nominals(&self, nominals: &mut [f64]) {
        nominals.fill(1.0);
    }

    fn get_derivatives(&mut self, dx: &mut [f64]) {
        dx.copy_from_slice(&self.with_vehicle(|v| v.me_derivatives().to_array(), [0.0; N_STATES]));
    }

    fn get_event_indicators(&mut self, z: &mut [f64]) {
        match &self.vehicle {
            Some(v) => v.event_indicators(z),
            None => z.fill(1.0),
        }
    }

    fn event_update(&mut self, log: &dyn Logger) -> ModelResult<EventUpdate> {
        let v = self
            .vehicle
            .as_mut()
            .ok_or("the vehicle is not initialized")?;
        let before = v.collisions();
        let (changed, next) = v.event_update();
        if v.collisions() > before {
            log.log(
                LogLevel::Ok,
                LOG_EVENTS,
                &format!("collision at t = {}: {} in all", v.time(), v.collisions()),
            );
        }
        Ok(EventUpdate {
            terminate: false,
            values_of_states_changed: changed,
            next_event_time: Some(next),
        })
    }

    fn completed_integrator_step(&mut self) -> bool {
        self.vehicle.as_ref().is_some_and(Vehicle::needs_event)
    }

    fn serialize(&self, w: &mut Writer) {
        w.u32(SNAPSHOT_VERSION);
        w.i32(self.config.seed);
        w.str(&self.scenario_param);
        w.f64(self.config.internal_step);
        w.f64(self.config.sensor_period);
        for var in VARIABLES {
            let mut p = self.config.params;
            if let Some(f) = param_field(&mut p, var.vr) {
                w.f64(*f);
            }
        }
        w.f64(self.setpoints.u);
        w.f64(self.setpoints.w);
        w.f64(self.setpoints.r);
        w.f64(self.start_time);
        match &self.vehicle {
            None => w.bool(false),
            Some(v) => {
                w.bool(true);
                let s = v.snapshot();
                write_state(w, &s.state);
                w.f64(s.t0);
                w.f64(s.time);
                match s.drive {
                    Drive::Setpoints(sp) => {
                        w.u32(0);
                        w.f64s(&[sp.u, sp.w, sp.r]);
                    }
                    Drive::Commands(c) => {
                        w.u32(1);
                        w.f64s(&c);
                    }
                }
                w.u64(s.rng_word_pos as u64);
                w.u64((s.rng_word_pos >> 64) as u64);
                w.f64s(&s.sensors.sonar);
                w.bool(s.sensors.target_visible);
                w.f64s(&s.sensors.target_body);
                w.u64(s.next_sample);
                w.u64(s.contacts);
                w.u32(s.collisions);
                w.u64(s.sliding);
                for b in s.bands {
                    w.u32(band_code(b));
                }
            }
        }
    }

    fn deserialize(&mut self, r: &mut Reader<'_>) -> ModelResult {
        let version = r.u32()?;
        if version != SNAPSHOT_VERSION {
            return Err(format!(
                "vehicle state version {version}, expected {SNAPSHOT_VERSION}"
            ));
        }
        let mut next = self.clone();
        next.config.seed = r.i32()?;
        next.scenario_param = r.str()?;
        next.config.internal_step = r.f64()?;
        next.config.sensor_period = r.f64()?;
        for var in VARIABLES {
            if let Some(f) = param_field(&mut next.config.params, var.vr) {
                *f = r.f64()?;
            }
        }
        next.setpoints = Setpoints {
            u: r.f64()?,
            w: r.f64()?,
            r: r.f64()?,
        };
        next.start_time = r.f64()?;
        if r.bool()? {
            let state = read_state(r)?;
            let t0 = r.f64()?;
            let time = r.f64()?;
            let drive = match (r.u32()?, r.f64s()?) {
                (0, v) if v.len() == 3 => Drive::Setpoints(Setpoints {
                    u: v[0],
                    w: v[1],
                    r: v[2],
                }),
                (1, v) if v.len() == 4 => Drive::Commands([v[0], v[1], v[2], v[3]]),
                (tag, v) => {
                    return Err(format!(
                        "vehicle state corrupt: drive {tag} with {} values",
                        v.len()
                    ))
                }
            };
            let rng_word_pos = u128::from(r.u64()?) | (u128::from(r.u64()?) << 64);
            let sonar: [f64; N_SONARS] = r
                .f64s()?
                .try_into()
                .map_err(|_| "vehicle state corrupt: sonar readings".to_string())?;
            let target_visible = r.bool()?;
            let target_body: [f64; 3] = r
                .f64s()?
                .try_into()
                .map_err(|_| "vehicle state corrupt: camera reading".to_string())?;
            let snap = VehicleSnapshot {
                state,
                t0,
                time,
                drive,
                rng_word_pos,
                sensors: SensorReadings {
                    sonar,
                    target_visible,
                    target_body,
                },
                next_sample: r.u64()?,
                contacts: r.u64()?,
                collisions: r.u32()?,
                sliding: r.u64()?,
                bands: [
                    band_of_code(r.u32()?)?,
                    band_of_code(r.u32()?)?,
                    band_of_code(r.u32()?)?,
                    band_of_code(r.u32()?)?,
                ],
            };
            // Reuse the loaded scenario when the configuration is unchanged.
            let reusable = self.vehicle.is_some()
                && self.scenario_param == next.scenario_param
                && self.config == next.config;
            let mut v = match (&self.vehicle, reusable) {
                (Some(v), true) => v.clone(),
                _ => next.build()?,
            };
            v.restore(&snap);
            next.vehicle = Some(v);
        } else {
            next.vehicle = None;
        }
        *self = next;
        Ok(())
    }
}

fmi2::export_fmu!(VehicleFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_declaration_is_valid_fmi() {
        fmi2::xml::validate(&INFO).unwrap();
    }

    #[test]
    fn committed_model_description_is_current() {
        let generated = fmi2::xml::model_description(&INFO);
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/uris_vehicle.xml");
        if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some() {
            std::fs::write(&path, &generated).unwrap();
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == generated,
            "modelDescription/uris_vehicle.xml is stale; regenerate with UPDATE_MODEL_DESCRIPTION=1 cargo test -p uris_vehicle"
        );
    }

    #[test]
    fn every_physical_parameter_maps_to_its_field_with_the_nominal_start() {
        let mut seen = 0;
        for v in VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Parameter && v.ty == VarType::Real)
        {
            let mut p = NOMINAL;
            match param_field(&mut p, v.vr) {
                Some(f) => {
                    assert_eq!(
                        v.start,
                        Start::Real(*f),
                        "{}: start differs from the nominal value",
                        v.name
                    );
                    // Setting it changes exactly that field.
                    *f += 1.0;
                    assert_ne!(p, NOMINAL, "{}", v.name);
                    seen += 1;
                }
                None => assert!(
                    [vr::INTERNAL_STEP, vr::SENSOR_PERIOD].contains(&v.vr),
                    "{} has no field",
                    v.name
                ),
            }
        }
        // Every field of VehicleParams is a parameter: each value reference changes a distinct field.
        let fields: std::collections::HashSet<_> = (vr::FIRST_PHYSICAL..vr::FIRST_PHYSICAL + 100)
            .filter_map(|r| {
                let mut p = NOMINAL;
                param_field(&mut p, r).map(|f| *f = f64::MAX)?;
                Some(format!("{p:?}"))
            })
            .collect();
        assert_eq!(fields.len(), seen);
        assert_eq!(
            seen,
            format!("{NOMINAL:?}").matches(':').count(),
            "a VehicleParams field is not a parameter"
        );
    }

    #[test]
    fn documentation_lists_every_parameter_with_its_start_value() {
        let html = include_str!("../../documentation/index.html");
        for v in VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Parameter && v.ty == VarType::Real)
        {
            let Start::Real(start) = v.start else {
                panic!("{} has no start", v.name)
            };
            let key = format!("<tr><td><code>{}</code></td><td>", v.name);
            let at = html
                .find(&key)
                .unwrap_or_else(|| panic!("documentation/index.html lacks {}", v.name));
            let cell = &html[at + key.len()..];
            let text = cell[..cell.find(['<', ' ']).unwrap()].trim();
            let documented: f64 = text
                .parse()
                .unwrap_or_else(|_| panic!("{}: start {text:?}", v.name));
            assert!(
                (documented - start).abs() <= 1e-6 * start.abs(),
                "{}: documented {documented}, declared {start}",
                v.name
            );
        }
    }

    /// Value references of the continuous states, in `State::to_array` order.
    const STATE_VRS: [ValueReference; N_STATES] = [
        vr::DISP,
        vr::DISP + 1,
        vr::DISP + 2,
        vr::PSI,
        vr::U,
        vr::V,
        vr::W,
        vr::R,
        vr::THRUST,
        vr::THRUST + 1,
        vr::THRUST + 2,
        vr::THRUST + 3,
        vr::INTEG,
        vr::INTEG + 1,
        vr::INTEG + 2,
    ];

    #[test]
    fn state_order_of_model_exchange_matches_the_state_struct() {
        let states: Vec<ValueReference> = fmi2::xml::state_indices(&INFO)
            .iter()
            .map(|&i| VARIABLES[i].vr)
            .collect();
        assert_eq!(states, STATE_VRS);
        // Each state's value reference reads the matching entry of the state array.
        let env = Environment {
            instance_name: "t".into(),
            resource_dir: None,
            model_exchange: true,
        };
        struct Quiet;
        impl Logger for Quiet {
            fn log(&self, _: LogLevel, _: &str, _: &str) {}
        }
        let mut m = VehicleFmu::new(&env, &Quiet).unwrap();
        m.set_real(vr::U_SETPOINT, 0.7).unwrap();
        m.exit_initialization(&Quiet).unwrap();
        let mut x = [0.0; N_STATES];
        let mut s = State::from_array(&[
            1.0, 2.0, 3.0, 0.4, 0.5, 0.06, 0.07, 0.08, 1.0, 1.1, 1.2, 1.3, 0.1, 0.2, 0.3,
        ]);
        s.x = 5.0;
        m.set_states(&s.to_array());
        m.get_states(&mut x);
        assert_eq!(x, s.to_array());
        let mut dx = [0.0; N_STATES];
        m.get_derivatives(&mut dx);
        // The default scenario starts at (3, 10, 3): positions are displacements from there.
        assert_eq!(
            (m.get_real(vr::X), m.get_real(vr::Y), m.get_real(vr::Z)),
            (x[0] + 3.0, x[1] + 10.0, x[2] + 3.0)
        );
        for (i, &r) in STATE_VRS.iter().enumerate() {
            assert_eq!(m.get_real(r), x[i], "state {i}");
            assert_eq!(m.get_real(vr::DER + i as u32), dx[i], "derivative {i}");
        }
    }

    #[test]
    fn held_dead_zone_bands_survive_serialization() {
        struct Quiet;
        impl Logger for Quiet {
            fn log(&self, _: LogLevel, _: &str, _: &str) {}
        }
        let env = Environment {
            instance_name: "t".into(),
            resource_dir: None,
            model_exchange: true,
        };
        let mut m = VehicleFmu::new(&env, &Quiet).unwrap();
        m.set_real(vr::U_SETPOINT, 0.4).unwrap();
        m.exit_initialization(&Quiet).unwrap();
        let bands = |m: &VehicleFmu| m.vehicle.as_ref().unwrap().bands();
        // surge ahead from rest: the horizontal thrusters are held forward from the start
        assert_eq!(bands(&m)[..2], [Band::Forward; 2]);
        // a set-point of 0 at rest puts the force inside the dead zone, at the event only
        m.set_real(vr::U_SETPOINT, 0.0).unwrap();
        assert_eq!(bands(&m)[..2], [Band::Forward; 2]);
        assert!(
            m.completed_integrator_step(),
            "stale bands ask for an event"
        );
        m.event_update(&Quiet).unwrap();
        assert_eq!(bands(&m)[..2], [Band::Inside; 2]);
        assert!(!m.completed_integrator_step());
        // held bands that differ from the commands' survive a round trip
        m.set_real(vr::U_SETPOINT, 0.4).unwrap();
        let mut w = Writer::default();
        m.serialize(&mut w);
        let blob = w.bytes;
        let mut n = VehicleFmu::new(&env, &Quiet).unwrap();
        n.deserialize(&mut Reader::new(&blob)).unwrap();
        assert_eq!(bands(&n), bands(&m));
        let (mut a, mut b) = ([0.0; N_STATES], [0.0; N_STATES]);
        m.get_derivatives(&mut a);
        n.get_derivatives(&mut b);
        assert_eq!(a, b);
        assert_eq!(
            a[8], 0.0,
            "port thrust rate while held inside the dead zone"
        );
        // a corrupt band code is an error, not a panic
        let mut bad = blob.clone();
        let k = bad.len() - 4;
        bad[k..].copy_from_slice(&7u32.to_le_bytes());
        let err = n.deserialize(&mut Reader::new(&bad)).unwrap_err();
        assert!(err.contains("thruster band"), "{err}");
    }
}
