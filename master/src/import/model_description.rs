//! `modelDescription.xml` of FMI 2.0, parsed with quick-xml into typed structs.
//!
//! Only what an importer needs is kept: header attributes, the Co-Simulation capabilities, log
//! categories, the default experiment, the scalar variables and the output dependencies of
//! `<ModelStructure>`. Enumeration variables are read as Integer (FMI 2.0 accesses them with the
//! Integer functions).

use std::collections::HashMap;

use fmi2::{Causality, Initial, VarType, Variability};
use quick_xml::events::Event;
use quick_xml::Reader;

use crate::value::Value;
use crate::xml_attrs::{attrs, bool_attr, f64_attr, Attrs};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LogCategory {
    pub name: String,
    pub description: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub ty: VarType,
    /// `true` when declared as `<Enumeration>` (accessed as Integer).
    pub is_enumeration: bool,
    pub start: Option<Value>,
    pub unit: Option<String>,
}

/// One `<Unknown>` of `<ModelStructure><Outputs>`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputDependency {
    /// Index into [`ModelDescription::variables`] (0-based; the XML is 1-based).
    pub variable: usize,
    /// 0-based variable indices; `None` when the attribute is absent (the standard then means
    /// "may depend on all inputs", which says nothing definite).
    pub dependencies: Option<Vec<usize>>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: String,
    pub generation_tool: String,
    pub co_simulation: Option<CoSimulation>,
    /// The model identifier of `<ModelExchange>`, when present.
    pub model_exchange: Option<String>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<ScalarVariable>,
    pub outputs: Vec<OutputDependency>,
    /// `numberOfEventIndicators` (Model Exchange).
    pub number_of_event_indicators: usize,
    /// The state derivatives of `<ModelStructure><Derivatives>`, as indices into
    /// [`ModelDescription::variables`], in the order of the continuous state vector.
    pub derivatives: Vec<usize>,
}

impl ModelDescription {
    /// Looks a variable up by name.
    #[must_use]
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Map from name to index, for repeated look-ups.
    #[must_use]
    pub fn index_by_name(&self) -> HashMap<&str, usize> {
        self.variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.as_str(), i))
            .collect()
    }

    /// Parses the text of a `modelDescription.xml`.
    pub fn parse(xml: &str) -> Result<Self, String> {
        parse(xml)
    }
}

fn causality(s: Option<&str>, what: &str) -> Result<Causality, String> {
    let s = s.unwrap_or("local");
    Causality::from_name(s).ok_or_else(|| format!("{what}: unknown causality {s:?}"))
}

fn variability(s: Option<&str>, what: &str) -> Result<Variability, String> {
    let s = s.unwrap_or("continuous");
    Variability::from_name(s).ok_or_else(|| format!("{what}: unknown variability {s:?}"))
}

fn initial(s: Option<&str>, what: &str) -> Result<Option<Initial>, String> {
    s.map(|s| Initial::from_name(s).ok_or_else(|| format!("{what}: unknown initial {s:?}")))
        .transpose()
}

struct PendingVar {
    attrs: Attrs,
    ty: Option<(VarType, bool, Attrs)>,
    line: usize,
}

fn finish_var(p: PendingVar) -> Result<ScalarVariable, String> {
    let name = p
        .attrs
        .get("name")
        .cloned()
        .ok_or_else(|| format!("ScalarVariable #{} has no name", p.line))?;
    let what = format!("variable {name:?}");
    let vr = p
        .attrs
        .get("valueReference")
        .ok_or_else(|| format!("{what} has no valueReference"))?;
    let value_reference = vr
        .trim()
        .parse::<u32>()
        .map_err(|_| format!("{what}: valueReference {vr:?} is not an unsigned integer"))?;
    let (ty, is_enumeration, type_attrs) = p.ty.ok_or_else(|| {
        format!("{what} has no type element (Real, Integer, Boolean, String, Enumeration)")
    })?;
    let start = match type_attrs.get("start") {
        None => None,
        Some(s) => Some(Value::parse(ty, s).map_err(|e| format!("{what}: start {e}"))?),
    };
    Ok(ScalarVariable {
        value_reference,
        description: p.attrs.get("description").cloned().unwrap_or_default(),
        causality: causality(p.attrs.get("causality").map(String::as_str), &what)?,
        variability: variability(p.attrs.get("variability").map(String::as_str), &what)?,
        initial: initial(p.attrs.get("initial").map(String::as_str), &what)?,
        ty,
        is_enumeration,
        start,
        unit: type_attrs.get("unit").cloned(),
        name,
    })
}

fn parse_indices(s: &str, n: usize, what: &str) -> Result<Vec<usize>, String> {
    s.split_whitespace()
        .map(|t| {
            let i: usize = t
                .parse()
                .map_err(|_| format!("{what}: index {t:?} is not a number"))?;
            if i == 0 || i > n {
                return Err(format!("{what}: index {i} is out of range 1..={n}"));
            }
            Ok(i - 1)
        })
        .collect()
}

fn parse(xml: &str) -> Result<ModelDescription, String> {
    let mut reader = Reader::from_str(xml.strip_prefix('\u{feff}').unwrap_or(xml));
    reader.config_mut().trim_text(true);
    let mut stack: Vec<String> = Vec::new();
    let mut root_seen = false;
    let mut md = ModelDescription {
        fmi_version: String::new(),
        model_name: String::new(),
        guid: String::new(),
        description: String::new(),
        generation_tool: String::new(),
        co_simulation: None,
        model_exchange: None,
        log_categories: Vec::new(),
        default_experiment: None,
        variables: Vec::new(),
        outputs: Vec::new(),
        number_of_event_indicators: 0,
        derivatives: Vec::new(),
    };
    let mut raw_derivatives: Vec<String> = Vec::new();
    let mut pending: Option<PendingVar> = None;
    let mut raw_outputs: Vec<(String, Option<String>)> = Vec::new();
    let mut count = 0usize;

    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("malformed XML at byte {}: {e}", reader.error_position()))?;
        let (e, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                if name == "ScalarVariable" {
                    if let Some(p) = pending.take() {
                        md.variables.push(finish_var(p)?);
                    }
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let a = attrs(e)?;
        let parent = stack.last().map(String::as_str);
        match (parent, name.as_str()) {
            (None, "fmiModelDescription") => {
                root_seen = true;
                md.fmi_version = a.get("fmiVersion").cloned().unwrap_or_default();
                md.model_name = a.get("modelName").cloned().unwrap_or_default();
                md.guid = a.get("guid").cloned().unwrap_or_default();
                md.description = a.get("description").cloned().unwrap_or_default();
                md.generation_tool = a.get("generationTool").cloned().unwrap_or_default();
                if let Some(n) = a.get("numberOfEventIndicators") {
                    md.number_of_event_indicators = n
                        .trim()
                        .parse()
                        .map_err(|_| format!("bad numberOfEventIndicators {n:?}"))?;
                }
            }
            (None, other) => {
                return Err(format!(
                    "root element is <{other}>, expected <fmiModelDescription>"
                ));
            }
            (Some("fmiModelDescription"), "CoSimulation") => {
                let w = "CoSimulation";
                md.co_simulation = Some(CoSimulation {
                    model_identifier: a
                        .get("modelIdentifier")
                        .cloned()
                        .ok_or("CoSimulation has no modelIdentifier")?,
                    needs_execution_tool: bool_attr(&a, "needsExecutionTool", w)?,
                    can_handle_variable_communication_step_size: bool_attr(
                        &a,
                        "canHandleVariableCommunicationStepSize",
                        w,
                    )?,
                    can_interpolate_inputs: bool_attr(&a, "canInterpolateInputs", w)?,
                    max_output_derivative_order: a
                        .get("maxOutputDerivativeOrder")
                        .map(|s| {
                            s.trim()
                                .parse()
                                .map_err(|_| format!("{w}: bad maxOutputDerivativeOrder {s:?}"))
                        })
                        .transpose()?
                        .unwrap_or(0),
                    can_run_asynchronuously: bool_attr(&a, "canRunAsynchronuously", w)?,
                    can_be_instantiated_only_once_per_process: bool_attr(
                        &a,
                        "canBeInstantiatedOnlyOncePerProcess",
                        w,
                    )?,
                    can_not_use_memory_management_functions: bool_attr(
                        &a,
                        "canNotUseMemoryManagementFunctions",
                        w,
                    )?,
                    can_get_and_set_fmu_state: bool_attr(&a, "canGetAndSetFMUstate", w)?,
                    can_serialize_fmu_state: bool_attr(&a, "canSerializeFMUstate", w)?,
                    provides_directional_derivative: bool_attr(
                        &a,
                        "providesDirectionalDerivative",
                        w,
                    )?,
                });
            }
            (Some("fmiModelDescription"), "ModelExchange") => {
                md.model_exchange = a.get("modelIdentifier").cloned();
            }
            (Some("fmiModelDescription"), "DefaultExperiment") => {
                let w = "DefaultExperiment";
                md.default_experiment = Some(DefaultExperiment {
                    start_time: f64_attr(&a, "startTime", w)?,
                    stop_time: f64_attr(&a, "stopTime", w)?,
                    tolerance: f64_attr(&a, "tolerance", w)?,
                    step_size: f64_attr(&a, "stepSize", w)?,
                });
            }
            (Some("LogCategories"), "Category") => md.log_categories.push(LogCategory {
                name: a.get("name").cloned().unwrap_or_default(),
                description: a.get("description").cloned().unwrap_or_default(),
            }),
            (Some("ModelVariables"), "ScalarVariable") => {
                count += 1;
                let p = PendingVar {
                    attrs: a,
                    ty: None,
                    line: count,
                };
                if empty {
                    md.variables.push(finish_var(p)?);
                } else {
                    pending = Some(p);
                }
            }
            (
                Some("ScalarVariable"),
                t @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration"),
            ) => {
                let (ty, en) = match t {
                    "Real" => (VarType::Real, false),
                    "Integer" => (VarType::Integer, false),
                    "Boolean" => (VarType::Boolean, false),
                    "String" => (VarType::String, false),
                    _ => (VarType::Integer, true),
                };
                if let Some(p) = pending.as_mut() {
                    if p.ty.is_some() {
                        return Err(format!("ScalarVariable #{} has two type elements", p.line));
                    }
                    p.ty = Some((ty, en, a));
                }
            }
            (Some("Outputs"), "Unknown") if stack.iter().any(|s| s == "ModelStructure") => {
                let index = a
                    .get("index")
                    .cloned()
                    .ok_or("Outputs/Unknown has no index")?;
                raw_outputs.push((index, a.get("dependencies").cloned()));
            }
            (Some("Derivatives"), "Unknown") if stack.iter().any(|s| s == "ModelStructure") => {
                raw_derivatives.push(
                    a.get("index")
                        .cloned()
                        .ok_or("Derivatives/Unknown has no index")?,
                );
            }
            _ => {}
        }
        if !empty {
            stack.push(name);
        }
    }
    if !root_seen {
        return Err("no <fmiModelDescription> element".into());
    }
    if !stack.is_empty() {
        return Err(format!(
            "unexpected end of document inside <{}>",
            stack.join("><")
        ));
    }
    if md.fmi_version.trim() != "2.0" {
        return Err(format!(
            "fmiVersion is {:?}, only \"2.0\" is supported",
            md.fmi_version
        ));
    }
    if md.guid.is_empty() {
        return Err("fmiModelDescription has no guid".into());
    }
    let mut seen: HashMap<&str, ()> = HashMap::new();
    for v in &md.variables {
        if seen.insert(v.name.as_str(), ()).is_some() {
            return Err(format!("variable name {:?} is declared twice", v.name));
        }
    }
    let n = md.variables.len();
    for (index, deps) in raw_outputs {
        let what = "ModelStructure/Outputs";
        let variable = parse_indices(&index, n, what)?
            .first()
            .copied()
            .ok_or_else(|| format!("{what}: empty index"))?;
        let dependencies = deps.map(|d| parse_indices(&d, n, what)).transpose()?;
        md.outputs.push(OutputDependency {
            variable,
            dependencies,
        });
    }
    for index in raw_derivatives {
        let what = "ModelStructure/Derivatives";
        let variable = parse_indices(&index, n, what)?
            .first()
            .copied()
            .ok_or_else(|| format!("{what}: empty index"))?;
        md.derivatives.push(variable);
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Demo &amp; co" guid="{1234}" generationTool="hand">
  <CoSimulation modelIdentifier="demo" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"/>
  <LogCategories><Category name="logAll" description="everything"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.5"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Real start="2.5" unit="m"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed"><Enumeration declaredType="M" start="2"/></ScalarVariable>
    <ScalarVariable name="file" valueReference="0" causality="parameter" variability="fixed"><String start="a b"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3" dependencies="2"/><Unknown index="4"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_a_complete_description() {
        let md = ModelDescription::parse(MD).unwrap();
        assert_eq!(
            ModelDescription::parse(&format!("\u{feff}{MD}")).unwrap(),
            md,
            "a byte-order mark is skipped"
        );
        assert_eq!(md.model_name, "Demo & co");
        assert_eq!(md.guid, "{1234}");
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(cs.model_identifier, "demo");
        assert!(cs.can_handle_variable_communication_step_size && cs.can_get_and_set_fmu_state);
        assert!(!cs.can_serialize_fmu_state);
        assert_eq!(md.default_experiment.unwrap().step_size, Some(0.5));
        assert_eq!(md.log_categories[0].name, "logAll");
        assert_eq!(md.variables.len(), 6);
        let k = md.variable("k").unwrap();
        assert_eq!(
            (k.ty, k.causality, k.variability),
            (VarType::Real, Causality::Parameter, Variability::Fixed)
        );
        assert_eq!(k.start, Some(Value::Real(2.5)));
        assert_eq!(k.unit.as_deref(), Some("m"));
        let u = md.variable("u").unwrap();
        assert_eq!(u.variability, Variability::Continuous);
        let mode = md.variable("mode").unwrap();
        assert!(mode.is_enumeration && mode.ty == VarType::Integer);
        assert_eq!(mode.start, Some(Value::Integer(2)));
        assert_eq!(
            md.variable("file").unwrap().start,
            Some(Value::String("a b".into()))
        );
        assert_eq!(
            md.outputs[0],
            OutputDependency {
                variable: 2,
                dependencies: Some(vec![1])
            }
        );
        assert_eq!(md.outputs[1].dependencies, None);
    }

    fn check_err(xml: &str, needle: &str) {
        let err = ModelDescription::parse(xml).unwrap_err();
        assert!(
            err.contains(needle),
            "error {err:?} should mention {needle:?}"
        );
    }

    #[test]
    fn rejects_bad_documents() {
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"x\"><ModelVariables>",
            "end of document",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"x\"><b></fmiModelDescription>",
            "malformed XML",
        );
        check_err("<other/>", "root element");
        check_err(
            "<fmiModelDescription fmiVersion=\"3.0\" guid=\"x\"/>",
            "only \"2.0\"",
        );
        check_err("<fmiModelDescription fmiVersion=\"2.0\"/>", "guid");
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"x\"><ModelVariables><ScalarVariable name=\"a\" valueReference=\"x\"><Real/></ScalarVariable></ModelVariables></fmiModelDescription>",
            "valueReference",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"x\"><ModelVariables><ScalarVariable name=\"a\" valueReference=\"1\"/></ModelVariables></fmiModelDescription>",
            "no type element",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"x\"><ModelVariables><ScalarVariable name=\"a\" valueReference=\"1\"><Real start=\"abc\"/></ScalarVariable></ModelVariables></fmiModelDescription>",
            "not a Real",
        );
    }
}
