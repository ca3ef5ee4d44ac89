//! `modelDescription.xml` generated from a [`ModelInfo`], the interface GUID, and [`validate`],
//! which checks that a declaration is legal FMI 2.0 before anything is generated from it.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use crate::model::{Causality, Initial, ModelInfo, Start, VarType, Variable};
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

/// The complete `modelDescription.xml` text for `info`.
#[must_use]
pub fn model_description(info: &ModelInfo) -> String {
    let mut x = String::with_capacity(256 + 400 * info.variables.len());
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<fmiModelDescription\n  fmiVersion=\"2.0\"");
    attr_nl(&mut x, "modelName", info.model_name);
    attr_nl(&mut x, "guid", &guid(info));
    if !info.description.is_empty() {
        attr_nl(&mut x, "description", info.description);
    }
    if !info.author.is_empty() {
        attr_nl(&mut x, "author", info.author);
    }
    if !info.version.is_empty() {
        attr_nl(&mut x, "version", info.version);
    }
    attr_nl(&mut x, "generationTool", GENERATION_TOOL);
    attr_nl(&mut x, "variableNamingConvention", "flat");
    if let Some(me) = info.model_exchange {
        attr_nl(
            &mut x,
            "numberOfEventIndicators",
            &me.number_of_event_indicators.to_string(),
        );
    }
    x.push_str(">\n\n");

    if info.model_exchange.is_some() {
        x.push_str("  <ModelExchange");
        attr_nl4(&mut x, "modelIdentifier", info.model_identifier);
        for (name, value) in [
            ("needsExecutionTool", "false"),
            ("completedIntegratorStepNotNeeded", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "true"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ] {
            attr_nl4(&mut x, name, value);
        }
        x.push_str("/>\n\n");
    }

    x.push_str("  <CoSimulation");
    attr_nl4(&mut x, "modelIdentifier", info.model_identifier);
    let variable_step = if info.can_handle_variable_communication_step_size {
        "true"
    } else {
        "false"
    };
    for (name, value) in [
        ("needsExecutionTool", "false"),
        ("canHandleVariableCommunicationStepSize", variable_step),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("providesDirectionalDerivative", "false"),
    ] {
        attr_nl4(&mut x, name, value);
    }
    x.push_str("/>\n\n");

    if !info.units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for u in info.units {
            x.push_str("    <Unit");
            attr(&mut x, "name", u.name);
            x.push_str(">\n      <BaseUnit");
            for (name, exp) in [
                ("kg", u.kg),
                ("m", u.m),
                ("s", u.s),
                ("A", u.a),
                ("K", u.k),
                ("mol", u.mol),
                ("cd", u.cd),
                ("rad", u.rad),
            ] {
                if exp != 0 {
                    attr(&mut x, name, &exp.to_string());
                }
            }
            // `factor` 0 is how `Unit::default()` spells "not given": the default 1 applies.
            if u.factor != 0.0 && u.factor != 1.0 {
                attr(&mut x, "factor", &real(u.factor));
            }
            if u.offset != 0.0 {
                attr(&mut x, "offset", &real(u.offset));
            }
            x.push_str("/>\n    </Unit>\n");
        }
        x.push_str("  </UnitDefinitions>\n\n");
    }

    x.push_str("  <LogCategories>\n");
    for (name, description) in log_categories(info) {
        x.push_str("    <Category");
        attr(&mut x, "name", name);
        if !description.is_empty() {
            attr(&mut x, "description", description);
        }
        x.push_str("/>\n");
    }
    x.push_str("  </LogCategories>\n\n");

    let de = &info.default_experiment;
    x.push_str("  <DefaultExperiment");
    attr(&mut x, "startTime", &real(de.start_time));
    attr(&mut x, "stopTime", &real(de.stop_time));
    if let Some(tol) = de.tolerance {
        attr(&mut x, "tolerance", &real(tol));
    }
    attr(&mut x, "stepSize", &real(de.step_size));
    x.push_str("/>\n\n");

    let index = real_index_by_vr(info);
    x.push_str("  <ModelVariables>\n");
    for (i, v) in info.variables.iter().enumerate() {
        let _ = writeln!(x, "    <!-- {} -->", i + 1);
        x.push_str("    <ScalarVariable");
        attr(&mut x, "name", v.name);
        attr(&mut x, "valueReference", &v.vr.to_string());
        if !v.description.is_empty() {
            attr(&mut x, "description", v.description);
        }
        attr(&mut x, "causality", v.causality.name());
        attr(&mut x, "variability", v.variability.name());
        if let Some(initial) = v.initial {
            attr(&mut x, "initial", initial.name());
        }
        x.push_str(">\n      <");
        x.push_str(v.ty.name());
        match v.ty {
            VarType::Real => {
                if let Some(unit) = v.unit {
                    attr(&mut x, "unit", unit);
                }
                if let Some(min) = v.min {
                    attr(&mut x, "min", &real(min));
                }
                if let Some(max) = v.max {
                    attr(&mut x, "max", &real(max));
                }
                if let Some(nominal) = v.nominal {
                    attr(&mut x, "nominal", &real(nominal));
                }
                if let Some(of) = v.derivative_of {
                    if let Some(&idx) = index.get(&of) {
                        attr(&mut x, "derivative", &idx.to_string());
                    }
                }
            }
            VarType::Integer => {
                if let Some(min) = v.min {
                    attr(&mut x, "min", &integer(min));
                }
                if let Some(max) = v.max {
                    attr(&mut x, "max", &integer(max));
                }
            }
            VarType::Boolean | VarType::String => {}
        }
        match v.start {
            Start::None => {}
            Start::Real(s) => attr(&mut x, "start", &real(s)),
            Start::Integer(s) => attr(&mut x, "start", &s.to_string()),
            Start::Boolean(s) => attr(&mut x, "start", if s { "true" } else { "false" }),
            Start::String(s) => attr(&mut x, "start", s),
        }
        x.push_str("/>\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n\n");

    let structure = ModelStructure::of(info);
    x.push_str("  <ModelStructure>\n");
    for (element, list) in [
        ("Outputs", &structure.outputs),
        ("Derivatives", &structure.derivatives),
        ("InitialUnknowns", &structure.initial_unknowns),
    ] {
        if list.is_empty() {
            continue;
        }
        let _ = writeln!(x, "    <{element}>");
        for idx in list {
            let _ = writeln!(x, "      <Unknown index=\"{idx}\"/>");
        }
        let _ = writeln!(x, "    </{element}>");
    }
    x.push_str("  </ModelStructure>\n\n</fmiModelDescription>\n");
    x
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

/// An f64 as `xs:double`: Rust's shortest round-trip form, with the schema's spelling of the
/// special values.
#[must_use]
pub fn real(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == f64::INFINITY {
        "INF".into()
    } else if v == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{v}")
    }
}

fn integer(v: f64) -> String {
    format!("{}", v as i64)
}

fn attr(x: &mut String, name: &str, value: &str) {
    x.push(' ');
    attr_bare(x, name, value);
}

fn attr_bare(x: &mut String, name: &str, value: &str) {
    x.push_str(name);
    x.push_str("=\"");
    escape_into(x, value);
    x.push('"');
}

/// An attribute on its own line, indented for the root element.
fn attr_nl(x: &mut String, name: &str, value: &str) {
    x.push_str("\n  ");
    attr_bare(x, name, value);
}

/// An attribute on its own line, indented for a child of the root.
fn attr_nl4(x: &mut String, name: &str, value: &str) {
    x.push_str("\n    ");
    attr_bare(x, name, value);
}

/// Escapes text for a double-quoted attribute; characters XML 1.0 cannot carry are dropped.
pub(crate) fn escape_into(x: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '&' => x.push_str("&amp;"),
            '<' => x.push_str("&lt;"),
            '>' => x.push_str("&gt;"),
            '"' => x.push_str("&quot;"),
            '\'' => x.push_str("&apos;"),
            '\n' => x.push_str("&#10;"),
            '\r' => x.push_str("&#13;"),
            '\t' => x.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => x.push(c),
        }
    }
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
    fn escaping() {
        let mut s = String::new();
        escape_into(&mut s, "a<b & \"c\" 'd'\n\u{1}");
        assert_eq!(s, "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&#10;");
    }
}
