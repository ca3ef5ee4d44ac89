//! The contract between a model and the FMI glue.
//!
//! A model declares its variables once, as a `&'static [Variable]` inside a [`ModelInfo`], and
//! implements [`Model`]. Everything FMI-specific — argument checks, the call-sequence state
//! machine, value-reference and type validation, causality/variability rules, FMU state framing,
//! logging categories — is done by the glue before the model is called. The model therefore sees
//! only value references that exist and have the type of the call, finite reals, and calls in a
//! legal order.

use std::path::PathBuf;

pub type ValueReference = u32;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

/// `Default` is the standard's default, `local`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

/// `Default` is the standard's default, `continuous`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The standard's spelling of each enumeration value (`modelDescription.xml` attribute values and
/// element names), in both directions; serde writes and reads that spelling (`what` names the
/// attribute in the message for an unknown value).
macro_rules! fmi_names {
    ($ty:ident $what:literal { $($v:ident => $s:literal),* $(,)? }) => {
        impl $ty {
            /// Every value, in the standard's order.
            pub const ALL: &'static [Self] = &[$(Self::$v),*];
            /// The standard's spelling.
            #[must_use]
            pub const fn name(self) -> &'static str {
                match self {
                    $(Self::$v => $s),*
                }
            }
            /// Parses the standard's spelling.
            #[must_use]
            pub fn from_name(s: &str) -> Option<Self> {
                match s {
                    $($s => Some(Self::$v),)*
                    _ => None,
                }
            }
        }

        impl serde::Serialize for $ty {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                Self::from_name(&s).ok_or_else(|| {
                    let known: Vec<&str> = Self::ALL.iter().map(|v| v.name()).collect();
                    serde::de::Error::custom(format!(
                        "unknown {} {s:?} (one of {})",
                        $what,
                        known.join(", ")
                    ))
                })
            }
        }
    };
}

fmi_names!(VarType "type" { Real => "Real", Integer => "Integer", Boolean => "Boolean", String => "String" });
fmi_names!(Causality "causality" {
    Parameter => "parameter",
    CalculatedParameter => "calculatedParameter",
    Input => "input",
    Output => "output",
    Local => "local",
    Independent => "independent",
});
fmi_names!(Variability "variability" {
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Discrete => "discrete",
    Continuous => "continuous",
});
fmi_names!(Initial "initial" { Exact => "exact", Approx => "approx", Calculated => "calculated" });

/// Start value; its kind must match the variable's [`VarType`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    None,
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// One scalar variable, declared once; the modelDescription is generated from this.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub vr: ValueReference,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` lets the default of the standard apply (and omits the attribute).
    pub initial: Option<Initial>,
    pub start: Start,
    /// Name of a unit declared in [`ModelInfo::units`] (Real only).
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Nominal value (Real only), used for continuous states in Model Exchange.
    pub nominal: Option<f64>,
    /// For a state derivative: the value reference of the state it is the derivative of.
    pub derivative_of: Option<ValueReference>,
    pub description: &'static str,
}

impl Variable {
    /// A Real variable with everything optional left empty; refine with struct update syntax.
    #[must_use]
    pub const fn real(
        name: &'static str,
        vr: ValueReference,
        causality: Causality,
        variability: Variability,
        description: &'static str,
    ) -> Self {
        Self::new(
            name,
            vr,
            VarType::Real,
            causality,
            variability,
            Start::None,
            description,
        )
    }

    /// A variable of any type with its start value and everything else optional left empty.
    #[must_use]
    pub const fn new(
        name: &'static str,
        vr: ValueReference,
        ty: VarType,
        causality: Causality,
        variability: Variability,
        start: Start,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            vr,
            ty,
            causality,
            variability,
            initial: None,
            start,
            unit: None,
            min: None,
            max: None,
            nominal: None,
            derivative_of: None,
            description,
        }
    }
}

/// A unit for `<UnitDefinitions>`: exponents of the SI base units, factor and offset.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    /// Conversion factor to the base units; 1 is the default (0 is read as "not given", so that
    /// `..Default::default()` works).
    pub factor: f64,
    pub offset: f64,
}

impl Unit {
    /// A unit with all exponents 0, factor 1 and offset 0; set exponents with struct update syntax.
    #[must_use]
    pub const fn new(name: &'static str) -> Self {
        Self {
            name,
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub tolerance: Option<f64>,
}

/// Model Exchange capabilities; `None` in [`ModelInfo::model_exchange`] means CS only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelExchangeInfo {
    pub number_of_event_indicators: usize,
}

/// Everything the modelDescription says about one FMU.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub variables: &'static [Variable],
    pub units: &'static [Unit],
    /// `(name, description)` of each log category.
    pub log_categories: &'static [(&'static str, &'static str)],
    pub default_experiment: DefaultExperiment,
    pub can_handle_variable_communication_step_size: bool,
    pub model_exchange: Option<ModelExchangeInfo>,
}

/// Severity of a message sent to the importer's logger.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    Ok,
    Warning,
    Error,
}

/// What the glue gives a model for logging: messages go to the importer's logger only when
/// their category is enabled (errors always go).
pub trait Logger {
    fn log(&self, level: LogLevel, category: &str, message: &str);
}

/// What the glue knows at `fmi2Instantiate`, after checking the GUID and decoding the URI.
#[derive(Clone, Debug)]
pub struct Environment {
    pub instance_name: String,
    /// The decoded `fmuResourceLocation`, if the importer gave a `file:` URI.
    pub resource_dir: Option<PathBuf>,
    pub model_exchange: bool,
}

/// How bad a model's failure is; each kind is the `fmi2Status` the glue returns for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// `fmi2Discard`: the call did not do what was asked but the instance is still usable (a
    /// step that could not be completed: the importer may retry it, e.g. with a smaller step).
    Discard,
    /// `fmi2Error`: the call failed; the instance moves to the Error state, from which only
    /// getters, FMU states, `fmi2Reset` and `fmi2FreeInstance` are allowed.
    Error,
    /// `fmi2Fatal`: the instance cannot be used any more; only `fmi2FreeInstance` is allowed.
    Fatal,
}

impl ErrorKind {
    /// The status the glue returns for an error of this kind.
    #[must_use]
    pub const fn status(self) -> crate::types::fmi2Status {
        match self {
            Self::Discard => crate::types::fmi2Status::fmi2Discard,
            Self::Error => crate::types::fmi2Status::fmi2Error,
            Self::Fatal => crate::types::fmi2Status::fmi2Fatal,
        }
    }
}

/// The error of a model call: its kind and the message the glue logs (prefixed with the FMI
/// function's name). A `String`, a `&str` or a [`crate::state::DecodeError`] converts into an
/// [`ErrorKind::Error`], so a model can use `?` on its library's errors and `.into()` on a
/// message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelError {
    pub kind: ErrorKind,
    pub message: String,
}

impl ModelError {
    /// An error of kind `kind`.
    #[must_use]
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
        }
    }
    /// `fmi2Error`.
    #[must_use]
    pub fn error(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Error, message)
    }
    /// `fmi2Discard`.
    #[must_use]
    pub fn discard(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Discard, message)
    }
    /// `fmi2Fatal`.
    #[must_use]
    pub fn fatal(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Fatal, message)
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ModelError {}

impl From<String> for ModelError {
    fn from(message: String) -> Self {
        Self::error(message)
    }
}

impl From<&str> for ModelError {
    fn from(message: &str) -> Self {
        Self::error(message)
    }
}

/// Bytes that are not a state the model wrote: `fmi2Error`, with the codec's message.
impl From<crate::state::DecodeError> for ModelError {
    fn from(e: crate::state::DecodeError) -> Self {
        Self::error(e.to_string())
    }
}

/// The message, for callers that deal in text.
impl From<ModelError> for String {
    fn from(e: ModelError) -> Self {
        e.message
    }
}

/// Result of model calls: an error is logged and returned as the status of its kind.
pub type ModelResult<T = ()> = Result<T, ModelError>;

/// State needed for Model Exchange event handling, filled by `event_update`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    pub terminate: bool,
    pub values_of_states_changed: bool,
    pub next_event_time: Option<f64>,
}

/// The values of `vrs` into `out` for a model that keeps some of its Reals in one table:
/// `table[i]` is the value of reference `first + i`, and `other` answers any reference outside
/// it. A list that is one run of consecutive references inside the table (what a master that
/// reads every output passes, in the order of the model description) is one copy.
#[inline]
pub fn reals_from_table(
    table: &[f64],
    first: ValueReference,
    vrs: &[ValueReference],
    out: &mut [f64],
    other: impl Fn(ValueReference) -> f64,
) {
    let index = |r: ValueReference| r.wrapping_sub(first) as usize;
    if let Some(&r0) = vrs.first() {
        let start = index(r0);
        let run = table.get(start..start.saturating_add(vrs.len()));
        if let Some(run) = run {
            let consecutive = vrs
                .iter()
                .zip(r0..)
                .fold(true, |all, (&r, want)| all & (r == want));
            if consecutive && out.len() == run.len() {
                out.copy_from_slice(run);
                return;
            }
        }
    }
    for (&r, o) in vrs.iter().zip(out.iter_mut()) {
        *o = match table.get(index(r)) {
            Some(&v) => v,
            None => other(r),
        };
    }
}

/// A model the glue can export. `Clone` is used for `fmi2GetFMUstate`.
///
/// Call order guaranteed by the glue: `new` → `set_*` of start values → `enter_initialization`
/// → `set_*`/`get_*` → `exit_initialization` → (`do_step` | ME calls)* → `terminate`.
/// `fmi2Reset` drops the model and calls `new` again.
pub trait Model: Clone + Send + Sized + 'static {
    fn info() -> &'static ModelInfo;
    fn new(env: &Environment, log: &dyn Logger) -> ModelResult<Self>;

    fn get_real(&self, vr: ValueReference) -> f64;
    /// The values of the Real variables `vrs` into `out` (of the same length), as `get_real`
    /// of each would give them. The glue has checked every reference: each is a Real variable
    /// of the model. One `fmi2GetReal` is one call of this, so a model whose values are cheaper
    /// to read together (one borrow of its state, one table built for the whole list)
    /// overrides it; the default asks `get_real` for each.
    fn get_reals(&self, vrs: &[ValueReference], out: &mut [f64]) {
        for (&r, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.get_real(r);
        }
    }
    fn get_integer(&self, vr: ValueReference) -> i32;
    fn get_boolean(&self, vr: ValueReference) -> bool;
    fn get_string(&self, vr: ValueReference) -> String;
    fn set_real(&mut self, vr: ValueReference, value: f64) -> ModelResult;
    fn set_integer(&mut self, vr: ValueReference, value: i32) -> ModelResult;
    fn set_boolean(&mut self, vr: ValueReference, value: bool) -> ModelResult;
    fn set_string(&mut self, vr: ValueReference, value: &str) -> ModelResult;

    fn enter_initialization(&mut self, _start_time: f64, _log: &dyn Logger) -> ModelResult {
        Ok(())
    }
    fn exit_initialization(&mut self, log: &dyn Logger) -> ModelResult;
    /// Advance from `t` to `t + h` (Co-Simulation).
    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> ModelResult;
    fn terminate(&mut self, _log: &dyn Logger) -> ModelResult {
        Ok(())
    }

    /// Model payload of a serialized FMU state (the glue adds header, version and length).
    fn serialize(&self, out: &mut crate::state::Writer);
    fn deserialize(&mut self, input: &mut crate::state::Reader<'_>) -> ModelResult;

    // ---- Model Exchange (only called when `info().model_exchange` is `Some`) ----
    fn number_of_states(&self) -> usize {
        0
    }
    fn set_time(&mut self, _t: f64) {}
    fn get_states(&self, _x: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) {}
    fn get_nominals(&self, nominals: &mut [f64]) {
        nominals.fill(1.0);
    }
    fn get_derivatives(&mut self, _dx: &mut [f64]) {}
    fn get_event_indicators(&mut self, _z: &mut [f64]) {}
    /// Handle events at the current time (state or time events, or initialization).
    fn event_update(&mut self, _log: &dyn Logger) -> ModelResult<EventUpdate> {
        Ok(EventUpdate::default())
    }
    /// Called at every `fmi2CompletedIntegratorStep`; return `true` to request event mode.
    fn completed_integrator_step(&mut self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::reals_from_table;

    /// A run inside the table is one copy; every other list is answered value by value, from
    /// the table or from `other`, with the same numbers.
    #[test]
    fn reals_from_a_table_by_run_and_by_value() {
        let table: Vec<f64> = (0..10).map(|i| f64::from(i) + 0.5).collect();
        let other = |r: u32| -f64::from(r);
        let read = |vrs: &[u32]| {
            let mut out = vec![f64::NAN; vrs.len()];
            reals_from_table(&table, 100, vrs, &mut out, other);
            out
        };
        let want = |vrs: &[u32]| -> Vec<f64> {
            vrs.iter()
                .map(|&r| match r.checked_sub(100) {
                    Some(i) if i < 10 => f64::from(i) + 0.5,
                    _ => -f64::from(r),
                })
                .collect()
        };
        let lists: [&[u32]; 9] = [
            &[],
            &[100, 101, 102, 103, 104, 105, 106, 107, 108, 109],
            &[103, 104, 105],
            &[108, 109, 110],
            &[103, 105, 104],
            &[105, 105],
            &[7, 8],
            &[99, 100],
            &[u32::MAX, 0],
        ];
        for vrs in lists {
            assert_eq!(read(vrs), want(vrs), "{vrs:?}");
        }
    }
}
