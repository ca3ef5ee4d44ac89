//! FMI 2.0 in Rust: the C types, the variable schema a model declares once, the generated
//! `modelDescription.xml`, and the export glue that turns a [`Model`] into the `fmi2*` C ABI.
//!
//! This is the only crate on the FMU side that contains `unsafe`: every block says why it is
//! sound (`// SAFETY:`), and an `unsafe fn` does nothing unsafe outside such a block. The face
//! crates deny `unsafe_code`; only the items [`export_fmu!`] generates are allowed it.
//!
//! - [`model`]: the contract a model implements ([`Model`], [`ModelInfo`], [`Variable`]).
//! - [`model_description`]: the `modelDescription.xml` document as serde types
//!   ([`model_description::FmiModelDescription`]), written and read with quick-xml; the one
//!   model of the file for the exporter here and for importers.
//! - [`xml`]: [`xml::model_description`] (the document of a [`ModelInfo`], serialized),
//!   [`xml::guid`] and [`validate`], all computed from the [`ModelInfo`]; a face crate's test
//!   compares the generated text with the committed file.
//! - [`export`] and [`export_fmu!`]: all FMI 2.0 functions (common, Co-Simulation, Model
//!   Exchange) for one `Model` type, with the call-sequence state machine of the standard, the
//!   argument checks, FMU state get/set/serialize, and panics contained as `fmi2Fatal`.
//! - [`functions`]: [`fmi2_function_table!`], every FMI 2.0 signature written once, from which
//!   `export_fmu!` makes the entry points and an importer its function-pointer tables.
//! - [`logger`]: the importer's logger with category filtering, always called with `"%s"`.
//! - [`uri`]: `fmuResourceLocation` decoding.
//! - [`state`]: the byte format of a model's part of a serialized FMU state.
//!
//! In Model Exchange the continuous state vector is ordered as the variables that declare
//! `derivative_of` appear in [`ModelInfo::variables`] (the order of `<Derivatives>`).

#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

pub mod export;
pub mod functions;
pub mod logger;
pub mod model;
pub mod model_description;
pub(crate) mod schema;
pub mod state;
pub mod types;
pub mod uri;
pub mod xml;

pub use model::*;
pub use xml::validate;
