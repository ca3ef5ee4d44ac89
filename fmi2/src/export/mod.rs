//! The generic FMI 2.0 glue behind [`export_fmu!`](crate::export_fmu): one function per `fmi2*`
//! entry point, generic over the [`Model`](crate::Model).
//!
//! Every entry point that takes an instance runs through one guard (`guard`): NULL instance, the
//! allowed-state mask of the function (as Reference-FMUs' `fmi2Functions.c`, with separate
//! Co-Simulation and Model Exchange states), and `catch_unwind`. A body returns
//! `Err(message)` for every bad argument; the guard logs `"<function>: <message>"` and moves the
//! instance to the Error state, from which only getters, FMU-state functions, `fmi2Reset` and
//! `fmi2FreeInstance` are allowed. A panic becomes `fmi2Fatal` and the instance then refuses
//! every call but `fmi2FreeInstance`.
//!
//! The success paths of `fmi2DoStep` and `fmi2Get/SetReal` neither allocate nor format.
//!
//! - `phase`: the states of the standard's state machines and each function's allowed states;
//! - `instance`: [`Instance`], the value-reference index, the glue's part of an FMU state;
//! - `guard`: the one guard, panic containment, the checked pointer and number arguments;
//! - `common`: instantiation, set-up, initialization, termination, reset;
//! - `values`: the getters and setters;
//! - `fmu_state`: FMU states and their serialized form;
//! - `co_simulation`, `model_exchange`: the functions of each interface;
//! - `export_macro`: [`export_fmu!`](crate::export_fmu), the C entry points of a model type.
#![allow(clippy::missing_safety_doc)]

mod co_simulation;
mod common;
mod export_macro;
mod fmu_state;
mod guard;
mod instance;
mod model_exchange;
mod phase;
mod values;

pub use co_simulation::*;
pub use common::*;
pub use fmu_state::*;
pub use instance::Instance;
pub use model_exchange::*;
pub use phase::Phase;
pub use values::*;
