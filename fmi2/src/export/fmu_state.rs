//! FMU states: get, set and free through a per-instance registry of live states (a freed,
//! foreign or stray pointer is refused without being read), and the serialized form (header,
//! glue state, model payload, length, FNV-1a checksum).

use std::collections::HashSet;
use std::os::raw::{c_int, c_void};

use super::guard::{guard, out_ref, slice_in, slice_out};
use super::instance::{GlueState, Instance};
use super::phase::{allowed, EntryPoint, Phase};
use crate::model::{Model, ModelResult};
use crate::state::{checksum, Reader, Writer};
use crate::types::*;

/// What `fmi2GetFMUstate` hands out.
pub(crate) struct Snapshot<M> {
    pub model_exchange: bool,
    pub glue: GlueState,
    pub model: M,
}

/// First bytes of a serialized FMU state.
pub const SERIALIZED_MAGIC: [u8; 8] = *b"FMI2STAT";
/// Version of the serialized format; bump when the layout changes.
pub const SERIALIZED_VERSION: u32 = 2;

/// The live FMU state `p` of this instance; anything else (NULL, freed, another instance's,
/// a stray pointer) is an error, found without reading the memory behind `p`.
fn snapshot_ref<M: Model>(
    live: &mut HashSet<usize>,
    p: fmi2FMUstate,
) -> Result<&mut Snapshot<M>, String> {
    if p.is_null() {
        return Err("argument FMUstate is NULL".into());
    }
    if !live.contains(&(p as usize)) {
        return Err(
            "FMUstate is not a live state of this instance (already freed, or from another \
             instance)"
                .into(),
        );
    }
    // SAFETY: `p` is in the registry, so it came from `Box::into_raw` of a `Snapshot<M>` in
    // `store_snapshot` and has not been freed; the borrow of the registry keeps any other
    // access to the snapshot out for its lifetime.
    Ok(unsafe { &mut *p.cast::<Snapshot<M>>() })
}

/// Stores `snap` in the state `*slot` (a new state if NULL, else overwrites that live state).
fn store_snapshot<M: Model>(
    live: &mut HashSet<usize>,
    slot: &mut fmi2FMUstate,
    snap: Snapshot<M>,
) -> Result<(), String> {
    if slot.is_null() {
        let p = Box::into_raw(Box::new(snap));
        live.insert(p as usize);
        *slot = p.cast::<c_void>();
    } else {
        *snapshot_ref::<M>(live, *slot)? = snap;
    }
    Ok(())
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetFMUstate", allowed::FMU_STATE),
            &mut |inst| {
                let slot = out_ref(state, "FMUstate")?;
                let snap = Snapshot {
                    model_exchange: inst.env.model_exchange,
                    glue: inst.glue,
                    model: inst.model.clone(),
                };
                store_snapshot(&mut inst.live_states, slot, snap)?;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetFMUstate", allowed::FMU_STATE),
            &mut |inst| {
                let snap = snapshot_ref::<M>(&mut inst.live_states, state)?;
                if snap.model_exchange != inst.env.model_exchange {
                    return Err(
                        "FMUstate belongs to an instance of the other interface type".into(),
                    );
                }
                inst.model = snap.model.clone();
                inst.glue = snap.glue;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2FreeFMUstate", allowed::FMU_STATE),
            &mut |inst| {
                let slot = out_ref(state, "FMUstate")?;
                if slot.is_null() {
                    return Ok(fmi2Status::fmi2OK);
                }
                snapshot_ref::<M>(&mut inst.live_states, *slot)?;
                inst.live_states.remove(&(*slot as usize));
                // SAFETY: `*slot` was live (checked above): a `Box<Snapshot<M>>` from
                // `store_snapshot`, now out of the registry, so it is freed exactly once.
                drop(Box::from_raw((*slot).cast::<Snapshot<M>>()));
                *slot = std::ptr::null_mut();
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// Serialized FMU state: magic, format version, GUID, interface flag, glue fields, the model
/// payload (length-prefixed), the total length, and the checksum of everything before it
/// ([`checksum`]) as the last 8 bytes.
fn serialize<M: Model>(guid: &str, snap: &Snapshot<M>) -> Vec<u8> {
    let mut w = Writer::default();
    w.bytes.extend_from_slice(&SERIALIZED_MAGIC);
    w.u32(SERIALIZED_VERSION);
    w.str(guid);
    w.bool(snap.model_exchange);
    let g = &snap.glue;
    w.u32(g.phase.bit());
    w.f64(g.time);
    w.f64(g.start_time);
    w.bool(g.stop_time.is_some());
    w.f64(g.stop_time.unwrap_or(0.0));
    w.u32(g.last_step as u32);
    w.bool(g.terminate_requested);
    w.bool(g.experiment_set_up);
    w.f64(g.committed_time);
    let mut payload = Writer::default();
    snap.model.serialize(&mut payload);
    w.raw(&payload.bytes);
    let total = w.bytes.len() as u64 + 16;
    w.u64(total);
    let sum = checksum(&w.bytes);
    w.u64(sum);
    w.bytes
}

/// Recomputes the checksum at the end of a serialized FMU state after its bytes were edited on
/// purpose (by a test or a fuzzer that wants the field checks behind the checksum to run).
pub fn reseal_serialized_state(bytes: &mut [u8]) {
    if let Some(at) = bytes.len().checked_sub(8) {
        let sum = checksum(&bytes[..at]);
        bytes[at..].copy_from_slice(&sum.to_le_bytes());
    }
}

fn deserialize<M: Model>(inst: &Instance<M>, data: &[u8]) -> ModelResult<Snapshot<M>> {
    let mut r = Reader::new(data);
    let magic = r
        .u64()
        .map_err(|_| format!("serialized state too short ({} bytes)", data.len()))?;
    if magic.to_le_bytes() != SERIALIZED_MAGIC {
        return Err("not a serialized FMU state of this FMU (wrong magic bytes)".into());
    }
    let version = r.u32()?;
    if version != SERIALIZED_VERSION {
        return Err(format!(
            "serialized state has format version {version}, this FMU reads {SERIALIZED_VERSION}"
        )
        .into());
    }
    let (body, sum) = data.split_at(data.len().saturating_sub(8).max(12));
    let stored = sum
        .try_into()
        .map(u64::from_le_bytes)
        .map_err(|_| "serialized state truncated: no checksum".to_string())?;
    if checksum(body) != stored {
        return Err("serialized state corrupt: checksum mismatch".into());
    }
    let g = r.str()?;
    if g != inst.guid {
        return Err(format!(
            "serialized state is for GUID {g}, this FMU is {}",
            inst.guid
        )
        .into());
    }
    let model_exchange = r.bool()?;
    if model_exchange != inst.env.model_exchange {
        return Err("serialized state belongs to an instance of the other interface type".into());
    }
    let phase_bits = r.u32()?;
    // A state is never taken in the Fatal state, so such bytes are corrupt too.
    let phase = Phase::from_bits(phase_bits)
        .filter(|&p| p != Phase::Fatal)
        .ok_or_else(|| format!("serialized state corrupt: state {phase_bits}"))?;
    let time = r.finite_f64("time")?;
    let start_time = r.finite_f64("start time")?;
    let has_stop = r.bool()?;
    let stop = r.finite_f64("stop time")?;
    if has_stop && stop < start_time {
        return Err(format!(
            "serialized state corrupt: stop time {stop} before start time {start_time}"
        )
        .into());
    }
    let last = r.u32()?;
    let last_step = match last {
        0..=5 => fmi2Status::from_raw(last as c_int),
        _ => return Err(format!("serialized state corrupt: status {last}").into()),
    };
    let terminate_requested = r.bool()?;
    let experiment_set_up = r.bool()?;
    let committed_time = r.finite_f64("committed time")?;
    let payload = r.raw()?;
    let total = r.u64()?;
    let _checksum = r.u64()?;
    if r.remaining() != 0 {
        return Err(format!("serialized state has {} bytes after its end", r.remaining()).into());
    }
    if total != data.len() as u64 {
        return Err(format!(
            "serialized state length field {total} does not match the buffer size {}",
            data.len()
        )
        .into());
    }
    let mut model = inst.model.clone();
    let mut pr = Reader::new(payload);
    model.deserialize(&mut pr)?;
    if pr.remaining() != 0 {
        return Err(format!("model payload has {} unread bytes", pr.remaining()).into());
    }
    Ok(Snapshot {
        model_exchange,
        glue: GlueState {
            phase,
            time,
            start_time,
            stop_time: has_stop.then_some(stop),
            last_step,
            terminate_requested,
            experiment_set_up,
            committed_time,
        },
        model,
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SerializedFMUstateSize", allowed::FMU_STATE),
            &mut |inst| {
                let size = out_ref(size, "size")?;
                let snap = snapshot_ref::<M>(&mut inst.live_states, state)?;
                *size = serialize(&inst.guid, snap).len();
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SerializeFMUstate", allowed::FMU_STATE),
            &mut |inst| {
                let snap = snapshot_ref::<M>(&mut inst.live_states, state)?;
                let bytes = serialize(&inst.guid, snap);
                if size != bytes.len() {
                    return Err(format!(
                    "size is {size} but the serialized state has {} bytes (see fmi2SerializedFMUstateSize)",
                    bytes.len()
                ).into());
                }
                let out = slice_out(buffer.cast::<u8>(), size, "serializedState[]")?;
                out.copy_from_slice(&bytes);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2DeSerializeFMUstate", allowed::FMU_STATE),
            &mut |inst| {
                let slot = out_ref(state, "FMUstate")?;
                let data = slice_in(buffer.cast::<u8>(), size, "serializedState[]")?;
                let snap = deserialize(inst, data)?;
                store_snapshot(&mut inst.live_states, slot, snap)?;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}
