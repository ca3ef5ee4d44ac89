//! The URIS control architecture of Carreras et al., *Hybrid Coordination of Reinforcement
//! Learning-based Behaviors for AUV Control*, as a pure library: three behaviors (obstacle
//! avoidance, target following, target recovery), the hybrid coordinator (and the competitive
//! and cooperative coordinators it is compared with), and four Q(λ) learners whose learning
//! rate is scaled by each behavior's control level.
//!
//! No `unsafe`, no FMI types. The only file I/O is in [`tables`], which reads and writes the Q
//! tables at a path it is handed.
//!
//! Code map (no module circle; the workspace's `tests/module_graph.rs` checks it):
//! - [`error`]: the bottom layer, the shared errors, importing nothing of the crate;
//! - [`sensors`]: the sensor vector the controller reads and the sonar geometry;
//! - [`coding`]: equal-width bins with edge saturation;
//! - [`learners`]: the four learned behaviors as data ([`learners::LearnerDef`], Tables 1–2);
//! - [`config`]: [`Config`], the configuration as plain data;
//! - [`params`]: every configuration number as a named parameter, declared once;
//! - [`presets`]: the `paper` and `mission` parameter sets;
//! - [`recovery`]: the preprogrammed target-recovery behavior;
//! - [`guard`]: the preprogrammed safety reflex above obstacle avoidance (off in `paper`);
//! - [`coordination`]: hybrid nodes, competitive and cooperative coordinators;
//! - [`qlambda`]: Peng & Williams Q(λ) with sparse eligibility traces;
//! - [`stats`]: the per-learner performance indexes of the paper's Table 3;
//! - [`controller`]: [`Controller`], one paper iteration per [`Controller::step`];
//! - [`tables`]: the versioned Q-table file format;
//! - [`codec`]: the controller's state as bytes, and [`StateError`] when bytes are not one.
#![forbid(unsafe_code)]

pub mod codec;
pub mod coding;
pub mod config;
pub mod controller;
pub mod coordination;
pub mod error;
pub mod guard;
pub mod learners;
pub mod params;
pub mod presets;
pub mod qlambda;
pub mod recovery;
pub mod rng;
pub mod sensors;
pub mod stats;
pub mod tables;

pub use codec::StateError;
pub use controller::{Config, ConfigError, Controller, LearnerOutputs, Outputs};
pub use coordination::Coordination;
pub use learners::{LearnerDef, LEARNERS, PAPER};
pub use presets::Preset;
pub use qlambda::{QLambda, QParams, QTable};
pub use sensors::Sensors;
pub use tables::TableError;
