//! `fmi2Get*` and `fmi2Set*`: value references checked against the declaration, settability
//! per causality, variability and state, non-finite reals refused.

use std::ffi::CString;

use super::guard::{c_str, guard, slice_in, slice_out};
use super::instance::{CheckedRefs, Instance};
use super::phase::{allowed, EntryPoint, Phase};
use crate::model::{Model, ValueReference, VarType};
use crate::schema::Settable;
use crate::types::*;

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetReal", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                check_get(inst, VarType::Real, refs)?;
                inst.model.get_reals(refs, out);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetInteger", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                check_get(inst, VarType::Integer, refs)?;
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    *o = inst.model.get_integer(*r);
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetBoolean", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                check_get(inst, VarType::Boolean, refs)?;
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    *o = if inst.model.get_boolean(*r) {
                        fmi2True
                    } else {
                        fmi2False
                    };
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetString", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                check_get(inst, VarType::String, refs)?;
                inst.strings.clear();
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    let s = inst.model.get_string(*r);
                    let s = CString::new(s)
                        .map_err(|_| format!("string value of vr {r} contains a NUL byte"))?;
                    // The heap buffer of a CString does not move when the Vec grows.
                    *o = s.as_ptr();
                    inst.strings.push(s);
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// Checks that every reference of `refs` is a variable of type `ty`, before any value is
/// read; the first that is not is the error. The last valid list is kept (`CheckedRefs`).
fn check_get<M: Model>(
    inst: &mut Instance<M>,
    ty: VarType,
    refs: &[ValueReference],
) -> Result<(), String> {
    let kept = &mut inst.checked.get[ty as usize];
    if kept.as_slice() == refs {
        return Ok(());
    }
    for &r in refs {
        inst.variables.find::<M>(ty, r)?;
    }
    if refs.len() <= CheckedRefs::MAX_KEPT {
        kept.clear();
        kept.extend_from_slice(refs);
    }
    Ok(())
}

/// Checks that every reference of `refs` is a variable of type `ty` that may be set in the
/// current state, before any value is set; the first that is not is the error. The last valid
/// list is kept with its state (`CheckedRefs`).
fn check_set<M: Model>(
    inst: &mut Instance<M>,
    ty: VarType,
    refs: &[ValueReference],
) -> Result<(), String> {
    let phase = inst.glue.phase;
    let (kept_phase, kept) = &mut inst.checked.set[ty as usize];
    if *kept_phase == Some(phase) && kept.as_slice() == refs {
        return Ok(());
    }
    // Which of the permissions applies is the same for the whole list.
    let permitted: fn(&Settable) -> bool = match phase {
        Phase::Instantiated => |s| s.instantiated,
        Phase::InitializationMode => |s| s.initialization,
        Phase::StepComplete | Phase::EventMode => |s| s.initialized,
        Phase::ContinuousTimeMode => |s| s.continuous_time,
        _ => |_| false,
    };
    for &vr in refs {
        let idx = inst.variables.find::<M>(ty, vr)?;
        if !permitted(&inst.variables.settable[idx]) {
            return Err(not_settable::<M>(idx, vr, phase));
        }
    }
    if refs.len() <= CheckedRefs::MAX_KEPT {
        *kept_phase = Some(phase);
        kept.clear();
        kept.extend_from_slice(refs);
    }
    Ok(())
}

#[cold]
#[inline(never)]
fn not_settable<M: Model>(idx: usize, vr: ValueReference, phase: Phase) -> String {
    let v = &M::info().variables[idx];
    format!(
        "variable {} (vr {vr}, causality {}, variability {}) cannot be set in state {phase:?}",
        v.name,
        v.causality.name(),
        v.variability.name(),
    )
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetReal", allowed::SET_REAL),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                check_set(inst, VarType::Real, refs)?;
                // One vectorized test of the whole list; the search only for the message.
                if vals.iter().fold(false, |any, v| any | !v.is_finite()) {
                    if let Some((r, v)) = refs.iter().zip(vals).find(|(_, v)| !v.is_finite()) {
                        return Err(format!("value {v} for vr {r} is not finite").into());
                    }
                }
                for (&r, &v) in refs.iter().zip(vals) {
                    inst.model.set_real(r, v)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetInteger", allowed::SET_OTHER),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                check_set(inst, VarType::Integer, refs)?;
                for (&r, &v) in refs.iter().zip(vals) {
                    inst.model.set_integer(r, v)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetBoolean", allowed::SET_OTHER),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                check_set(inst, VarType::Boolean, refs)?;
                for (&r, &v) in refs.iter().zip(vals) {
                    inst.model.set_boolean(r, v != fmi2False)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetString", allowed::SET_OTHER),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                check_set(inst, VarType::String, refs)?;
                for (i, &p) in vals.iter().enumerate() {
                    c_str(p, &format!("value[{i}]"))?;
                }
                for (i, (&r, &p)) in refs.iter().zip(vals).enumerate() {
                    inst.model
                        .set_string(r, c_str(p, &format!("value[{i}]"))?)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}
