//! `modelDescription.xml` of FMI 2.0, read into the importer's structs.
//!
//! The document is deserialized into the one model of the file that the exporter writes too,
//! [`fmi2::model_description::FmiModelDescription`] (quick-xml with serde; unknown elements and
//! attributes skipped, absent optional attributes defaulted per the standard), and then checked
//! and converted here: required attributes present, `fmiVersion` 2.0, unique names, indices in
//! range. Only what an importer needs is kept: header attributes, the Co-Simulation
//! capabilities, log categories, the default experiment, the scalar variables and the output
//! dependencies and derivatives of `<ModelStructure>`. Enumeration variables are read as Integer
//! (FMI 2.0 accesses them with the Integer functions).

use std::collections::{HashMap, HashSet};

use fmi2::model_description::{self as md, FmiModelDescription, TypeElement};
use fmi2::{Causality, Initial, VarType, Variability};

use crate::value::Value;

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
    /// The declared `min` and `max` of a Real or Integer (the variable's own attributes).
    pub min: Option<f64>,
    pub max: Option<f64>,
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

/// The importer's view of a document read into the shared model: required attributes present,
/// indices in range and 0-based, start values typed, Enumeration read as Integer.
fn from_document(doc: FmiModelDescription) -> Result<ModelDescription, String> {
    if doc.fmi_version.trim() != "2.0" {
        return Err(if doc.fmi_version.is_empty() {
            "fmiModelDescription has no fmiVersion (only \"2.0\" is supported)".into()
        } else {
            format!(
                "fmiVersion is {:?}, only \"2.0\" is supported",
                doc.fmi_version
            )
        });
    }
    if doc.guid.is_empty() {
        return Err("fmiModelDescription has no guid".into());
    }
    let co_simulation = doc.co_simulation.map(co_simulation).transpose()?;
    // An interface element without an identifier names no binary: Model Exchange is then not
    // offered (as the importer always read it), Co-Simulation is an error.
    let model_exchange = doc
        .model_exchange
        .map(|me| me.model_identifier)
        .filter(|id| !id.is_empty());
    let variables = doc
        .model_variables
        .variables
        .into_iter()
        .enumerate()
        .map(|(i, sv)| scalar_variable(i + 1, sv))
        .collect::<Result<Vec<_>, _>>()?;
    let mut seen = HashSet::new();
    if let Some(v) = variables.iter().find(|v| !seen.insert(v.name.as_str())) {
        return Err(format!("variable name {:?} is declared twice", v.name));
    }
    let n = variables.len();
    let structure = doc.model_structure;
    let outputs = structure
        .outputs
        .unknowns
        .into_iter()
        .map(|u| {
            let what = "ModelStructure/Outputs";
            Ok(OutputDependency {
                variable: unknown_index(u.index, n, what)?,
                dependencies: u
                    .dependencies
                    .map(|d| {
                        d.into_iter()
                            .map(|i| index(i, n, what))
                            .collect::<Result<Vec<_>, _>>()
                    })
                    .transpose()?,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let derivatives = structure
        .derivatives
        .unknowns
        .into_iter()
        .map(|u| unknown_index(u.index, n, "ModelStructure/Derivatives"))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ModelDescription {
        fmi_version: doc.fmi_version,
        model_name: doc.model_name,
        guid: doc.guid,
        description: doc.description,
        generation_tool: doc.generation_tool,
        co_simulation,
        model_exchange,
        log_categories: doc
            .log_categories
            .map(|c| c.categories)
            .unwrap_or_default()
            .into_iter()
            .map(|c| LogCategory {
                name: c.name,
                description: c.description,
            })
            .collect(),
        default_experiment: doc.default_experiment.map(|d| DefaultExperiment {
            start_time: d.start_time,
            stop_time: d.stop_time,
            tolerance: d.tolerance,
            step_size: d.step_size,
        }),
        variables,
        outputs,
        number_of_event_indicators: doc.number_of_event_indicators.unwrap_or(0),
        derivatives,
    })
}

fn co_simulation(cs: md::CoSimulation) -> Result<CoSimulation, String> {
    if cs.model_identifier.is_empty() {
        return Err("CoSimulation has no modelIdentifier".into());
    }
    Ok(CoSimulation {
        model_identifier: cs.model_identifier,
        needs_execution_tool: cs.needs_execution_tool,
        can_handle_variable_communication_step_size: cs.can_handle_variable_communication_step_size,
        can_interpolate_inputs: cs.can_interpolate_inputs,
        max_output_derivative_order: cs.max_output_derivative_order,
        can_run_asynchronuously: cs.can_run_asynchronuously,
        can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
        can_not_use_memory_management_functions: cs.can_not_use_memory_management_functions,
        can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
        can_serialize_fmu_state: cs.can_serialize_fmu_state,
        provides_directional_derivative: cs.provides_directional_derivative,
    })
}

/// The `position`-th (1-based) scalar variable.
fn scalar_variable(position: usize, sv: md::ScalarVariable) -> Result<ScalarVariable, String> {
    if sv.name.is_empty() {
        return Err(format!("ScalarVariable #{position} has no name"));
    }
    let what = format!("variable {:?}", sv.name);
    let value_reference = sv
        .value_reference
        .ok_or_else(|| format!("{what} has no valueReference"))?;
    let (min, max) = match sv.type_elements()[..] {
        [TypeElement::Real(r)] => (r.min, r.max),
        [TypeElement::Integer(i)] => (i.min.map(f64::from), i.max.map(f64::from)),
        _ => (None, None),
    };
    let (ty, is_enumeration, start, unit) = match sv.type_elements()[..] {
        [] => {
            return Err(format!(
                "{what} has no type element (Real, Integer, Boolean, String, Enumeration)"
            ))
        }
        [TypeElement::Real(r)] => (
            VarType::Real,
            false,
            r.start.map(Value::Real),
            r.unit.clone(),
        ),
        [TypeElement::Integer(i)] => (VarType::Integer, false, i.start.map(Value::Integer), None),
        [TypeElement::Boolean(b)] => (VarType::Boolean, false, b.start.map(Value::Boolean), None),
        [TypeElement::String(s)] => (
            VarType::String,
            false,
            s.start.clone().map(Value::String),
            None,
        ),
        [TypeElement::Enumeration(e)] => {
            (VarType::Integer, true, e.start.map(Value::Integer), None)
        }
        [..] => {
            let names: Vec<&str> = sv.type_elements().iter().map(TypeElement::name).collect();
            return Err(format!(
                "{what} has {} type elements ({}), one is allowed",
                names.len(),
                names.join(", ")
            ));
        }
    };
    Ok(ScalarVariable {
        name: sv.name,
        value_reference,
        description: sv.description,
        causality: sv.causality,
        variability: sv.variability,
        initial: sv.initial,
        ty,
        is_enumeration,
        start,
        unit,
        min,
        max,
    })
}

/// A 1-based index of `<ModelStructure>` as a 0-based variable index.
fn index(i: usize, n: usize, what: &str) -> Result<usize, String> {
    if i == 0 || i > n {
        return Err(format!("{what}: index {i} is out of range 1..={n}"));
    }
    Ok(i - 1)
}

fn unknown_index(i: Option<usize>, n: usize, what: &str) -> Result<usize, String> {
    index(
        i.ok_or_else(|| format!("{what}/Unknown has no index"))?,
        n,
        what,
    )
}

fn parse(xml: &str) -> Result<ModelDescription, String> {
    let doc = FmiModelDescription::from_xml(xml).map_err(|e| e.to_string())?;
    from_document(doc)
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

    mod round_trip {
        use fmi2::{
            Causality as C, DefaultExperiment, Initial, ModelExchangeInfo, ModelInfo, Start, Unit,
            VarType as T, Variability as V, Variable,
        };

        pub(super) static VARIABLES: &[Variable] = &[
            Variable {
                unit: Some("m"),
                min: Some(0.0),
                max: Some(10.0),
                ..Variable::new(
                    "length",
                    0,
                    T::Real,
                    C::Parameter,
                    V::Fixed,
                    Start::Real(0.1),
                    "",
                )
            },
            Variable::new(
                "u",
                1,
                T::Real,
                C::Input,
                V::Continuous,
                Start::Real(-2.5e-7),
                "in",
            ),
            Variable::new(
                "y",
                2,
                T::Real,
                C::Output,
                V::Continuous,
                Start::None,
                "out",
            ),
            Variable {
                initial: Some(Initial::Exact),
                ..Variable::new(
                    "x",
                    3,
                    T::Real,
                    C::Local,
                    V::Continuous,
                    Start::Real(1.0),
                    "",
                )
            },
            Variable {
                derivative_of: Some(3),
                ..Variable::new(
                    "der(x)",
                    4,
                    T::Real,
                    C::Local,
                    V::Continuous,
                    Start::None,
                    "",
                )
            },
            Variable {
                min: Some(-3.0),
                max: Some(3.0),
                ..Variable::new(
                    "level",
                    0,
                    T::Integer,
                    C::Parameter,
                    V::Tunable,
                    Start::Integer(-1),
                    "",
                )
            },
            Variable::new(
                "on",
                0,
                T::Boolean,
                C::Output,
                V::Discrete,
                Start::None,
                "a <flag> & 'more'",
            ),
            Variable::new(
                "file",
                0,
                T::String,
                C::Parameter,
                V::Fixed,
                Start::String("a \"b\".txt"),
                "",
            ),
        ];

        pub(super) static INFO: ModelInfo = ModelInfo {
            model_name: "round trip",
            model_identifier: "round_trip",
            description: "written by fmi2, read by the importer",
            author: "",
            version: "3",
            variables: VARIABLES,
            units: &[Unit {
                m: 1,
                ..Unit::new("m")
            }],
            log_categories: &[("logModel", "the model's messages")],
            default_experiment: DefaultExperiment {
                start_time: 1.0,
                stop_time: 11.0,
                step_size: 0.25,
                tolerance: Some(1e-7),
            },
            can_handle_variable_communication_step_size: false,
            model_exchange: Some(ModelExchangeInfo {
                number_of_event_indicators: 2,
            }),
        };
    }

    #[test]
    fn reads_back_what_fmi2_writes() {
        use round_trip::INFO;
        fmi2::validate(&INFO).unwrap();
        let md = ModelDescription::parse(&fmi2::xml::model_description(&INFO)).unwrap();
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(md.model_name, INFO.model_name);
        assert_eq!(md.guid, fmi2::xml::guid(&INFO));
        assert_eq!(md.description, INFO.description);
        assert_eq!(md.generation_tool, fmi2::xml::GENERATION_TOOL);
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(
            *cs,
            CoSimulation {
                model_identifier: "round_trip".into(),
                can_not_use_memory_management_functions: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                ..CoSimulation::default()
            }
        );
        assert_eq!(md.model_exchange.as_deref(), Some("round_trip"));
        assert_eq!(md.number_of_event_indicators, 2);
        let cats: Vec<(&str, &str)> = md
            .log_categories
            .iter()
            .map(|c| (c.name.as_str(), c.description.as_str()))
            .collect();
        assert_eq!(cats, fmi2::xml::log_categories(&INFO));
        assert_eq!(
            md.default_experiment,
            Some(DefaultExperiment {
                start_time: Some(1.0),
                stop_time: Some(11.0),
                tolerance: Some(1e-7),
                step_size: Some(0.25),
            })
        );
        assert_eq!(md.variables.len(), INFO.variables.len());
        for (read, v) in md.variables.iter().zip(INFO.variables) {
            let start = match v.start {
                fmi2::Start::None => None,
                fmi2::Start::Real(x) => Some(Value::Real(x)),
                fmi2::Start::Integer(x) => Some(Value::Integer(x)),
                fmi2::Start::Boolean(x) => Some(Value::Boolean(x)),
                fmi2::Start::String(x) => Some(Value::String(x.into())),
            };
            let expected = ScalarVariable {
                name: v.name.into(),
                value_reference: v.vr,
                description: v.description.into(),
                causality: v.causality,
                variability: v.variability,
                initial: v.initial,
                ty: v.ty,
                is_enumeration: false,
                start,
                unit: v.unit.map(String::from),
                min: v.min,
                max: v.max,
            };
            assert_eq!(*read, expected);
        }
        let structure = fmi2::xml::ModelStructure::of(&INFO);
        let outputs: Vec<usize> = md.outputs.iter().map(|o| o.variable + 1).collect();
        assert_eq!(outputs, structure.outputs);
        assert!(md.outputs.iter().all(|o| o.dependencies.is_none()));
        assert_eq!(md.derivatives, [4], "der(x), 0-based");
    }

    /// Reference-FMUs' style with what other tools add: `TypeDefinitions` and `declaredType`s,
    /// vendor annotations, `Annotations` in a variable, FMI 2.0.x and vendor attributes, a
    /// namespace prefix, interleaved unknown elements.
    const FOREIGN: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" fmiVersion="2.0"
  modelName="Feedthrough" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}" generationTool="Reference FMUs (v0.0.39)"
  variableNamingConvention="structured" numberOfEventIndicators="0" xsi:noNamespaceSchemaLocation="x.xsd">
  <ModelExchange modelIdentifier="Feedthrough" canGetAndSetFMUstate="true">
    <SourceFiles><File name="model.c"/></SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="Feedthrough" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canReturnEarly="true"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Length"><Real unit="m" quantity="Length"/></SimpleType>
    <SimpleType name="Option"><Enumeration><Item name="Option 1" value="1"/><Item name="Option 2" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents" description="Log events"/><Category name="logStatusError"/></LogCategories>
  <DefaultExperiment stopTime="2"/>
  <VendorAnnotations><Tool name="T"><Deep><Deeper a="1">text</Deeper></Deep></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="Float64_continuous_input" valueReference="7" causality="input" canHandleMultipleSetPerTimeInstant="true">
      <Real declaredType="Length" start="0" unbounded="false"/>
      <Annotations><Tool name="T"><x/></Tool></Annotations>
    </ScalarVariable>
    <vendor:Extra xmlns:vendor="urn:v"/>
    <ScalarVariable name="Float64_continuous_output" valueReference="8" causality="output" initial="calculated"><Real declaredType="Length"/></ScalarVariable>
    <ScalarVariable name="Enumeration_input" valueReference="33" causality="input" variability="discrete"><Enumeration declaredType="Option" start="1"/></ScalarVariable>
    <ScalarVariable name="Boolean_input" valueReference="29" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="String_parameter" valueReference="31" causality="parameter" variability="fixed"><String start="Set me!"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies="2" dependenciesKind="dependent"/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

    #[test]
    fn lenient_with_other_tools_descriptions() {
        let md = ModelDescription::parse(FOREIGN).unwrap();
        assert_eq!(md.model_name, "Feedthrough");
        assert_eq!(md.model_exchange.as_deref(), Some("Feedthrough"));
        let cs = md.co_simulation.as_ref().unwrap();
        assert!(cs.can_handle_variable_communication_step_size && cs.can_serialize_fmu_state);
        assert!(!cs.needs_execution_tool, "absent flags are false");
        assert_eq!(md.default_experiment.unwrap().stop_time, Some(2.0));
        assert_eq!(md.default_experiment.unwrap().step_size, None);
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time",
                "Float64_continuous_input",
                "Float64_continuous_output",
                "Enumeration_input",
                "Boolean_input",
                "String_parameter"
            ]
        );
        let input = md.variable("Float64_continuous_input").unwrap();
        assert_eq!(
            (input.causality, input.variability, input.start.clone()),
            (
                Causality::Input,
                Variability::Continuous,
                Some(Value::Real(0.0))
            )
        );
        assert_eq!(
            input.unit, None,
            "the declared type's unit is not inherited"
        );
        let e = md.variable("Enumeration_input").unwrap();
        assert!(e.is_enumeration && e.ty == VarType::Integer);
        assert_eq!(e.start, Some(Value::Integer(1)));
        assert_eq!(
            md.variable("Boolean_input").unwrap().start,
            Some(Value::Boolean(false))
        );
        assert_eq!(
            md.variable("String_parameter").unwrap().start,
            Some(Value::String("Set me!".into()))
        );
        assert_eq!(
            md.outputs,
            [OutputDependency {
                variable: 2,
                dependencies: Some(vec![1])
            }]
        );
        assert!(md.derivatives.is_empty());
    }

    #[test]
    fn missing_required_attributes_are_named() {
        let doc = |vars: &str| {
            format!("<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><ModelVariables><ScalarVariable name=\"a\" valueReference=\"0\"><Real/></ScalarVariable>{vars}</ModelVariables></fmiModelDescription>")
        };
        check_err(
            &doc(r#"<ScalarVariable name="b"><Integer/></ScalarVariable>"#),
            "variable \"b\" has no valueReference",
        );
        check_err(
            &doc(r#"<ScalarVariable valueReference="1"><Integer/></ScalarVariable>"#),
            "ScalarVariable #2 has no name",
        );
        check_err(
            &doc(
                r#"<ScalarVariable name="b" valueReference="1"><Integer/><Boolean/></ScalarVariable>"#,
            ),
            "variable \"b\" has 2 type elements (Integer, Boolean)",
        );
        check_err(
            &doc(r#"<ScalarVariable name="a" valueReference="1"><Integer/></ScalarVariable>"#),
            "variable name \"a\" is declared twice",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><ModelStructure><Outputs><Unknown/></Outputs></ModelStructure></fmiModelDescription>",
            "Outputs/Unknown has no index",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><ModelStructure><Derivatives><Unknown index=\"1\"/></Derivatives></ModelStructure></fmiModelDescription>",
            "ModelStructure/Derivatives: index 1 is out of range 1..=0",
        );
        check_err(
            "<fmiModelDescription guid=\"g\"/>",
            "has no fmiVersion (only \"2.0\" is supported)",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"1.0\" guid=\"g\"/>",
            "fmiVersion is \"1.0\", only \"2.0\" is supported",
        );
        check_err(
            "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><CoSimulation/></fmiModelDescription>",
            "CoSimulation has no modelIdentifier",
        );
    }
}
