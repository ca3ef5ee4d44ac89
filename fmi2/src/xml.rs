//! `modelDescription.xml` generated from a [`ModelInfo`] (through the document model of
//! [`crate::model_description`]), the interface GUID, and [`validate`], which checks that a
//! declaration is legal FMI 2.0 before anything is generated from it.

use std::collections::{HashMap, HashSet};

use crate::model::{Causality, Initial, ModelInfo, Start, Unit, VarType, Variable};
use crate::model_description as md;
pub use crate::model_description::real;
use crate::schema::{effective_initial, initial_allowed, initial_rule};

/// The tool name written into `generationTool`.
pub const GENERATION_TOOL: &str = "uris fmi2";

/// Log categories the glue itself sends messages in; they are declared in every
/// modelDescription (after the model's own categories, unless the model declares them itself).
pub const GLUE_LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Warnings of the FMI interface"),
    (
        "logStatusError",
        "Errors of the FMI interface (always sent)",
    ),
];

/// The model's log categories followed by those of [`GLUE_LOG_CATEGORIES`] it does not declare.
#[must_use]
pub fn log_categories(info: &ModelInfo) -> Vec<(&'static str, &'static str)> {
    let mut all: Vec<(&'static str, &'static str)> = info.log_categories.to_vec();
    for &(name, description) in GLUE_LOG_CATEGORIES {
        if !all.iter().any(|&(n, _)| n == name) {
            all.push((name, description));
        }
    }
    all
}

/// The complete `modelDescription.xml` text for `info`: [`description_of`] serialized.
#[must_use]
pub fn model_description(info: &ModelInfo) -> String {
    description_of(info).to_xml()
}

/// The modelDescription of `info` as the document model: the GUID of [`guid`], the capabilities
/// the glue implements, the units, the model's and the glue's log categories, the default
/// experiment, one scalar variable per [`Variable`] (in declaration order, so a variable's
/// 1-based index is its position) and the lists of [`ModelStructure::of`].
#[must_use]
pub fn description_of(info: &ModelInfo) -> md::FmiModelDescription {
    let index = real_index_by_vr(info);
    let unknowns = |list: &[usize]| md::Unknowns {
        unknowns: list
            .iter()
            .map(|&i| md::Unknown {
                index: Some(i),
                ..md::Unknown::default()
            })
            .collect(),
    };
    let structure = ModelStructure::of(info);
    let de = &info.default_experiment;
    md::FmiModelDescription {
        fmi_version: "2.0".into(),
        model_name: text(info.model_name),
        guid: guid(info),
        description: text(info.description),
        author: text(info.author),
        version: text(info.version),
        generation_tool: GENERATION_TOOL.into(),
        variable_naming_convention: Some("flat".into()),
        number_of_event_indicators: info.model_exchange.map(|me| me.number_of_event_indicators),
        model_exchange: info.model_exchange.map(|_| md::ModelExchange {
            model_identifier: text(info.model_identifier),
            needs_execution_tool: false,
            completed_integrator_step_not_needed: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }),
        co_simulation: Some(md::CoSimulation {
            model_identifier: text(info.model_identifier),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: info
                .can_handle_variable_communication_step_size,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }),
        unit_definitions: (!info.units.is_empty()).then(|| md::UnitDefinitions {
            units: info.units.iter().map(unit).collect(),
        }),
        log_categories: Some(md::LogCategories {
            categories: log_categories(info)
                .into_iter()
                .map(|(name, description)| md::Category {
                    name: text(name),
                    description: text(description),
                })
                .collect(),
        }),
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(de.start_time),
            stop_time: Some(de.stop_time),
            tolerance: de.tolerance,
            step_size: Some(de.step_size),
        }),
        model_variables: md::ModelVariables {
            variables: info
                .variables
                .iter()
                .map(|v| scalar_variable(v, &index))
                .collect(),
        },
        model_structure: md::ModelStructure {
            outputs: unknowns(&structure.outputs),
            derivatives: unknowns(&structure.derivatives),
            initial_unknowns: unknowns(&structure.initial_unknowns),
        },
        ..md::FmiModelDescription::default()
    }
}

fn unit(u: &Unit) -> md::Unit {
    md::Unit {
        name: text(u.name),
        base_unit: Some(md::BaseUnit {
            kg: u.kg,
            m: u.m,
            s: u.s,
            a: u.a,
            k: u.k,
            mol: u.mol,
            cd: u.cd,
            rad: u.rad,
            // `factor` 0 is how `Unit::default()` spells "not given": the default 1 applies.
            factor: if u.factor == 0.0 { 1.0 } else { u.factor },
            offset: u.offset,
        }),
    }
}

/// The scalar variable of `v`; `index` is the 1-based index of each Real by value reference
/// (for `derivative`). A start value of another kind than the type (which [`validate`] refuses)
/// is not written.
fn scalar_variable(v: &Variable, index: &HashMap<u32, usize>) -> md::ScalarVariable {
    let mut sv = md::ScalarVariable {
        name: text(v.name),
        value_reference: Some(v.vr),
        description: text(v.description),
        causality: v.causality,
        variability: v.variability,
        initial: v.initial,
        ..md::ScalarVariable::default()
    };
    // Integer bounds are declared as f64; `validate` checks they are integers in range.
    let integer = |b: Option<f64>| b.map(|b| b as i32);
    match v.ty {
        VarType::Real => {
            sv.real = Some(md::RealType {
                unit: v.unit.map(text),
                min: v.min,
                max: v.max,
                nominal: v.nominal,
                derivative: v.derivative_of.and_then(|of| index.get(&of).copied()),
                start: match v.start {
                    Start::Real(s) => Some(s),
                    _ => None,
                },
                ..md::RealType::default()
            });
        }
        VarType::Integer => {
            sv.integer = Some(md::IntegerType {
                min: integer(v.min),
                max: integer(v.max),
                start: match v.start {
                    Start::Integer(s) => Some(s),
                    _ => None,
                },
                ..md::IntegerType::default()
            });
        }
        VarType::Boolean => {
            sv.boolean = Some(md::BooleanType {
                start: match v.start {
                    Start::Boolean(s) => Some(s),
                    _ => None,
                },
                ..md::BooleanType::default()
            });
        }
        VarType::String => {
            sv.string = Some(md::StringType {
                start: match v.start {
                    Start::String(s) => Some(text(s)),
                    _ => None,
                },
                ..md::StringType::default()
            });
        }
    }
    sv
}

/// `s` as an attribute value every XML parser reads back alike: without the characters XML 1.0
/// cannot carry (C0 controls other than tab, line feed and carriage return; U+FFFE, U+FFFF), and
/// with tab, line feed and carriage return as spaces (what a conforming parser makes of them in
/// an attribute; the serializer writes them as they are). The serializer escapes `& < > " '`.
fn text(s: &str) -> String {
    s.chars()
        .filter(|&c| {
            !(((c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r'))
                || c == '\u{FFFE}'
                || c == '\u{FFFF}')
        })
        .map(|c| {
            if matches!(c, '\t' | '\n' | '\r') {
                ' '
            } else {
                c
            }
        })
        .collect()
}

/// The 1-based indices of `<ModelStructure>`, each list in ascending order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelStructure {
    pub outputs: Vec<usize>,
    /// State derivatives; their order is the order of the continuous state vector in ME.
    pub derivatives: Vec<usize>,
    pub initial_unknowns: Vec<usize>,
}

impl ModelStructure {
    /// Outputs: every `causality = output`. Derivatives: every variable with `derivative_of`.
    /// InitialUnknowns (FMI 2.0 §2.2.8): outputs with initial approx/calculated, calculated
    /// parameters, and continuous states and state derivatives with initial approx/calculated.
    #[must_use]
    pub fn of(info: &ModelInfo) -> Self {
        let vars = info.variables;
        let states: HashSet<u32> = vars.iter().filter_map(|v| v.derivative_of).collect();
        let is_state = |v: &Variable| v.ty == VarType::Real && states.contains(&v.vr);
        let not_exact = |v: &Variable| {
            matches!(
                effective_initial(v),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        let mut s = Self::default();
        for (i, v) in vars.iter().enumerate() {
            let idx = i + 1;
            if v.causality == Causality::Output {
                s.outputs.push(idx);
            }
            if v.derivative_of.is_some() {
                s.derivatives.push(idx);
            }
            let initial_unknown = (v.causality == Causality::Output && not_exact(v))
                || v.causality == Causality::CalculatedParameter
                || ((is_state(v) || v.derivative_of.is_some()) && not_exact(v));
            if initial_unknown {
                s.initial_unknowns.push(idx);
            }
        }
        s
    }
}

/// The continuous states in ME order: for each entry of `Derivatives`, the variable it is the
/// derivative of, as an index into `info.variables`.
#[must_use]
pub fn state_indices(info: &ModelInfo) -> Vec<usize> {
    let index = real_index_by_vr(info);
    info.variables
        .iter()
        .filter_map(|v| v.derivative_of)
        .filter_map(|of| index.get(&of).map(|&i| i - 1))
        .collect()
}

/// A stable GUID of the interface: FNV-1a (128 bit) over the model identifier, every variable's
/// name, value reference, type, causality, variability, initial and start, and whether Model
/// Exchange is offered. Formatted `{8-4-4-4-12}` in lower-case hex.
#[must_use]
pub fn guid(info: &ModelInfo) -> String {
    let mut h = Fnv128::new();
    h.field(b"fmi2-guid-v1");
    h.field(info.model_identifier.as_bytes());
    h.field(&[u8::from(info.model_exchange.is_some())]);
    if let Some(me) = info.model_exchange {
        h.field(&(me.number_of_event_indicators as u64).to_le_bytes());
    }
    for v in info.variables {
        h.field(v.name.as_bytes());
        h.field(&v.vr.to_le_bytes());
        h.field(v.ty.name().as_bytes());
        h.field(v.causality.name().as_bytes());
        h.field(v.variability.name().as_bytes());
        h.field(v.initial.map_or("", Initial::name).as_bytes());
        match v.start {
            Start::None => h.field(b"-"),
            Start::Real(s) => h.field(&s.to_bits().to_le_bytes()),
            Start::Integer(s) => h.field(&s.to_le_bytes()),
            Start::Boolean(s) => h.field(&[u8::from(s)]),
            Start::String(s) => h.field(s.as_bytes()),
        }
    }
    let d = h.0;
    let hex = format!("{d:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// FNV-1a, 128 bit; each field is followed by its length so that concatenations cannot collide.
struct Fnv128(u128);

impl Fnv128 {
    const OFFSET: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;

    fn new() -> Self {
        Self(Self::OFFSET)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &byte in b {
            self.0 ^= u128::from(byte);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }
    fn field(&mut self, b: &[u8]) {
        self.bytes(b);
        self.bytes(&(b.len() as u64).to_le_bytes());
    }
}

/// Checks that the declaration is legal FMI 2.0; the message names every problem found.
///
/// Checked: unique names and unique (type, value reference) pairs; start kinds match types;
/// causality/variability combination and `initial` legal per the standard's table; start present
/// exactly where the standard requires or allows it (inputs and initial exact/approx need one,
/// calculated and independent must not have one); units declared and used on Reals only;
/// min ≤ start ≤ max; min/max/nominal only where the type has them; `derivative_of` names a
/// continuous Real state; log category names unique; at most one independent variable.
pub fn validate(info: &ModelInfo) -> Result<(), String> {
    let mut errors: Vec<String> = Vec::new();
    let mut names = HashSet::new();
    let mut refs = HashSet::new();
    let units: HashSet<&str> = info.units.iter().map(|u| u.name).collect();
    if units.len() != info.units.len() {
        errors.push("unit names are not unique".into());
    }
    if info.model_identifier.is_empty()
        || !info
            .model_identifier
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
        || info
            .model_identifier
            .starts_with(|c: char| c.is_ascii_digit())
    {
        errors.push(format!(
            "modelIdentifier {:?} is not a C identifier",
            info.model_identifier
        ));
    }
    let reals: HashMap<u32, &Variable> = info
        .variables
        .iter()
        .filter(|v| v.ty == VarType::Real)
        .map(|v| (v.vr, v))
        .collect();
    let mut independents = 0;
    for v in info.variables {
        let mut err =
            |msg: String| errors.push(format!("variable {:?} (vr {}): {msg}", v.name, v.vr));
        if v.name.is_empty() {
            err("empty name".into());
        }
        if !names.insert(v.name) {
            err("duplicate name".into());
        }
        if !refs.insert((v.ty, v.vr)) {
            err(format!(
                "duplicate value reference for type {}",
                v.ty.name()
            ));
        }
        let kind_ok = matches!(
            (v.ty, v.start),
            (_, Start::None)
                | (VarType::Real, Start::Real(_))
                | (VarType::Integer, Start::Integer(_))
                | (VarType::Boolean, Start::Boolean(_))
                | (VarType::String, Start::String(_))
        );
        if !kind_ok {
            err(format!(
                "start value {:?} does not match type {}",
                v.start,
                v.ty.name()
            ));
        }
        if let Start::Real(s) = v.start {
            if !s.is_finite() {
                err(format!("start value {s} is not finite"));
            }
        }
        if v.causality == Causality::Independent {
            independents += 1;
        }
        match initial_rule(v.causality, v.variability) {
            None => err(format!(
                "causality {} with variability {} is not allowed",
                v.causality.name(),
                v.variability.name()
            )),
            Some(rule) => {
                if let Some(initial) = v.initial {
                    if !initial_allowed(rule, initial) {
                        err(format!(
                            "initial={} is not allowed for causality {} with variability {}",
                            initial.name(),
                            v.causality.name(),
                            v.variability.name()
                        ));
                    }
                }
                let needs_start = v.causality == Causality::Input
                    || matches!(effective_initial(v), Some(Initial::Exact | Initial::Approx));
                let forbids_start = v.causality == Causality::Independent
                    || effective_initial(v) == Some(Initial::Calculated);
                if needs_start && v.start == Start::None {
                    err("a start value is required".into());
                }
                if forbids_start && v.start != Start::None {
                    err("a start value is not allowed (initial is calculated or causality independent)".into());
                }
            }
        }
        if v.causality == Causality::Independent && v.ty != VarType::Real {
            err("the independent variable must be a Real".into());
        }
        match v.unit {
            Some(u) if v.ty != VarType::Real => err(format!("unit {u:?} on a non-Real variable")),
            Some(u) if !units.contains(u) => {
                err(format!("unit {u:?} is not declared in UnitDefinitions"))
            }
            _ => {}
        }
        match v.ty {
            VarType::Real => {}
            VarType::Integer => {
                for (what, b) in [("min", v.min), ("max", v.max)] {
                    if let Some(b) = b {
                        if b.fract() != 0.0 || b < f64::from(i32::MIN) || b > f64::from(i32::MAX) {
                            err(format!("{what} {b} is not an Integer"));
                        }
                    }
                }
                if v.nominal.is_some() {
                    err("nominal on an Integer".into());
                }
            }
            VarType::Boolean | VarType::String => {
                if v.min.is_some() || v.max.is_some() || v.nominal.is_some() {
                    err(format!("min/max/nominal on a {}", v.ty.name()));
                }
            }
        }
        if let (Some(lo), Some(hi)) = (v.min, v.max) {
            if lo > hi {
                err(format!("min {lo} > max {hi}"));
            }
        }
        let start_num = match v.start {
            Start::Real(s) => Some(s),
            Start::Integer(s) => Some(f64::from(s)),
            _ => None,
        };
        if let Some(s) = start_num {
            if v.min.is_some_and(|lo| s < lo) || v.max.is_some_and(|hi| s > hi) {
                err(format!("start {s} outside [min, max]"));
            }
        }
        if let Some(n) = v.nominal {
            if !(n.is_finite() && n > 0.0) {
                err(format!("nominal {n} must be finite and > 0"));
            }
        }
        if let Some(of) = v.derivative_of {
            if v.ty != VarType::Real || v.variability != crate::model::Variability::Continuous {
                err("a derivative must be a continuous Real".into());
            }
            match reals.get(&of) {
                None => err(format!(
                    "derivative_of {of} is not the value reference of a Real variable"
                )),
                Some(state) if state.variability != crate::model::Variability::Continuous => {
                    err(format!(
                        "derivative_of {of} ({:?}) is not a continuous state",
                        state.name
                    ));
                }
                Some(state) if state.vr == v.vr => {
                    err("a variable cannot be its own derivative".into())
                }
                Some(_) => {}
            }
        }
    }
    if independents > 1 {
        errors.push("more than one independent variable".into());
    }
    let mut seen_states = HashSet::new();
    for v in info.variables {
        if let Some(of) = v.derivative_of {
            if !seen_states.insert(of) {
                errors.push(format!(
                    "two derivatives declared for the state with vr {of}"
                ));
            }
        }
    }
    let mut cats = HashSet::new();
    for &(name, _) in info.log_categories {
        if !cats.insert(name) {
            errors.push(format!("log category {name:?} declared twice"));
        }
    }
    let de = &info.default_experiment;
    if !(de.start_time.is_finite() && de.stop_time.is_finite() && de.stop_time >= de.start_time) {
        errors.push("DefaultExperiment: stopTime must be finite and >= startTime".into());
    }
    if !(de.step_size.is_finite() && de.step_size > 0.0) {
        errors.push("DefaultExperiment: stepSize must be finite and > 0".into());
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("; "))
    }
}

/// 1-based index of each Real variable by value reference.
fn real_index_by_vr(info: &ModelInfo) -> HashMap<u32, usize> {
    info.variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.ty == VarType::Real)
        .map(|(i, v)| (v.vr, i + 1))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_render_as_xs_double() {
        for (v, s) in [
            (1e-4, "0.0001"),
            (100000.0, "100000"),
            (0.5, "0.5"),
            (-2.0, "-2"),
            (f64::INFINITY, "INF"),
            (f64::NEG_INFINITY, "-INF"),
        ] {
            assert_eq!(real(v), s);
        }
        // Round trip through the text.
        for v in [1e-300, 1.0 / 3.0, 6.02214076e23, -1e-7] {
            assert_eq!(real(v).parse::<f64>().unwrap(), v);
        }
    }

    #[test]
    fn attributes_are_escaped_and_unwritable_characters_dropped() {
        assert_eq!(text("a\u{1}b\tc\u{FFFF}\nd"), "ab c d");
        let sv = md::ScalarVariable {
            name: text("a<b & \"c\" 'd'\u{1}"),
            value_reference: Some(0),
            string: Some(md::StringType::default()),
            ..md::ScalarVariable::default()
        };
        let xml = md::FmiModelDescription {
            model_variables: md::ModelVariables {
                variables: vec![sv.clone()],
            },
            ..md::FmiModelDescription::default()
        }
        .to_xml();
        assert!(
            xml.contains(r#"name="a&lt;b &amp; &quot;c&quot; &apos;d&apos;""#),
            "{xml}"
        );
        let back = md::FmiModelDescription::from_xml(&xml).unwrap();
        assert_eq!(back.model_variables.variables, [sv]);
    }
}
