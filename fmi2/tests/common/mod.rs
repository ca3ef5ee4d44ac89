//! A small first-order model for the glue tests: `dx/dt = (k·u − x)/tau`, `y = x`, with one
//! continuous state, one event indicator (`x − 1`) and a `mode` parameter that makes `do_step`
//! fail (1) or panic (2).
#![allow(dead_code)]

use fmi2::state::{Reader, Writer};
use fmi2::{
    Causality as C, DefaultExperiment, Environment, EventUpdate, Initial, LogLevel, Logger, Model,
    ModelError, ModelExchangeInfo, ModelInfo, ModelResult, Start, Unit, ValueReference, VarType,
    Variability as V, Variable,
};

pub const TAU: ValueReference = 0;
pub const K: ValueReference = 1;
pub const U: ValueReference = 2;
pub const Y: ValueReference = 3;
pub const X: ValueReference = 4;
pub const DER_X: ValueReference = 5;
pub const LABEL: ValueReference = 6;
pub const MODE: ValueReference = 7;
pub const ABOVE: ValueReference = 8;
pub const GAIN2: ValueReference = 9;
pub const PI: ValueReference = 10;

const fn var(
    name: &'static str,
    vr: ValueReference,
    ty: VarType,
    c: C,
    v: V,
    start: Start,
) -> Variable {
    Variable::new(name, vr, ty, c, v, start, "")
}

pub static VARIABLES: &[Variable] = &[
    Variable {
        unit: Some("s"),
        min: Some(1e-3),
        description: "time constant",
        ..var(
            "tau",
            TAU,
            VarType::Real,
            C::Parameter,
            V::Fixed,
            Start::Real(1.0),
        )
    },
    Variable {
        description: "gain",
        ..var(
            "k",
            K,
            VarType::Real,
            C::Parameter,
            V::Tunable,
            Start::Real(2.0),
        )
    },
    var(
        "u",
        U,
        VarType::Real,
        C::Input,
        V::Continuous,
        Start::Real(0.0),
    ),
    Variable {
        unit: Some("m"),
        ..var("y", Y, VarType::Real, C::Output, V::Continuous, Start::None)
    },
    Variable {
        unit: Some("m"),
        nominal: Some(2.0),
        initial: Some(Initial::Exact),
        ..var(
            "x",
            X,
            VarType::Real,
            C::Local,
            V::Continuous,
            Start::Real(0.5),
        )
    },
    Variable {
        unit: Some("m/s"),
        derivative_of: Some(X),
        ..var(
            "der(x)",
            DER_X,
            VarType::Real,
            C::Local,
            V::Continuous,
            Start::None,
        )
    },
    var(
        "label",
        LABEL,
        VarType::String,
        C::Parameter,
        V::Fixed,
        Start::String("a <b> & \"c\""),
    ),
    Variable {
        min: Some(0.0),
        max: Some(3.0),
        ..var(
            "mode",
            MODE,
            VarType::Integer,
            C::Parameter,
            V::Fixed,
            Start::Integer(0),
        )
    },
    var(
        "above",
        ABOVE,
        VarType::Boolean,
        C::Output,
        V::Discrete,
        Start::None,
    ),
    var(
        "gain2",
        GAIN2,
        VarType::Real,
        C::CalculatedParameter,
        V::Fixed,
        Start::None,
    ),
    var(
        "pi",
        PI,
        VarType::Real,
        C::Local,
        V::Constant,
        Start::Real(std::f64::consts::PI),
    ),
];

pub static UNITS: &[Unit] = &[
    Unit {
        s: 1,
        ..Unit::new("s")
    },
    Unit {
        m: 1,
        ..Unit::new("m")
    },
    Unit {
        m: 1,
        s: -1,
        ..Unit::new("m/s")
    },
];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "Dummy",
    model_identifier: "dummy",
    description: "first-order test system",
    author: "fmi2 tests",
    version: "1.0",
    variables: VARIABLES,
    units: UNITS,
    log_categories: &[
        ("logModel", "model messages"),
        ("logEvents", "event messages"),
    ],
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 100000.0,
        step_size: 1.0,
        tolerance: Some(1e-4),
    },
    can_handle_variable_communication_step_size: true,
    model_exchange: Some(ModelExchangeInfo {
        number_of_event_indicators: 1,
    }),
};

#[derive(Clone, Debug, PartialEq)]
pub struct Dummy {
    pub tau: f64,
    pub k: f64,
    pub u: f64,
    pub x: f64,
    pub label: String,
    pub mode: i32,
    pub t: f64,
    pub steps: u64,
    pub has_resources: bool,
}

impl Model for Dummy {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(env: &Environment, log: &dyn Logger) -> ModelResult<Self> {
        if let Some(dir) = &env.resource_dir {
            log.log(
                LogLevel::Ok,
                "logModel",
                &format!("resources in {}", dir.display()),
            );
        }
        Ok(Self {
            tau: 1.0,
            k: 2.0,
            u: 0.0,
            x: 0.5,
            label: "a <b> & \"c\"".into(),
            mode: 0,
            t: 0.0,
            steps: 0,
            has_resources: env.resource_dir.is_some(),
        })
    }
    fn get_real(&self, vr: ValueReference) -> f64 {
        match vr {
            TAU => self.tau,
            K => self.k,
            U => self.u,
            Y | X => self.x,
            DER_X => (self.k * self.u - self.x) / self.tau,
            GAIN2 => 2.0 * self.k,
            PI => std::f64::consts::PI,
            _ => unreachable!("the glue checks value references"),
        }
    }
    fn get_integer(&self, _vr: ValueReference) -> i32 {
        self.mode
    }
    fn get_boolean(&self, _vr: ValueReference) -> bool {
        self.x > 1.0
    }
    fn get_string(&self, _vr: ValueReference) -> String {
        self.label.clone()
    }
    fn set_real(&mut self, vr: ValueReference, value: f64) -> ModelResult {
        match vr {
            TAU if value <= 0.0 => return Err(format!("tau must be > 0, got {value}").into()),
            TAU => self.tau = value,
            K => self.k = value,
            U => self.u = value,
            X => self.x = value,
            _ => unreachable!("the glue checks set permissions"),
        }
        Ok(())
    }
    fn set_integer(&mut self, _vr: ValueReference, value: i32) -> ModelResult {
        self.mode = value;
        Ok(())
    }
    fn set_boolean(&mut self, _vr: ValueReference, _value: bool) -> ModelResult {
        unreachable!("no settable Boolean")
    }
    fn set_string(&mut self, _vr: ValueReference, value: &str) -> ModelResult {
        self.label = value.to_string();
        Ok(())
    }
    fn enter_initialization(&mut self, start_time: f64, _log: &dyn Logger) -> ModelResult {
        self.t = start_time;
        Ok(())
    }
    fn exit_initialization(&mut self, log: &dyn Logger) -> ModelResult {
        log.log(LogLevel::Ok, "logModel", "initialized");
        log.log(LogLevel::Ok, "logEvents", "no events yet");
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> ModelResult {
        match self.label.as_str() {
            "discard" => return Err(ModelError::discard("label discard makes the step discard")),
            "fatal" => return Err(ModelError::fatal("label fatal makes the step fatal")),
            _ => {}
        }
        match self.mode {
            1 => return Err("mode 1 makes the step fail".into()),
            2 => panic!("mode 2 makes the step panic"),
            3 => log.log(LogLevel::Warning, "logModel", "mode 3 warns"),
            _ => {}
        }
        let target = self.k * self.u;
        self.x = target + (self.x - target) * (-h / self.tau).exp();
        self.t = t + h;
        self.steps += 1;
        Ok(())
    }
    fn serialize(&self, out: &mut Writer) {
        out.f64(self.tau);
        out.f64(self.k);
        out.f64(self.u);
        out.f64(self.x);
        out.str(&self.label);
        out.i32(self.mode);
        out.f64(self.t);
        out.u64(self.steps);
    }
    fn deserialize(&mut self, input: &mut Reader<'_>) -> ModelResult {
        self.tau = input.f64()?;
        self.k = input.f64()?;
        self.u = input.f64()?;
        self.x = input.f64()?;
        self.label = input.str()?;
        self.mode = input.i32()?;
        self.t = input.f64()?;
        self.steps = input.u64()?;
        Ok(())
    }
    fn number_of_states(&self) -> usize {
        1
    }
    fn set_time(&mut self, t: f64) {
        self.t = t;
    }
    fn get_states(&self, x: &mut [f64]) {
        x[0] = self.x;
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x = x[0];
    }
    fn get_nominals(&self, nominals: &mut [f64]) {
        nominals[0] = 2.0;
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) {
        dx[0] = (self.k * self.u - self.x) / self.tau;
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) {
        z[0] = self.x - 1.0;
    }
    fn event_update(&mut self, log: &dyn Logger) -> ModelResult<EventUpdate> {
        log.log(LogLevel::Ok, "logEvents", "event update");
        Ok(EventUpdate {
            next_event_time: Some(self.t + 10.0),
            ..EventUpdate::default()
        })
    }
    fn completed_integrator_step(&mut self) -> bool {
        self.x > 5.0
    }
}

/// A model without Model Exchange, to check that ME instantiation is refused.
#[derive(Clone)]
pub struct CsOnly(pub Dummy);

pub static CS_ONLY_INFO: ModelInfo = ModelInfo {
    model_identifier: "cs_only",
    model_exchange: None,
    ..INFO
};

impl Model for CsOnly {
    fn info() -> &'static ModelInfo {
        &CS_ONLY_INFO
    }
    fn new(env: &Environment, log: &dyn Logger) -> ModelResult<Self> {
        Dummy::new(env, log).map(CsOnly)
    }
    fn get_real(&self, vr: ValueReference) -> f64 {
        self.0.get_real(vr)
    }
    fn get_integer(&self, vr: ValueReference) -> i32 {
        self.0.get_integer(vr)
    }
    fn get_boolean(&self, vr: ValueReference) -> bool {
        self.0.get_boolean(vr)
    }
    fn get_string(&self, vr: ValueReference) -> String {
        self.0.get_string(vr)
    }
    fn set_real(&mut self, vr: ValueReference, value: f64) -> ModelResult {
        self.0.set_real(vr, value)
    }
    fn set_integer(&mut self, vr: ValueReference, value: i32) -> ModelResult {
        self.0.set_integer(vr, value)
    }
    fn set_boolean(&mut self, vr: ValueReference, value: bool) -> ModelResult {
        self.0.set_boolean(vr, value)
    }
    fn set_string(&mut self, vr: ValueReference, value: &str) -> ModelResult {
        self.0.set_string(vr, value)
    }
    fn exit_initialization(&mut self, log: &dyn Logger) -> ModelResult {
        self.0.exit_initialization(log)
    }
    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> ModelResult {
        self.0.do_step(t, h, log)
    }
    fn serialize(&self, out: &mut Writer) {
        self.0.serialize(out);
    }
    fn deserialize(&mut self, input: &mut Reader<'_>) -> ModelResult {
        self.0.deserialize(input)
    }
}
