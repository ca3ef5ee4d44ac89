//! The coordinator of a URIS run: the controller's Integer parameter `coordination`, whose codes
//! are `fmu_controller::coordination::Coordination`'s (the only place they are written), set
//! on every component that declares it (a [`uris::section::StartValues`] hook).
//!
//! Three names, three roles: [`Coordination`] is the controller's own scheme (and its code);
//! [`Coordinator`] is the study's name for one (in episode ids, sweep files and reports); the
//! binary's `CoordinatorArg` is its spelling on the command line.

use fmu_controller::coordination::Coordination;
use serde::Serialize;
use uris::section::{ComponentView, StartValues};
use uris::system::ParamOverride;

/// The coordinators the experiment compares (the controller's `coordination` parameter, as
/// [`Coordination`]; this type adds the names of the command line, the sweep file and the
/// reports).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Coordinator {
    Hybrid,
    Competitive,
    Cooperative,
}

impl From<Coordinator> for Coordination {
    fn from(c: Coordinator) -> Self {
        match c {
            Coordinator::Hybrid => Coordination::Hybrid,
            Coordinator::Competitive => Coordination::Competitive,
            Coordinator::Cooperative => Coordination::Cooperative,
        }
    }
}

impl Coordinator {
    /// Value of the controller's Integer parameter `coordination` (the controller's own code).
    #[must_use]
    pub fn parameter(self) -> i32 {
        Coordination::from(self).code()
    }

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Coordinator::Hybrid => "hybrid",
            Coordinator::Competitive => "competitive",
            Coordinator::Cooperative => "cooperative",
        }
    }
}

/// Sets `coordination` on every component with an Integer parameter of that name; a system
/// without one is an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoordinationParam(pub Coordination);

impl StartValues for CoordinationParam {
    fn start_values(&self, components: &[ComponentView<'_>]) -> Result<Vec<ParamOverride>, String> {
        let out: Vec<ParamOverride> = components
            .iter()
            .filter(|c| {
                c.model.variable("coordination").is_some_and(|v| {
                    v.ty == fmi2::VarType::Integer && v.causality == fmi2::Causality::Parameter
                })
            })
            .map(|c| ParamOverride {
                component: c.name.to_owned(),
                variable: "coordination".into(),
                value: self.0.code().to_string(),
            })
            .collect();
        if out.is_empty() {
            return Err(
                "--coordination: no component has an Integer parameter `coordination`".into(),
            );
        }
        Ok(out)
    }
}
