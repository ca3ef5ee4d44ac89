//! A bare `.fmu` given as the system: a one-component system.

use std::path::{Path, PathBuf};

use super::{ComponentDecl, Experiment, SystemDescription};
use crate::error::{Error, ImportError, Result};
use crate::import::read_model_description;

/// The one-component system of a bare `.fmu`: the component is named by the FMU's
/// Co-Simulation `modelIdentifier` (the Model Exchange one for an FMU without Co-Simulation)
/// and its source is the archive's absolute path.
pub fn single_fmu_system(path: &Path) -> Result<SystemDescription> {
    let md = read_model_description(path)?;
    let id = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.clone())
        .or_else(|| md.model_exchange.clone())
        .ok_or_else(|| ImportError::NoInterface {
            path: path.to_owned(),
        })?;
    let source: PathBuf = std::path::absolute(path).map_err(|e| Error::io(path, e))?;
    Ok(SystemDescription {
        name: id.clone(),
        components: vec![ComponentDecl {
            name: id,
            source: source.to_string_lossy().into_owned(),
            connectors: Vec::new(),
            parameters: Vec::new(),
        }],
        connections: Vec::new(),
        default_experiment: Experiment::default(),
    })
}
