//! The coordinator of a URIS run: the controller's Integer parameter `coordination`, whose codes
//! are `fmu_controller::coordination::Coordination`'s (the only place they are written), set
//! on every component that declares it (a [`uris::section::StartValues`] hook).

use fmu_controller::coordination::Coordination;
use uris::section::{ComponentView, StartValues};
use uris::system::ParamOverride;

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
