//! The `uris` co-simulation master: import FMI 2.0 Co-Simulation FMUs ([`import`]), read SSP 1.0
//! system descriptions ([`system`]), run them with a fixed-step master algorithm ([`algorithm`])
//! and record the results ([`record`]).

pub mod algorithm;
pub mod bench;
pub mod error;
pub mod experiment;
pub mod import;
pub mod info;
pub mod pack;
pub mod record;
pub mod system;
pub mod value;

pub use algorithm::{run_system, Algorithm, EpisodeResult, RunConfig, RunResult, Schedule, SystemSource};
pub use error::{Error, ImportError, Result, SystemError};
