//! The call generator's randomness and the facts of the FMU under test it draws arguments from.

use std::ffi::CString;

use fmi2::{Causality, VarType, Variability};

use super::oracle::*;
use crate::import::{uri, Fmu};
use crate::value::Value;

/// SplitMix64: small, fast and good enough to pick calls.
pub(super) struct Rng(pub(super) u64);

impl Rng {
    pub(super) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub(super) fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    pub(super) fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
    pub(super) fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
    pub(super) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// A variable as the fuzzer sees it.
#[derive(Clone, Debug)]
pub(super) struct Var {
    pub(super) vr: u32,
    pub(super) ty: VarType,
    pub(super) causality: Causality,
    pub(super) variability: Variability,
    pub(super) start: Option<Value>,
}

/// The FMU's facts the oracle needs.
pub(super) struct Facts {
    pub(super) guid: CString,
    pub(super) resources: CString,
    pub(super) vars: Vec<Var>,
    pub(super) categories: Vec<CString>,
    pub(super) nx: usize,
    pub(super) nz: usize,
    pub(super) states: bool,
    pub(super) serialize: bool,
    pub(super) directional: bool,
    pub(super) interpolate: bool,
    pub(super) output_derivatives: bool,
    pub(super) max_vr: u32,
}

impl Facts {
    pub(super) fn of(fmu: &Fmu) -> Result<Self, String> {
        let md = fmu.model_description();
        let cs = md.co_simulation.clone().unwrap_or_default();
        let c = |s: &str| CString::new(s).map_err(|_| format!("{s:?} contains NUL"));
        let vars: Vec<Var> = md
            .variables
            .iter()
            .map(|v| Var {
                vr: v.value_reference,
                ty: v.ty,
                causality: v.causality,
                variability: v.variability,
                start: v.start.clone(),
            })
            .collect();
        Ok(Self {
            guid: c(&md.guid)?,
            resources: c(&uri::file_uri(&fmu.unpacked_dir().join("resources")))?,
            max_vr: vars.iter().map(|v| v.vr).max().unwrap_or(0),
            vars,
            categories: md
                .log_categories
                .iter()
                .map(|l| c(&l.name))
                .collect::<Result<_, _>>()?,
            nx: md.derivatives.len(),
            nz: md.number_of_event_indicators,
            states: cs.can_get_and_set_fmu_state,
            serialize: cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state,
            directional: cs.provides_directional_derivative,
            interpolate: cs.can_interpolate_inputs,
            output_derivatives: cs.max_output_derivative_order > 0,
        })
    }
}

/// A settable variable for state `st` and a sane value for it, or `None`.
pub(super) fn sane_set(rng: &mut Rng, facts: &Facts, ty: VarType, st: St) -> Option<(u32, Value)> {
    let ok: Vec<&Var> = facts
        .vars
        .iter()
        .filter(|v| v.ty == ty)
        .filter(|v| match st {
            St::Instantiated | St::Initialization => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability != Variability::Constant)
            }
            St::StepComplete | St::Event => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable)
            }
            St::Continuous => {
                v.causality == Causality::Input && v.variability == Variability::Continuous
            }
            _ => false,
        })
        .filter(|v| v.causality == Causality::Input || v.start.is_some())
        .collect();
    if ok.is_empty() {
        return None;
    }
    let v = *rng.pick(&ok);
    let value = match (&v.start, v.causality, ty) {
        (_, Causality::Input, VarType::Real) => Value::Real(rng.unit()),
        (Some(s), _, _) => s.clone(),
        (None, _, VarType::Integer) => Value::Integer(0),
        (None, _, VarType::Boolean) => Value::Boolean(false),
        (None, _, VarType::String) => Value::String(String::new()),
        (None, _, VarType::Real) => Value::Real(0.0),
    };
    Some((v.vr, value))
}

/// A variable of type `ty` that may not be set in state `st` (an output or local after
/// initialization, a constant, a fixed parameter after initialization).
pub(super) fn unsettable(rng: &mut Rng, facts: &Facts, ty: VarType, st: St) -> Option<u32> {
    let bad: Vec<u32> = facts
        .vars
        .iter()
        .filter(|v| v.ty == ty)
        .filter(|v| {
            v.variability == Variability::Constant
                || (matches!(st, St::StepComplete | St::Event | St::Continuous)
                    && (matches!(
                        v.causality,
                        Causality::Output | Causality::Local | Causality::CalculatedParameter
                    ) || (v.causality == Causality::Parameter
                        && v.variability == Variability::Fixed)))
        })
        .map(|v| v.vr)
        .collect();
    (!bad.is_empty()).then(|| *rng.pick(&bad))
}
