//! The URIS study on the generic `uris` master: the two URIS FMUs built into the program
//! ([`fmus`]), the URIS system ([`system`]), what the master is told about URIS through its hooks
//! (the learners' summary section, [`learners`]; the coordinator parameter, [`coordination`]),
//! and the study's commands: `uris mission` ([`mission`]), `uris experiment` ([`experiment`], with
//! the ablation, Table 3, the figures and the report files), `uris sweep` ([`sweep`]) and
//! `uris bench` ([`mod@bench`]).
//!
//! It uses only the master's public API (`uris::run_system`, `uris::RunConfig`,
//! `uris::section`); the master knows nothing of URIS. The pure model crates (`fmu_vehicle`,
//! `fmu_controller`) are linked for what the study needs of them in-process: the presets, the
//! Q-table file, the scenario, the coordination codes and the in-process benchmark.

pub mod bench;
pub mod coordination;
pub mod experiment;
pub mod fmus;
pub mod learners;
pub mod mission;
pub mod pool;
pub mod sweep;
pub mod system;
pub mod wiring;
pub mod worlds;

pub use coordination::CoordinationParam;
pub use learners::Learners;
pub use system::{stderr_diagnostics, uris_run_config, URIS_SYSTEM};
