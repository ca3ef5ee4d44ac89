//! FMI 2.0 in Rust: the C types, the variable schema a model declares once, the generated
//! `modelDescription.xml`, and the export glue that turns a [`Model`] into the `fmi2*` C ABI.
//!
//! This is the only crate on the FMU side that contains `unsafe`.

pub mod export;
pub mod logger;
pub mod model;
pub(crate) mod schema;
pub mod state;
pub mod types;
pub mod uri;
pub mod xml;

pub use model::*;
pub use xml::validate;
