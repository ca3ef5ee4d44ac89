//! One FMU instance: the model, its logger and environment, the value-reference index and the
//! glue's own state (the part of an FMU state that is not the model's).

use std::collections::HashSet;
use std::ffi::CString;

use super::phase::Phase;
use crate::logger::FmiLogger;
use crate::model::{Environment, Model, ValueReference, VarType};
use crate::schema::{settable, Settable};
use crate::types::fmi2Status;

/// Value-reference lookup and per-variable set permissions, built once per instance.
pub(crate) struct VariableIndex {
    /// `(type, vr, index into variables)`, sorted by `(type, vr)`.
    by_ref: Vec<(u8, ValueReference, u32)>,
    /// Per type (`ty as usize`): `index + 1` of the variable with value reference `vr` at
    /// `[vr]`, 0 where there is none; the getters and setters look every reference up on every
    /// call, and a binary search was most of their cost. Empty for a type whose references are
    /// too sparse for a table (then `by_ref` is searched).
    dense: [Vec<u32>; 4],
    pub settable: Vec<Settable>,
}

impl VariableIndex {
    /// Largest value reference held in a dense table (a table of at most 256 KiB per type).
    const DENSE_LIMIT: ValueReference = 1 << 16;

    pub fn new<M: Model>() -> Self {
        let vars = M::info().variables;
        let mut by_ref: Vec<_> = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.ty as u8, v.vr, i as u32))
            .collect();
        by_ref.sort_unstable();
        let mut dense: [Vec<u32>; 4] = Default::default();
        for (ty, table) in dense.iter_mut().enumerate() {
            let refs = || by_ref.iter().filter(|&&(t, _, _)| usize::from(t) == ty);
            let Some(max) = refs().map(|&(_, r, _)| r).max() else {
                continue;
            };
            if max < Self::DENSE_LIMIT {
                *table = vec![0; max as usize + 1];
                // The first of equal references, as sorted (aliases share one).
                for &(_, r, i) in refs().rev() {
                    table[r as usize] = i + 1;
                }
            }
        }
        Self {
            by_ref,
            dense,
            settable: vars.iter().map(settable).collect(),
        }
    }

    /// Index of the variable of type `ty` with reference `vr`; the error names the problem.
    #[inline(always)]
    pub fn find<M: Model>(&self, ty: VarType, vr: ValueReference) -> Result<usize, String> {
        match self.dense[ty as usize].get(vr as usize) {
            Some(&i) if i != 0 => Ok(i as usize - 1),
            _ => self.search::<M>(ty, vr),
        }
    }

    #[cold]
    #[inline(never)]
    fn search<M: Model>(&self, ty: VarType, vr: ValueReference) -> Result<usize, String> {
        match self
            .by_ref
            .binary_search_by(|&(t, r, _)| (t, r).cmp(&(ty as u8, vr)))
        {
            Ok(k) => Ok(self.by_ref[k].2 as usize),
            Err(_) => Err(match M::info().variables.iter().find(|v| v.vr == vr) {
                Some(v) => format!(
                    "value reference {vr} ({}) is a {:?}, not a {ty:?}",
                    v.name, v.ty
                ),
                None => format!("unknown value reference {vr} for type {ty:?}"),
            }),
        }
    }
}

/// One FMU instance: the model plus everything the glue keeps about it.
pub struct Instance<M: Model> {
    pub(crate) model: M,
    pub(crate) log: FmiLogger,
    pub(crate) env: Environment,
    pub(crate) guid: String,
    pub(crate) variables: VariableIndex,
    pub(crate) glue: GlueState,
    /// Keeps the strings handed out by `fmi2GetString` alive until the next call.
    pub(crate) strings: Vec<CString>,
    /// The FMU states this instance has handed out and not yet freed (their addresses). A
    /// pointer not in here is refused without being read, so a freed or foreign state is an
    /// error rather than a read of freed memory.
    pub(crate) live_states: HashSet<usize>,
    /// The reference lists last found valid, per getter and setter type.
    pub(crate) checked: CheckedRefs,
}

/// The last list of value references each `fmi2Get*` and `fmi2Set*` found valid, per type
/// (`VarType as usize`); a setter's with the state it was checked in, since what may be set
/// depends on it. A master passes the same lists at every step: comparing a list with the last
/// one is cheaper than looking each reference up again. The variables of an instance never
/// change, so a list once valid for a getter stays valid; a different list is checked in full.
#[derive(Default)]
pub(crate) struct CheckedRefs {
    pub get: [Vec<ValueReference>; 4],
    pub set: [(Option<Phase>, Vec<ValueReference>); 4],
}

impl CheckedRefs {
    /// Lists longer than this are checked at every call rather than kept.
    pub const MAX_KEPT: usize = 4096;
}

/// The glue's part of an FMU state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct GlueState {
    pub phase: Phase,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_step: fmi2Status,
    pub terminate_requested: bool,
    /// `fmi2SetupExperiment` was called (it must precede `fmi2EnterInitializationMode`).
    pub experiment_set_up: bool,
    /// Model Exchange: the time of the last completed integrator step or event; `fmi2SetTime`
    /// may not go back before it.
    pub committed_time: f64,
}

impl GlueState {
    pub const INITIAL: Self = Self {
        phase: Phase::Instantiated,
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        last_step: fmi2Status::fmi2OK,
        terminate_requested: false,
        experiment_set_up: false,
        committed_time: 0.0,
    };
}
