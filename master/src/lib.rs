//! The `uris` co-simulation master: import FMI 2.0 FMUs ([`import`]; Model Exchange ones are
//! integrated by [`integrator`] behind the same `do_step`), read SSP 1.0
//! system descriptions ([`system`]), run them with a fixed-step master algorithm ([`algorithm`])
//! and record the results ([`record`]). A generic library: it knows no particular FMU or system;
//! a study tells it what it needs through [`section`] (start values derived from the FMUs, a
//! section of the run summary) and [`system::BuiltinSystem`] (a description compiled into a
//! program), as `uris-study` does for URIS.
//!
//! Code map:
//! - [`import`]: [`import::Fmu`] (safe unzip into a private temporary directory, the parsed
//!   [`import::ModelDescription`], one `dlopen` shared by all instances, the `fmi2*` symbols of
//!   the common, Co-Simulation and Model Exchange sets resolved up front) and
//!   [`import::Instance`] (one component, typed `Result<Status, FmiError>` calls, freed on drop;
//!   a Model Exchange instance integrates in `do_step`, [`import::me`]).
//! - [`integrator`]: Euler, RK4, Dormand–Prince 5(4) and the state-event root finder. The printf-style FMI logger is
//!   `src/logger_shim.c` (built by `build.rs`), which formats and hands the text to Rust.
//! - [`system`]: the `.ssd` / `.ssp` reader ([`system::ssd`]), systems compiled into a program,
//!   binding a description to FMUs into a checked [`system::Plan`], and
//!   [`system::gauss_seidel_order`].
//! - [`algorithm`]: [`Schedule`] (t0 + n·h, the last step ends exactly at the stop time),
//!   Gauss-Seidel and Jacobi, parallel episodes, [`run_system`] (the library entry point).
//! - [`record`]: CSV writer and the per-episode summary found by variable names; [`section`]:
//!   the hooks.
//! - [`input`]: `--input` CSV files (zero-order hold).
//! - [`fuzz`], [`info`]: the `uris fuzz` and `uris info` commands.
//!
//! Invariants: nothing here panics on bad input (archives, XML, binaries, systems, command-line
//! values are errors with a message); an instance that returned `fmi2Fatal` is never called
//! again.

pub mod algorithm;
pub mod error;
pub mod fuzz;
pub mod import;
pub mod info;
pub mod input;
pub mod integrator;
pub mod interrupt;
pub mod pool;
mod probe;
pub mod record;
pub mod section;
pub mod system;
pub mod value;
mod xml_attrs;

pub use algorithm::{
    run_system, Algorithm, Diagnostic, DiagnosticSink, EpisodeResult, InterfaceChoice, RunConfig,
    RunResult, Schedule, SystemSource,
};
pub use error::{Error, ImportError, Result, SystemError};
