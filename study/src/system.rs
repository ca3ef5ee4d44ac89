//! The URIS system (`systems/uris.ssd`: controller and vehicle, all connections, default
//! parameters), compiled in, and the master's configuration of a run of it.

use std::path::PathBuf;
use std::sync::Arc;

use uris::system::BuiltinSystem;
use uris::{DiagnosticSink, RunConfig, SystemSource};

use crate::learners::Learners;

/// The URIS system; its sources `uris_controller.fmu` and `uris_vehicle.fmu` are looked up in
/// the run's FMU directories.
pub static URIS_SYSTEM: BuiltinSystem = BuiltinSystem {
    file: "built-in systems/uris.ssd",
    origin: "the default URIS system",
    ssd: include_str!("../../systems/uris.ssd"),
};

/// The built-in URIS system as a system source.
#[must_use]
pub fn uris_system() -> SystemSource {
    SystemSource::Builtin(&URIS_SYSTEM)
}

/// A run of `system` with the study's summary section (the learners), FMUs looked up in
/// `fmu_dirs`, the run's warnings and notes on stderr ([`stderr_diagnostics`]), everything
/// else at the master's defaults.
#[must_use]
pub fn uris_run_config(system: SystemSource, fmu_dirs: Vec<PathBuf>) -> RunConfig {
    RunConfig {
        fmu_dirs,
        sections: vec![Arc::new(Learners)],
        diagnostics: stderr_diagnostics(),
        ..RunConfig::new(system)
    }
}

/// The sink of the study's runs and of `uris run`: each warning or note of a run as one line
/// on stderr, `warning: …` or `note: …`.
#[must_use]
pub fn stderr_diagnostics() -> DiagnosticSink {
    DiagnosticSink::new(|d| eprintln!("{}: {d}", d.severity()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use uris::system::{gauss_seidel_order, LoadedSystem};

    #[test]
    fn the_default_system_parses() {
        let s = LoadedSystem::builtin(&URIS_SYSTEM).unwrap().description;
        let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["controller", "vehicle"]);
        assert_eq!(s.connections.len(), 14);
        let idx = |n: &str| names.iter().position(|x| *x == n).unwrap();
        let edges: Vec<(usize, usize)> = s
            .connections
            .iter()
            .map(|c| (idx(&c.from.component), idx(&c.to.component)))
            .collect();
        assert_eq!(
            gauss_seidel_order(2, &edges),
            [idx("controller"), idx("vehicle")]
        );
        assert_eq!(s.default_experiment.step_size, Some(1.0));
        assert_eq!(s.default_experiment.stop_time, Some(100_000.0));
    }
}
