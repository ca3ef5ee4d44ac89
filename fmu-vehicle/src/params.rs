//! Every number of the vehicle model in one documented struct.

/// Physical, actuator, controller and sensor parameters of the URIS vehicle.
///
/// `Default` gives the nominal values of the specification (a 0.35 m sphere plus appendages,
/// tuned so that the top surge speed is about 0.5 m/s). Hydrodynamic derivatives follow
/// Fossen's sign convention: added-mass and damping derivatives are negative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleParams {
    /// Rigid-body mass m (kg).
    pub mass: f64,
    /// Buoyancy margin B − W (N); positive floats.
    pub buoyancy_margin: f64,
    /// Added mass in surge X_u̇ (kg).
    pub x_udot: f64,
    /// Added mass in sway Y_v̇ (kg).
    pub y_vdot: f64,
    /// Added mass in heave Z_ẇ (kg).
    pub z_wdot: f64,
    /// Moment of inertia about the body z axis I_z (kg·m²).
    pub i_z: f64,
    /// Added inertia in yaw N_ṙ (kg·m²).
    pub n_rdot: f64,
    /// Linear damping in surge X_u (kg/s).
    pub x_u: f64,
    /// Linear damping in sway Y_v (kg/s).
    pub y_v: f64,
    /// Linear damping in heave Z_w (kg/s).
    pub z_w: f64,
    /// Quadratic damping in surge X_u|u| (kg/m).
    pub x_uu: f64,
    /// Quadratic damping in sway Y_v|v| (kg/m).
    pub y_vv: f64,
    /// Quadratic damping in heave Z_w|w| (kg/m).
    pub z_ww: f64,
    /// Linear damping in yaw N_r (N·m·s).
    pub n_r: f64,
    /// Quadratic damping in yaw N_r|r| (N·m·s²).
    pub n_rr: f64,

    /// Lateral distance of each horizontal thruster from the centre line (m).
    pub thruster_arm: f64,
    /// Thrust at command +1 (N).
    pub thrust_fwd: f64,
    /// Thrust magnitude at command −1 (N).
    pub thrust_rev: f64,
    /// Commands with |c| below this give no thrust (dimensionless).
    pub dead_zone: f64,
    /// Time constant of the first-order thrust lag (s).
    pub thruster_tau: f64,

    /// Surge speed of set-point 1 (m/s).
    pub u_max: f64,
    /// Heave speed of set-point 1 (m/s).
    pub w_max: f64,
    /// Yaw rate of set-point 1 (rad/s).
    pub r_max: f64,
    /// Proportional gain of the surge loop (N per m/s).
    pub kp_u: f64,
    /// Integral gain of the surge loop (N per m).
    pub ki_u: f64,
    /// Proportional gain of the heave loop (N per m/s).
    pub kp_w: f64,
    /// Integral gain of the heave loop (N per m).
    pub ki_w: f64,
    /// Proportional gain of the yaw loop (N·m per rad/s).
    pub kp_r: f64,
    /// Integral gain of the yaw loop (N·m per rad).
    pub ki_r: f64,
    /// Anti-windup tracking time constant (s): the integrators are pulled back at this rate
    /// while the thrusters saturate.
    pub aw_tau: f64,

    /// Collision sphere radius (m).
    pub radius: f64,

    /// Maximum sonar range (m); no echo reads exactly this.
    pub sonar_max_range: f64,
    /// Half-angle of the sonar beam cone (rad); 0 means a single centre ray.
    pub sonar_half_angle: f64,
    /// Standard deviation of the sonar noise (m).
    pub sonar_noise_sd: f64,
    /// Maximum distance at which the camera sees the target (m).
    pub camera_range: f64,
    /// Half field of view of the camera, horizontal (rad).
    pub camera_fov_h: f64,
    /// Half field of view of the camera, vertical (rad).
    pub camera_fov_v: f64,
    /// Camera noise standard deviation, relative to the target distance (dimensionless).
    pub camera_noise_rel: f64,
}

/// The nominal values of the specification (also the FMI parameters' start values).
pub const NOMINAL: VehicleParams = VehicleParams {
    mass: 30.0,
    buoyancy_margin: 1.0,
    x_udot: -15.0,
    y_vdot: -15.0,
    z_wdot: -15.0,
    i_z: 0.5,
    n_rdot: -0.1,
    x_u: -8.0,
    y_v: -8.0,
    z_w: -10.0,
    x_uu: -30.0,
    y_vv: -30.0,
    z_ww: -35.0,
    n_r: -1.5,
    n_rr: -3.0,
    thruster_arm: 0.2,
    thrust_fwd: 6.0,
    thrust_rev: 4.0,
    dead_zone: 0.05,
    thruster_tau: 0.2,
    u_max: 0.5,
    w_max: 0.4,
    r_max: 0.5,
    kp_u: 60.0,
    ki_u: 30.0,
    kp_w: 60.0,
    ki_w: 30.0,
    kp_r: 2.0,
    ki_r: 1.0,
    aw_tau: 1.0,
    radius: 0.25,
    sonar_max_range: 6.0,
    sonar_half_angle: 2.5 * DEG,
    sonar_noise_sd: 0.05,
    camera_range: 20.0,
    camera_fov_h: 30.0 * DEG,
    camera_fov_v: 22.5 * DEG,
    camera_noise_rel: 0.02,
};

const DEG: f64 = std::f64::consts::PI / 180.0;

impl Default for VehicleParams {
    fn default() -> Self {
        NOMINAL
    }
}

/// A parameter value a simulation cannot run with; the message names the parameter (it is the
/// message the FMU face logs).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("parameter {name} must be positive and finite, got {}", state_codec::Short(*.value))]
    NotPositive { name: &'static str, value: f64 },
    #[error("parameter {name} must be non-negative and finite, got {}", state_codec::Short(*.value))]
    Negative { name: &'static str, value: f64 },
    /// At or above its bound (`limit`, with its unit).
    #[error("parameter {name} must be below {limit}, got {}", state_codec::Short(*.value))]
    TooLarge {
        name: &'static str,
        limit: &'static str,
        value: f64,
    },
}

impl VehicleParams {
    /// Checks the values a simulation cannot run with; the error names the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("mass", self.mass),
            ("mass - X_udot", self.mass - self.x_udot),
            ("mass - Y_vdot", self.mass - self.y_vdot),
            ("mass - Z_wdot", self.mass - self.z_wdot),
            ("I_z - N_rdot", self.i_z - self.n_rdot),
            ("thruster_tau", self.thruster_tau),
            ("thruster_arm", self.thruster_arm),
            ("thrust_fwd", self.thrust_fwd),
            ("thrust_rev", self.thrust_rev),
            ("aw_tau", self.aw_tau),
            ("radius", self.radius),
            ("sonar_max_range", self.sonar_max_range),
            ("camera_range", self.camera_range),
            ("camera_fov_h", self.camera_fov_h),
            ("camera_fov_v", self.camera_fov_v),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(ParamError::NotPositive { name, value: v });
            }
        }
        let non_negative = [
            ("dead_zone", self.dead_zone),
            ("sonar_half_angle", self.sonar_half_angle),
            ("sonar_noise_sd", self.sonar_noise_sd),
            ("camera_noise_rel", self.camera_noise_rel),
            ("u_max", self.u_max),
            ("w_max", self.w_max),
            ("r_max", self.r_max),
        ];
        for (name, v) in non_negative {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(ParamError::Negative { name, value: v });
            }
        }
        if self.dead_zone >= 1.0 {
            return Err(ParamError::TooLarge {
                name: "dead_zone",
                limit: "1",
                value: self.dead_zone,
            });
        }
        if self.sonar_half_angle >= 0.5 {
            return Err(ParamError::TooLarge {
                name: "sonar_half_angle",
                limit: "0.5 rad",
                value: self.sonar_half_angle,
            });
        }
        Ok(())
    }
}

/// Values derived once from [`VehicleParams`] for the inner loop: the diagonal of M and the
/// reciprocals the derivative function multiplies by (it divides by nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub p: VehicleParams,
    /// M = diag(m − X_u̇, m − Y_v̇, m − Z_ẇ, I_z − N_ṙ).
    pub m: [f64; 4],
    pub inv_m: [f64; 4],
    pub inv_thruster_tau: f64,
    /// 1 / (2·thruster_arm).
    pub inv_two_arm: f64,
    pub inv_thrust_fwd: f64,
    pub inv_thrust_rev: f64,
    /// The forces at the dead zone's edges, `T_fwd·dz²` and `T_rev·dz²` (N).
    pub dead_zone_fwd: f64,
    pub dead_zone_rev: f64,
    /// Back-calculation gains 1 / (K_i·aw_tau) for surge, heave, yaw (0 when K_i = 0).
    pub aw_gain: [f64; 3],
}

impl Coefficients {
    #[must_use]
    pub fn new(p: &VehicleParams) -> Self {
        let m = [
            p.mass - p.x_udot,
            p.mass - p.y_vdot,
            p.mass - p.z_wdot,
            p.i_z - p.n_rdot,
        ];
        let aw = |ki: f64| if ki > 0.0 { 1.0 / (ki * p.aw_tau) } else { 0.0 };
        Self {
            p: *p,
            m,
            inv_m: m.map(|x| 1.0 / x),
            inv_thruster_tau: 1.0 / p.thruster_tau,
            inv_two_arm: 1.0 / (2.0 * p.thruster_arm),
            inv_thrust_fwd: 1.0 / p.thrust_fwd,
            inv_thrust_rev: 1.0 / p.thrust_rev,
            dead_zone_fwd: p.thrust_fwd * (p.dead_zone * p.dead_zone),
            dead_zone_rev: p.thrust_rev * (p.dead_zone * p.dead_zone),
            aw_gain: [aw(p.ki_u), aw(p.ki_w), aw(p.ki_r)],
        }
    }
}

impl From<&VehicleParams> for Coefficients {
    fn from(p: &VehicleParams) -> Self {
        Self::new(p)
    }
}
