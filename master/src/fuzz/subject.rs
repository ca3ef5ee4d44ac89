//! One instance under test, the watchdog's shared state, and the fuzzer's own state.

use std::time::Instant;

use fmi2::types::*;

use super::generator::*;
use super::oracle::*;
use super::*;
use crate::import::logger::LogEnv;
use crate::import::{CsFunctions, Fmu, Functions, MeFunctions};

/// A saved FMU state the fuzzer holds, with the oracle as it was.
pub(super) struct Held {
    pub(super) ptr: fmi2FMUstate,
    pub(super) oracle: Oracle,
}

pub(super) struct Subject<'a> {
    pub(super) f: &'a Functions,
    pub(super) cs_f: &'a CsFunctions,
    pub(super) me_f: Option<&'a MeFunctions>,
    pub(super) c: fmi2Component,
    pub(super) oracle: Oracle,
    pub(super) held: Vec<Held>,
    pub(super) stale: Vec<fmi2FMUstate>,
    pub(super) blobs: Vec<(Vec<u8>, Oracle)>,
    pub(super) last_states: Option<Vec<f64>>,
    pub(super) recent: Vec<String>,
    pub(super) _log: Box<LogEnv>,
    pub(super) _callbacks: Box<fmi2CallbackFunctions>,
}

/// Elements appended to every output buffer; they must come back unchanged.
pub(super) const CANARY: usize = 4;
pub(super) const CANARY_F64: f64 = -7.77e77;

pub(super) fn canary_ok<T: PartialEq + Copy>(buf: &[T], n: usize, mark: T) -> bool {
    buf[n..].iter().all(|&x| x == mark)
}

/// Shared with the watchdog: the call in progress and when it must be over.
pub(super) struct Watch {
    pub(super) deadline_ms: AtomicU64,
    pub(super) call: Mutex<String>,
    pub(super) done: AtomicBool,
}

/// The fuzzer.
pub(super) struct Fuzzer<'a> {
    pub(super) fmu: &'a Fmu,
    pub(super) facts: Facts,
    pub(super) rng: Rng,
    pub(super) options: FuzzOptions,
    pub(super) report: FuzzReport,
    pub(super) started: Instant,
    pub(super) watch: Arc<Watch>,
    /// This call gets sane arguments only.
    pub(super) clean: bool,
}
