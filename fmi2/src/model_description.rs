//! The FMI 2.0 `modelDescription.xml` as types, written and read with quick-xml's serde support.
//!
//! One model of the document for both sides: the exporter ([`crate::xml::model_description`])
//! builds an [`FmiModelDescription`] from a [`crate::ModelInfo`] and serializes it
//! ([`FmiModelDescription::to_xml`]); an importer deserializes a document into it
//! ([`FmiModelDescription::from_xml`]) and takes what it needs. Each type is named after its
//! element; attributes are the fields renamed `@name` (quick-xml's convention), child elements
//! the fields named as the element.
//!
//! What is modelled is what the two sides need: the `fmiModelDescription` attributes, the
//! `ModelExchange` and `CoSimulation` capabilities, `UnitDefinitions` (base units), the
//! `LogCategories`, the `DefaultExperiment`, the scalar variables with their type element
//! (`Real`, `Integer`, `Boolean`, `String`, `Enumeration`) and the `ModelStructure` lists.
//! Reading is lenient the way an importer must be with FMUs of other tools:
//!
//! - elements and attributes not modelled here (`TypeDefinitions`, `VendorAnnotations`,
//!   `Annotations`, `SourceFiles`, `DisplayUnit`, attributes of later FMI 2.0.x releases, vendor
//!   attributes) are skipped; names are matched by their local name, whatever the prefix;
//! - an optional attribute that is absent takes the standard's default (`causality` local,
//!   `variability` continuous, capability flags false, base unit exponents 0, factor 1, …);
//! - attributes the standard requires but a document may lack are empty strings or `None`
//!   here, so the reader can say which element lacks them ([`FmiModelDescription::from_xml`]
//!   does not judge the content: that is the importer's part);
//! - numbers may carry surrounding white space; an `xs:double` also reads `INF`, `-INF`, `NaN`.
//!
//! Reals are written in Rust's shortest round-trip form ([`real`]), which every `xs:double`
//! parser reads back to the same bits.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::model::{Causality, Initial, Variability};

/// The root element, `<fmiModelDescription>`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct FmiModelDescription {
    /// Required; `"2.0"` for this standard.
    #[serde(rename = "@fmiVersion", default)]
    pub fmi_version: String,
    /// Required (empty when a document lacks it).
    #[serde(rename = "@modelName", default)]
    pub model_name: String,
    /// Required (empty when a document lacks it).
    #[serde(rename = "@guid", default)]
    pub guid: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "String::is_empty"
    )]
    pub description: String,
    #[serde(rename = "@author", default, skip_serializing_if = "String::is_empty")]
    pub author: String,
    #[serde(rename = "@version", default, skip_serializing_if = "String::is_empty")]
    pub version: String,
    #[serde(
        rename = "@copyright",
        default,
        skip_serializing_if = "String::is_empty"
    )]
    pub copyright: String,
    #[serde(rename = "@license", default, skip_serializing_if = "String::is_empty")]
    pub license: String,
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "String::is_empty"
    )]
    pub generation_tool: String,
    #[serde(
        rename = "@generationDateAndTime",
        default,
        skip_serializing_if = "String::is_empty"
    )]
    pub generation_date_and_time: String,
    /// `flat` or `structured`; `None` is the standard's default, `flat`.
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    /// Model Exchange only; `None` is 0.
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub number_of_event_indicators: Option<usize>,
    #[serde(
        rename = "ModelExchange",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub model_exchange: Option<ModelExchange>,
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    /// Required by the standard; empty when a document lacks it.
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: ModelVariables,
    /// Required by the standard; empty when a document lacks it.
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: ModelStructure,
}

/// `<ModelExchange>`: the capabilities of the Model Exchange interface (absent flags are false).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelExchange {
    /// Required (empty when a document lacks it).
    #[serde(rename = "@modelIdentifier", default)]
    pub model_identifier: String,
    #[serde(
        rename = "@needsExecutionTool",
        default,
        deserialize_with = "xs::required"
    )]
    pub needs_execution_tool: bool,
    #[serde(
        rename = "@completedIntegratorStepNotNeeded",
        default,
        deserialize_with = "xs::required"
    )]
    pub completed_integrator_step_not_needed: bool,
    #[serde(
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(
        rename = "@canNotUseMemoryManagementFunctions",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_not_use_memory_management_functions: bool,
    #[serde(
        rename = "@canGetAndSetFMUstate",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_get_and_set_fmu_state: bool,
    #[serde(
        rename = "@canSerializeFMUstate",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_serialize_fmu_state: bool,
    #[serde(
        rename = "@providesDirectionalDerivative",
        default,
        deserialize_with = "xs::required"
    )]
    pub provides_directional_derivative: bool,
}

/// `<CoSimulation>`: the capabilities of the Co-Simulation interface (absent flags are false,
/// an absent `maxOutputDerivativeOrder` is 0).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CoSimulation {
    /// Required (empty when a document lacks it).
    #[serde(rename = "@modelIdentifier", default)]
    pub model_identifier: String,
    #[serde(
        rename = "@needsExecutionTool",
        default,
        deserialize_with = "xs::required"
    )]
    pub needs_execution_tool: bool,
    #[serde(
        rename = "@canHandleVariableCommunicationStepSize",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(
        rename = "@canInterpolateInputs",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_interpolate_inputs: bool,
    #[serde(
        rename = "@maxOutputDerivativeOrder",
        default,
        deserialize_with = "xs::required"
    )]
    pub max_output_derivative_order: u32,
    /// The standard's spelling.
    #[serde(
        rename = "@canRunAsynchronuously",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_run_asynchronuously: bool,
    #[serde(
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(
        rename = "@canNotUseMemoryManagementFunctions",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_not_use_memory_management_functions: bool,
    #[serde(
        rename = "@canGetAndSetFMUstate",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_get_and_set_fmu_state: bool,
    #[serde(
        rename = "@canSerializeFMUstate",
        default,
        deserialize_with = "xs::required"
    )]
    pub can_serialize_fmu_state: bool,
    #[serde(
        rename = "@providesDirectionalDerivative",
        default,
        deserialize_with = "xs::required"
    )]
    pub provides_directional_derivative: bool,
}

/// `<UnitDefinitions>`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

/// `<Unit>` with its optional `<BaseUnit>` (display units are not modelled).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    #[serde(rename = "@name", default)]
    pub name: String,
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
}

/// `<BaseUnit>`: exponents of the SI base units (and rad), factor and offset; the defaults (0,
/// factor 1, offset 0) are not written.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaseUnit {
    #[serde(
        rename = "@kg",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub kg: i32,
    #[serde(
        rename = "@m",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub m: i32,
    #[serde(
        rename = "@s",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub s: i32,
    #[serde(
        rename = "@A",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub a: i32,
    #[serde(
        rename = "@K",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub k: i32,
    #[serde(
        rename = "@mol",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub mol: i32,
    #[serde(
        rename = "@cd",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub cd: i32,
    #[serde(
        rename = "@rad",
        default,
        skip_serializing_if = "is_zero",
        deserialize_with = "xs::required"
    )]
    pub rad: i32,
    #[serde(
        rename = "@factor",
        default = "one",
        skip_serializing_if = "is_one",
        serialize_with = "xs::double",
        deserialize_with = "xs::required"
    )]
    pub factor: f64,
    #[serde(
        rename = "@offset",
        default,
        skip_serializing_if = "is_zero_f64",
        serialize_with = "xs::double",
        deserialize_with = "xs::required"
    )]
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        Self {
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

/// `<LogCategories>`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LogCategories {
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

/// `<Category>` of `<LogCategories>`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Category {
    #[serde(rename = "@name", default)]
    pub name: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "String::is_empty"
    )]
    pub description: String,
}

/// `<DefaultExperiment>`: every attribute optional.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DefaultExperiment {
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub start_time: Option<f64>,
    #[serde(
        rename = "@stopTime",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub stop_time: Option<f64>,
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub tolerance: Option<f64>,
    #[serde(
        rename = "@stepSize",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub step_size: Option<f64>,
}

/// `<ModelVariables>`: the scalar variables, whose 1-based position is the index the
/// `<ModelStructure>` lists and a Real's `derivative` refer to.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `<ScalarVariable>`: its attributes and exactly one type element (a document may have none or
/// several; [`ScalarVariable::type_element`] says which).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    /// Required (empty when a document lacks it).
    #[serde(rename = "@name", default)]
    pub name: String,
    /// Required (`None` only when a document lacks it).
    #[serde(
        rename = "@valueReference",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub value_reference: Option<u32>,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "String::is_empty"
    )]
    pub description: String,
    /// Absent: `local`.
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    /// Absent: `continuous`.
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    /// Absent: the standard's default for the causality and variability.
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    #[serde(
        rename = "@canHandleMultipleSetPerTimeInstant",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    #[serde(rename = "Real", default, skip_serializing_if = "Option::is_none")]
    pub real: Option<RealType>,
    #[serde(rename = "Integer", default, skip_serializing_if = "Option::is_none")]
    pub integer: Option<IntegerType>,
    #[serde(rename = "Boolean", default, skip_serializing_if = "Option::is_none")]
    pub boolean: Option<BooleanType>,
    #[serde(rename = "String", default, skip_serializing_if = "Option::is_none")]
    pub string: Option<StringType>,
    #[serde(
        rename = "Enumeration",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub enumeration: Option<EnumerationType>,
}

/// The type element of a [`ScalarVariable`], borrowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TypeElement<'a> {
    Real(&'a RealType),
    Integer(&'a IntegerType),
    Boolean(&'a BooleanType),
    String(&'a StringType),
    Enumeration(&'a EnumerationType),
}

impl TypeElement<'_> {
    /// The element's name.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            Self::Real(_) => "Real",
            Self::Integer(_) => "Integer",
            Self::Boolean(_) => "Boolean",
            Self::String(_) => "String",
            Self::Enumeration(_) => "Enumeration",
        }
    }
}

impl ScalarVariable {
    /// Every type element present, in the order Real, Integer, Boolean, String, Enumeration: one
    /// in a valid document.
    #[must_use]
    pub fn type_elements(&self) -> Vec<TypeElement<'_>> {
        let mut out = Vec::with_capacity(1);
        out.extend(self.real.as_ref().map(TypeElement::Real));
        out.extend(self.integer.as_ref().map(TypeElement::Integer));
        out.extend(self.boolean.as_ref().map(TypeElement::Boolean));
        out.extend(self.string.as_ref().map(TypeElement::String));
        out.extend(self.enumeration.as_ref().map(TypeElement::Enumeration));
        out
    }

    /// The one type element; `None` when there is none or more than one.
    #[must_use]
    pub fn type_element(&self) -> Option<TypeElement<'_>> {
        match self.type_elements()[..] {
            [one] => Some(one),
            _ => None,
        }
    }
}

/// `<Real>` of a scalar variable.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RealType {
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    pub display_unit: Option<String>,
    #[serde(
        rename = "@relativeQuantity",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub relative_quantity: Option<bool>,
    #[serde(
        rename = "@min",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub min: Option<f64>,
    #[serde(
        rename = "@max",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub max: Option<f64>,
    #[serde(
        rename = "@nominal",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub nominal: Option<f64>,
    #[serde(
        rename = "@unbounded",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub unbounded: Option<bool>,
    /// For a state derivative: the 1-based index of the state variable.
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub derivative: Option<usize>,
    #[serde(
        rename = "@start",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::optional_double",
        deserialize_with = "xs::optional"
    )]
    pub start: Option<f64>,
    #[serde(
        rename = "@reinit",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub reinit: Option<bool>,
}

/// `<Integer>` of a scalar variable.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct IntegerType {
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(
        rename = "@min",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub min: Option<i32>,
    #[serde(
        rename = "@max",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub max: Option<i32>,
    #[serde(
        rename = "@start",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub start: Option<i32>,
}

/// `<Boolean>` of a scalar variable.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BooleanType {
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    pub declared_type: Option<String>,
    #[serde(
        rename = "@start",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub start: Option<bool>,
}

/// `<String>` of a scalar variable.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringType {
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

/// `<Enumeration>` of a scalar variable: accessed with the Integer functions; `declaredType`
/// names an enumeration type of `<TypeDefinitions>` (not modelled).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EnumerationType {
    /// Required (empty when a document lacks it).
    #[serde(rename = "@declaredType", default)]
    pub declared_type: String,
    #[serde(rename = "@quantity", skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(
        rename = "@min",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub min: Option<i32>,
    #[serde(
        rename = "@max",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub max: Option<i32>,
    #[serde(
        rename = "@start",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub start: Option<i32>,
}

/// `<ModelStructure>`: each list is absent when empty.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelStructure {
    #[serde(
        rename = "Outputs",
        default,
        skip_serializing_if = "Unknowns::is_empty"
    )]
    pub outputs: Unknowns,
    /// In the order of the continuous state vector (Model Exchange).
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Unknowns::is_empty"
    )]
    pub derivatives: Unknowns,
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Unknowns::is_empty"
    )]
    pub initial_unknowns: Unknowns,
}

/// A list of `<Unknown>`s (`<Outputs>`, `<Derivatives>`, `<InitialUnknowns>`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

impl Unknowns {
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.unknowns.is_empty()
    }
}

/// `<Unknown>`: a 1-based variable index and what it depends on.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Unknown {
    /// Required (`None` only when a document lacks it).
    #[serde(
        rename = "@index",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "xs::optional"
    )]
    pub index: Option<usize>,
    /// 1-based indices; `None` (absent) means "may depend on everything", an empty list on
    /// nothing.
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "xs::write_optional_list",
        deserialize_with = "xs::optional_list"
    )]
    pub dependencies: Option<Vec<usize>>,
    /// The kind of each dependency, as written (`dependent`, `constant`, `fixed`, …).
    #[serde(rename = "@dependenciesKind", skip_serializing_if = "Option::is_none")]
    pub dependencies_kind: Option<String>,
}

/// Why a text is not a modelDescription this model can hold: malformed XML, a root element
/// other than `<fmiModelDescription>`, or an attribute value that is not of its type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReadError {
    /// The line (1-based) of the element the error is in, when it is known.
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for ReadError {}

/// The root element's name.
const ROOT: &str = "fmiModelDescription";

impl FmiModelDescription {
    /// The document: an XML declaration, then the elements indented by two spaces, attributes
    /// escaped (`& < > " '`).
    #[must_use]
    pub fn to_xml(&self) -> String {
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let mut ser = quick_xml::se::Serializer::with_root(&mut out, Some(ROOT))
            .expect("the root name is a valid XML name");
        ser.indent(' ', 2);
        ser.set_quote_level(quick_xml::se::QuoteLevel::Full);
        self.serialize(ser)
            .expect("a model description always serializes");
        out.push('\n');
        out
    }

    /// Reads a document (a leading byte-order mark is skipped). See the module documentation for
    /// what is lenient; the content is not checked beyond the types of the attributes.
    pub fn from_xml(xml: &str) -> Result<Self, ReadError> {
        let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
        check_root(xml)?;
        let mut de = quick_xml::de::Deserializer::from_str(xml);
        Self::deserialize(&mut de).map_err(|e| {
            let reader = de.get_ref().get_ref();
            match e {
                quick_xml::DeError::InvalidXml(quick_xml::Error::IllFormed(
                    quick_xml::errors::IllFormedError::MissingEndTag(name),
                )) => ReadError {
                    line: None,
                    message: format!("unexpected end of document inside <{name}>"),
                },
                quick_xml::DeError::InvalidXml(
                    e @ (quick_xml::Error::Escape(_) | quick_xml::Error::InvalidAttr(_)),
                ) => located(
                    xml,
                    reader.buffer_position(),
                    &format!("bad attribute: {e}"),
                    true,
                ),
                quick_xml::DeError::InvalidXml(e) => {
                    let pos = reader.error_position();
                    ReadError {
                        line: None,
                        message: format!(
                            "malformed XML at byte {pos} (line {}): {e}",
                            line_at(xml, pos)
                        ),
                    }
                }
                quick_xml::DeError::UnexpectedEof => ReadError {
                    line: None,
                    message: "unexpected end of document (an element is not closed)".into(),
                },
                other => located(
                    xml,
                    reader.buffer_position(),
                    &plain(&other.to_string()),
                    false,
                ),
            }
        })
    }
}

/// serde's words for a document's: "duplicate field `@a`" is an attribute given twice,
/// "duplicate field `E`" an element that may appear once.
fn plain(message: &str) -> String {
    match message
        .strip_prefix("duplicate field `")
        .and_then(|m| m.strip_suffix('`'))
    {
        Some(name) => match name.strip_prefix('@') {
            Some(attribute) => format!("attribute {attribute} appears twice"),
            None => format!("<{name}> appears more than once"),
        },
        None => message.to_owned(),
    }
}

/// The 1-based line of byte `pos`.
fn line_at(xml: &str, pos: u64) -> usize {
    let pos = usize::try_from(pos).unwrap_or(usize::MAX).min(xml.len());
    xml.as_bytes()[..pos]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A deserialization error where the reader stopped at `pos`, at most a few tags after the
/// start tag of the element it was reading: the line of that element, the element (with its
/// `name`, or the name of the variable of a type element) and the attribute whose value the
/// message quotes. The element is the nearest start tag before `pos` with an attribute whose
/// quoted value is in the message (with `bad_attribute`: one with an attribute that does not
/// parse), else the nearest start tag.
fn located(xml: &str, pos: u64, message: &str, bad_attribute: bool) -> ReadError {
    /// How many tags back the element is looked for (the reader looks ahead by one or two).
    const LOOK_BACK: usize = 8;
    let end = usize::try_from(pos).unwrap_or(usize::MAX).min(xml.len());
    let tags = start_tags_before(xml, end, LOOK_BACK);
    let found = if bad_attribute {
        tags.iter().position(|t| t.bad_attribute).map(|i| (i, None))
    } else {
        tags.iter().enumerate().find_map(|(i, t)| {
            t.attributes
                .iter()
                .find(|(_, value)| message.contains(&format!("{value:?}")))
                .map(|(key, value)| (i, Some((key, value))))
        })
    }
    .or((!tags.is_empty()).then_some((0, None)));
    let Some((i, attribute)) = found else {
        return ReadError {
            line: Some(line_at(xml, pos)),
            message: message.to_owned(),
        };
    };
    let tag = &tags[i];
    let name_of = |t: &StartTag| {
        t.attributes
            .iter()
            .find(|(k, _)| k == "name")
            .map(|(_, v)| v.clone())
    };
    let mut what = tag.element.clone();
    if let Some(name) = name_of(tag) {
        what = format!("{what} {name:?}");
    } else if let Some(variable) = tags[i + 1..]
        .first()
        .filter(|t| t.element == "ScalarVariable")
        .and_then(name_of)
    {
        what = format!("{what} of variable {variable:?}");
    }
    let message = match attribute {
        Some((key, value)) if message.starts_with(&format!("{value:?} ")) => {
            format!("{what}: {key} {message}")
        }
        _ => format!("{what}: {message}"),
    };
    ReadError {
        line: Some(line_at(xml, tag.offset as u64)),
        message,
    }
}

/// A start tag: where it begins, its local name, its attributes (local name, unescaped value)
/// and whether one of them does not parse.
struct StartTag {
    offset: usize,
    element: String,
    attributes: Vec<(String, String)>,
    bad_attribute: bool,
}

/// Up to `n` start tags before byte `end`, the nearest first.
fn start_tags_before(xml: &str, end: usize, n: usize) -> Vec<StartTag> {
    use quick_xml::events::Event;
    let mut out = Vec::new();
    let mut head = xml.get(..end).unwrap_or(xml);
    while out.len() < n {
        let Some(lt) = head.rfind('<') else {
            break;
        };
        head = &xml[..lt];
        let mut reader = quick_xml::Reader::from_str(&xml[lt..]);
        if let Ok(Event::Start(e) | Event::Empty(e)) = reader.read_event() {
            let mut attributes = Vec::new();
            let mut bad_attribute = false;
            for a in e.attributes() {
                let value = a.ok().and_then(|a| {
                    let key = String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned();
                    a.unescape_value().ok().map(|v| (key, v.into_owned()))
                });
                match value {
                    Some(kv) => attributes.push(kv),
                    None => bad_attribute = true,
                }
            }
            out.push(StartTag {
                offset: lt,
                element: String::from_utf8_lossy(e.local_name().as_ref()).into_owned(),
                attributes,
                bad_attribute,
            });
        }
    }
    out
}

/// The first element must be `<fmiModelDescription>` (the deserializer takes any root).
fn check_root(xml: &str) -> Result<(), ReadError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    loop {
        match reader.read_event() {
            Ok(Event::Start(e) | Event::Empty(e)) => {
                let name = e.local_name();
                let name = String::from_utf8_lossy(name.as_ref());
                return if name == ROOT {
                    Ok(())
                } else {
                    Err(ReadError {
                        line: None,
                        message: format!("root element is <{name}>, expected <{ROOT}>"),
                    })
                };
            }
            Ok(Event::Eof) => {
                return Err(ReadError {
                    line: None,
                    message: format!("no <{ROOT}> element"),
                })
            }
            Ok(_) => {}
            Err(e) => {
                return Err(ReadError {
                    line: None,
                    message: format!("malformed XML at byte {}: {e}", reader.error_position()),
                })
            }
        }
    }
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

fn one() -> f64 {
    1.0
}

// `&T`: the signature serde's `skip_serializing_if` calls.
fn is_zero(v: &i32) -> bool {
    *v == 0
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// Simple-type attribute values: numbers with surrounding white space allowed and the message
/// naming the value and the type, `xs:double` written by [`real`], index lists.
mod xs {
    use serde::de::{Deserializer, Error as _};
    use serde::{Deserialize, Serializer};

    use super::real;

    /// A simple type read from an attribute's text.
    pub(super) trait Simple: Sized {
        /// The type, for messages.
        const WHAT: &'static str;
        fn parse(s: &str) -> Option<Self>;
    }

    macro_rules! simple_from_str {
        ($($t:ty => $what:literal),* $(,)?) => {$(
            impl Simple for $t {
                const WHAT: &'static str = $what;
                fn parse(s: &str) -> Option<Self> {
                    s.trim().parse().ok()
                }
            }
        )*};
    }

    simple_from_str!(
        u32 => "an unsigned integer",
        usize => "an unsigned integer",
        i32 => "an Integer",
        f64 => "a Real",
    );

    impl Simple for bool {
        const WHAT: &'static str = "a Boolean (true/false)";
        fn parse(s: &str) -> Option<Self> {
            match s.trim() {
                "true" | "1" => Some(true),
                "false" | "0" => Some(false),
                _ => None,
            }
        }
    }

    /// An attribute that is present (serde takes the field's default when it is absent).
    pub(super) fn required<'de, D: Deserializer<'de>, T: Simple>(d: D) -> Result<T, D::Error> {
        let s = String::deserialize(d)?;
        T::parse(&s).ok_or_else(|| D::Error::custom(format!("{s:?} is not {}", T::WHAT)))
    }

    /// An optional attribute, present.
    pub(super) fn optional<'de, D: Deserializer<'de>, T: Simple>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        required(d).map(Some)
    }

    pub(super) fn double<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&real(*v))
    }

    // `&Option<T>`: the signature serde's `serialize_with` calls.
    pub(super) fn optional_double<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => double(v, s),
            None => s.serialize_none(),
        }
    }

    /// A white-space separated list of unsigned integers (`""` is the empty list).
    pub(super) fn optional_list<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<Vec<usize>>, D::Error> {
        let s = String::deserialize(d)?;
        s.split_whitespace()
            .map(str::parse)
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
            .map_err(|_| D::Error::custom(format!("{s:?} is not a list of unsigned integers")))
    }

    pub(super) fn write_optional_list<S: Serializer>(
        v: &Option<Vec<usize>>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => {
                let text: Vec<String> = v.iter().map(usize::to_string).collect();
                s.serialize_str(&text.join(" "))
            }
            None => s.serialize_none(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A description as another tool might write it: a namespace declaration and schema
    /// location, FMI 2.0.4 attributes, `TypeDefinitions` with `declaredType`s, vendor
    /// annotations, `Annotations` inside a variable, `SourceFiles`, display units, comments and
    /// an unknown element between the variables, white space around numbers.
    const FOREIGN: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- written by hand, after Reference-FMUs' style -->
<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  xsi:noNamespaceSchemaLocation="fmi2ModelDescription.xsd"
  fmiVersion="2.0" modelName="Foreign" guid="{f0}" generationTool="other tool"
  generationDateAndTime="2024-01-01T00:00:00Z" numberOfEventIndicators=" 2 " vendorAttribute="x">
  <ModelExchange modelIdentifier="foreign" canGetAndSetFMUstate="1">
    <SourceFiles><File name="all.c"/></SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="foreign" canHandleVariableCommunicationStepSize="true"
    canSerializeFMUstate="0" maxOutputDerivativeOrder="1" canReturnEarlyAfterIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s"/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="off" value="1"/><Item name="on" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents" description="events"/><Category name="logAll"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime=" 3 " tolerance="1e-6"/>
  <VendorAnnotations><Tool name="other"><anything deep="1"><inside/></anything></Tool></VendorAnnotations>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="w" valueReference="1" causality="output" initial="calculated" canHandleMultipleSetPerTimeInstant="false">
      <Real declaredType="AngularVelocity" min="-INF" max="INF"/>
      <Annotations><Tool name="other"><x/></Tool></Annotations>
    </ScalarVariable>
    <Surprise/>
    <!-- 2 -->
    <ScalarVariable name="mode" valueReference="2" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start=" 2 "/>
    </ScalarVariable>
    <ScalarVariable name="der(w)" valueReference="3"><Real derivative="1" nominal="1e3"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies="" dependenciesKind=""/></Outputs>
    <Derivatives><Unknown index="3" dependencies="1 2" dependenciesKind="dependent fixed"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
"#;

    #[test]
    fn reads_what_another_tool_writes() {
        let d = FmiModelDescription::from_xml(&format!("\u{feff}{FOREIGN}")).unwrap();
        assert_eq!((d.fmi_version.as_str(), d.guid.as_str()), ("2.0", "{f0}"));
        assert_eq!(d.number_of_event_indicators, Some(2));
        assert_eq!(d.generation_date_and_time, "2024-01-01T00:00:00Z");
        assert_eq!(d.variable_naming_convention, None);
        let me = d.model_exchange.as_ref().unwrap();
        assert!(me.can_get_and_set_fmu_state && !me.can_serialize_fmu_state);
        let cs = d.co_simulation.as_ref().unwrap();
        assert!(cs.can_handle_variable_communication_step_size && !cs.can_serialize_fmu_state);
        assert_eq!(cs.max_output_derivative_order, 1);
        let units = &d.unit_definitions.as_ref().unwrap().units;
        assert_eq!(
            units[0].base_unit,
            Some(BaseUnit {
                s: -1,
                rad: 1,
                ..BaseUnit::default()
            })
        );
        assert_eq!(units[1].base_unit.unwrap().offset, 273.15);
        assert_eq!(
            units[1].base_unit.unwrap().factor,
            1.0,
            "the default factor"
        );
        let cats = &d.log_categories.as_ref().unwrap().categories;
        assert_eq!(
            (cats[1].name.as_str(), cats[1].description.as_str()),
            ("logAll", "")
        );
        let de = d.default_experiment.unwrap();
        assert_eq!(
            (de.start_time, de.stop_time, de.step_size),
            (Some(0.0), Some(3.0), None)
        );

        let v = &d.model_variables.variables;
        assert_eq!(
            v.len(),
            3,
            "the unknown element between the variables is skipped"
        );
        assert_eq!(v[0].causality, Causality::Output);
        assert_eq!(v[0].variability, Variability::Continuous, "the default");
        assert_eq!(v[0].initial, Some(Initial::Calculated));
        let w = v[0].real.as_ref().unwrap();
        assert_eq!(w.declared_type.as_deref(), Some("AngularVelocity"));
        assert_eq!(
            (w.min, w.max),
            (Some(f64::NEG_INFINITY), Some(f64::INFINITY))
        );
        assert_eq!(w.unit, None, "a unit of the declared type is not copied");
        let mode = match v[1].type_element() {
            Some(TypeElement::Enumeration(e)) => e,
            other => panic!("{other:?}"),
        };
        assert_eq!((mode.declared_type.as_str(), mode.start), ("Mode", Some(2)));
        assert_eq!(v[2].causality, Causality::Local, "the default");
        assert_eq!(v[2].real.as_ref().unwrap().derivative, Some(1));

        let s = &d.model_structure;
        assert_eq!(
            s.outputs.unknowns[0].dependencies,
            Some(vec![]),
            "depends on nothing"
        );
        assert_eq!(s.derivatives.unknowns[0].dependencies, Some(vec![1, 2]));
        assert_eq!(
            s.derivatives.unknowns[0].dependencies_kind.as_deref(),
            Some("dependent fixed")
        );
        assert!(s.initial_unknowns.is_empty());
    }

    #[test]
    fn written_text_reads_back_to_the_same_document() {
        let d = FmiModelDescription::from_xml(FOREIGN).unwrap();
        let again = FmiModelDescription::from_xml(&d.to_xml()).unwrap();
        assert_eq!(again, d);
    }

    fn err(xml: &str) -> String {
        FmiModelDescription::from_xml(xml).unwrap_err().to_string()
    }

    #[test]
    fn errors_say_where_and_what() {
        let doc = |vars: &str| {
            format!("<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\">\n<ModelVariables>\n{vars}\n</ModelVariables>\n</fmiModelDescription>")
        };
        assert_eq!(
            err(&doc(
                r#"<ScalarVariable name="a" valueReference="-1"><Real/></ScalarVariable>"#
            )),
            r#"line 3: ScalarVariable "a": valueReference "-1" is not an unsigned integer"#
        );
        assert_eq!(
            err(&doc("<ScalarVariable name=\"a\" valueReference=\"1\">\n<Integer start=\"1.5\"/></ScalarVariable>")),
            r#"line 4: Integer of variable "a": start "1.5" is not an Integer"#
        );
        assert!(err(&doc(
            r#"<ScalarVariable name="a" causality="in"><Real/></ScalarVariable>"#
        ))
        .starts_with(r#"line 3: ScalarVariable "a": unknown causality "in" (one of parameter, "#));
        let twice = err(&doc(
            r#"<ScalarVariable name="a" name="b"><Real/></ScalarVariable>"#,
        ));
        assert!(
            twice.starts_with(r#"line 3: ScalarVariable "a": bad attribute: "#)
                && twice.contains("duplicated attribute"),
            "{twice}"
        );
        assert!(err("<fmi2ModelDescription/>").contains("root element is <fmi2ModelDescription>"));
        assert!(err("").contains("no <fmiModelDescription> element"));
        assert!(err("<fmiModelDescription><a></b></fmiModelDescription>")
            .starts_with("malformed XML at byte "));
        assert!(err("<fmiModelDescription guid=\"&unknown;\"/>").contains("bad attribute"));
        assert!(err("<fmiModelDescription><ModelVariables>").contains("end of document"));
    }
}
