//! The URIS AUV as a pure library: 4-DOF hydrodynamics, four thrusters, the onboard velocity
//! controller, a pool with obstacles and a moving target, seven sonars and a tracking camera
//! with seeded Gaussian noise.
//!
//! No `unsafe`, no FMI types and no I/O except [`scenario::Scenario::from_file`], which reads
//! the scenario file it is handed. The FMI face is the `uris_vehicle` crate.
//!
//! Map: [`params`] (every number), [`dynamics`] (the one derivative function over the full
//! state), [`rk4`], [`thrusters`], [`control`], [`scenario`], [`geometry`], [`sensors`],
//! [`rng`], [`vehicle`] (the simulator that sub-steps, resolves contacts and samples sensors) and
//! [`exchange`] (the same model as a hybrid ODE for Model Exchange solvers).

#![forbid(unsafe_code)]

pub mod control;
pub mod dynamics;
pub mod exchange;
pub mod geometry;
pub mod params;
pub mod rk4;
pub mod rng;
pub mod scenario;
pub mod sensors;
pub mod thrusters;
pub mod vehicle;
pub mod worldgen;

/// Numbers for the tests' random poses: uniform in [0, 1) from a 64-bit linear congruential
/// generator started at `seed` (no dependency, the same stream on every platform).
#[cfg(test)]
pub(crate) fn test_unit_stream(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub use control::Setpoints;
pub use dynamics::{derivatives, Drive, State, N_STATES};
pub use params::{Coefficients, ParamError, VehicleParams};
pub use scenario::{Scenario, ScenarioError};
pub use sensors::SensorReadings;
pub use vehicle::{ConfigError, SnapshotError, StepError, Vehicle, VehicleConfig, VehicleSnapshot};
