//! One episode of the experiment through the two packed FMUs: the URIS connections, fixed-step
//! Gauss-Seidel (controller, then vehicle), communication points `t0 + n·h`, and the recorded
//! variables read at every iteration into memory.

use std::collections::BTreeMap;
use std::path::PathBuf;

use fmi2::VarType;

use super::record::{recorded_variables, EpisodeId, EpisodeRecord};
use crate::import::{Fmu, Instance, InstanceOptions};

/// Everything one episode needs.
#[derive(Clone, Debug)]
pub struct EpisodeSpec {
    pub id: EpisodeId,
    pub iterations: usize,
    pub step: f64,
    pub fmu_dir: PathBuf,
    pub scenario: Option<PathBuf>,
    /// Where the controller saves its Q tables at termination (`q_save_file`).
    pub q_save_file: PathBuf,
}

/// Vehicle output → controller input, same name on both sides (the agreed interface).
const SENSORS: [&str; 11] = [
    "sonar_0",
    "sonar_40",
    "sonar_m40",
    "sonar_90",
    "sonar_m90",
    "sonar_180",
    "sonar_down",
    "target_visible",
    "target_x",
    "target_y",
    "target_z",
];
/// Controller output → vehicle input.
const SETPOINTS: [&str; 3] = ["u_setpoint", "w_setpoint", "r_setpoint"];

/// Value references of a set of variables of one FMU, grouped by type, keeping their order.
#[derive(Default)]
struct Group {
    names: Vec<String>,
    real: Vec<(usize, u32)>,
    integer: Vec<(usize, u32)>,
    boolean: Vec<(usize, u32)>,
}

impl Group {
    fn new(fmu: &Fmu, names: &[&str]) -> Result<Self, String> {
        let md = fmu.model_description();
        let mut g = Group::default();
        for (i, name) in names.iter().enumerate() {
            let v = md
                .variable(name)
                .ok_or_else(|| format!("{} has no variable `{name}`", fmu.path().display()))?;
            let slot = (i, v.value_reference);
            match v.ty {
                VarType::Real => g.real.push(slot),
                VarType::Integer => g.integer.push(slot),
                VarType::Boolean => g.boolean.push(slot),
                VarType::String => return Err(format!("`{name}` is a String, not a number")),
            }
            g.names.push((*name).to_string());
        }
        Ok(g)
    }

    /// Reads the values into `out[i]` (Booleans as 0/1).
    fn read(&self, inst: &mut Instance, buf: &mut Buffers, out: &mut [f64]) -> Result<(), String> {
        buf.vr.clear();
        buf.vr.extend(self.real.iter().map(|s| s.1));
        buf.real.resize(buf.vr.len(), 0.0);
        inst.get_real(&buf.vr, &mut buf.real).map_err(|e| e.to_string())?;
        for (k, (i, _)) in self.real.iter().enumerate() {
            out[*i] = buf.real[k];
        }
        buf.vr.clear();
        buf.vr.extend(self.integer.iter().map(|s| s.1));
        buf.int.resize(buf.vr.len(), 0);
        inst.get_integer(&buf.vr, &mut buf.int).map_err(|e| e.to_string())?;
        for (k, (i, _)) in self.integer.iter().enumerate() {
            out[*i] = f64::from(buf.int[k]);
        }
        buf.vr.clear();
        buf.vr.extend(self.boolean.iter().map(|s| s.1));
        buf.boolean.resize(buf.vr.len(), false);
        inst.get_boolean(&buf.vr, &mut buf.boolean).map_err(|e| e.to_string())?;
        for (k, (i, _)) in self.boolean.iter().enumerate() {
            out[*i] = f64::from(u8::from(buf.boolean[k]));
        }
        Ok(())
    }

    /// Writes `values[i]` to the variables (same layout as [`Group::read`]).
    fn write(&self, inst: &mut Instance, buf: &mut Buffers, values: &[f64]) -> Result<(), String> {
        buf.vr.clear();
        buf.vr.extend(self.real.iter().map(|s| s.1));
        buf.real.clear();
        buf.real.extend(self.real.iter().map(|(i, _)| values[*i]));
        inst.set_real(&buf.vr, &buf.real).map_err(|e| e.to_string())?;
        buf.vr.clear();
        buf.vr.extend(self.integer.iter().map(|s| s.1));
        buf.int.clear();
        buf.int.extend(self.integer.iter().map(|(i, _)| values[*i] as i32));
        inst.set_integer(&buf.vr, &buf.int).map_err(|e| e.to_string())?;
        buf.vr.clear();
        buf.vr.extend(self.boolean.iter().map(|s| s.1));
        buf.boolean.clear();
        buf.boolean.extend(self.boolean.iter().map(|(i, _)| values[*i] != 0.0));
        inst.set_boolean(&buf.vr, &buf.boolean).map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[derive(Default)]
struct Buffers {
    vr: Vec<u32>,
    real: Vec<f64>,
    int: Vec<i32>,
    boolean: Vec<bool>,
}

fn set_param(fmu: &Fmu, inst: &mut Instance, name: &str, value: ParamValue<'_>) -> Result<(), String> {
    let v = fmu
        .model_description()
        .variable(name)
        .ok_or_else(|| format!("{} has no parameter `{name}`", fmu.path().display()))?;
    let vr = [v.value_reference];
    let r = match (value, v.ty) {
        (ParamValue::Int(x), VarType::Integer) => inst.set_integer(&vr, &[x]),
        (ParamValue::Str(s), VarType::String) => inst.set_string(&vr, &[s]),
        _ => return Err(format!("parameter `{name}` has an unexpected type")),
    };
    r.map(|_| ()).map_err(|e| e.to_string())
}

#[derive(Clone, Copy)]
enum ParamValue<'a> {
    Int(i32),
    Str(&'a str),
}

/// Runs one episode and returns its record. The controller's `q_save_file` receives its tables.
pub fn run_episode(spec: &EpisodeSpec) -> Result<EpisodeRecord, String> {
    let vehicle_fmu = Fmu::open(spec.fmu_dir.join("uris_vehicle.fmu")).map_err(|e| e.to_string())?;
    let controller_fmu = Fmu::open(spec.fmu_dir.join("uris_controller.fmu")).map_err(|e| e.to_string())?;
    let tag = format!("{}_{}", spec.id.coordinator.name(), spec.id.index + 1);
    let mut vehicle =
        vehicle_fmu.instantiate(&format!("vehicle_{tag}"), InstanceOptions::default()).map_err(|e| e.to_string())?;
    let mut controller = controller_fmu
        .instantiate(&format!("controller_{tag}"), InstanceOptions::default())
        .map_err(|e| e.to_string())?;

    // What is recorded, split by the FMU that has it.
    let names = recorded_variables();
    let (mut from_controller, mut from_vehicle) = (Vec::new(), Vec::new());
    for n in &names {
        if controller_fmu.model_description().variable(n).is_some() {
            from_controller.push(n.as_str());
        } else {
            from_vehicle.push(n.as_str());
        }
    }
    let rec_c = Group::new(&controller_fmu, &from_controller)?;
    let rec_v = Group::new(&vehicle_fmu, &from_vehicle)?;
    let sensors_out = Group::new(&vehicle_fmu, &SENSORS)?;
    let sensors_in = Group::new(&controller_fmu, &SENSORS)?;
    let set_out = Group::new(&controller_fmu, &SETPOINTS)?;
    let set_in = Group::new(&vehicle_fmu, &SETPOINTS)?;

    let seed = spec.id.seed;
    set_param(&vehicle_fmu, &mut vehicle, "seed", ParamValue::Int(seed))?;
    if let Some(s) = &spec.scenario {
        let s = s.to_str().ok_or("the scenario path is not UTF-8")?;
        set_param(&vehicle_fmu, &mut vehicle, "scenario", ParamValue::Str(s))?;
    }
    set_param(&controller_fmu, &mut controller, "seed", ParamValue::Int(seed))?;
    set_param(&controller_fmu, &mut controller, "coordination", ParamValue::Int(spec.id.coordinator.parameter()))?;
    let save = spec.q_save_file.to_str().ok_or("the Q-table path is not UTF-8")?;
    set_param(&controller_fmu, &mut controller, "q_save_file", ParamValue::Str(save))?;

    let (t0, h, n) = (0.0, spec.step, spec.iterations);
    let stop = t0 + n as f64 * h;
    for inst in [&mut controller, &mut vehicle] {
        inst.setup_experiment(None, t0, Some(stop)).map_err(|e| e.to_string())?;
        inst.enter_initialization_mode().map_err(|e| e.to_string())?;
    }
    let mut buf = Buffers::default();
    let mut sens = vec![0.0; SENSORS.len()];
    let mut sp = vec![0.0; SETPOINTS.len()];
    // Initialization: the vehicle's outputs at t0 do not depend on its inputs (start 0).
    vehicle.exit_initialization_mode().map_err(|e| e.to_string())?;
    sensors_out.read(&mut vehicle, &mut buf, &mut sens)?;
    sensors_in.write(&mut controller, &mut buf, &sens)?;
    controller.exit_initialization_mode().map_err(|e| e.to_string())?;
    let mut collisions_before = vec![0.0; from_vehicle.len()];
    rec_v.read(&mut vehicle, &mut buf, &mut collisions_before)?;
    let ci = from_vehicle.iter().position(|n| *n == "collisions").ok_or("collisions not recorded")?;

    let mut columns: Vec<Vec<f64>> = (0..names.len()).map(|_| Vec::with_capacity(n)).collect();
    let mut row_c = vec![0.0; from_controller.len()];
    let mut row_v = vec![0.0; from_vehicle.len()];
    for k in 0..n {
        let t = t0 + k as f64 * h;
        // Gauss-Seidel: the controller decides from the sensors at t, the vehicle then moves.
        controller.do_step(t, h, true).map_err(|e| e.to_string())?;
        set_out.read(&mut controller, &mut buf, &mut sp)?;
        set_in.write(&mut vehicle, &mut buf, &sp)?;
        vehicle.do_step(t, h, true).map_err(|e| e.to_string())?;
        sensors_out.read(&mut vehicle, &mut buf, &mut sens)?;
        sensors_in.write(&mut controller, &mut buf, &sens)?;
        rec_c.read(&mut controller, &mut buf, &mut row_c)?;
        rec_v.read(&mut vehicle, &mut buf, &mut row_v)?;
        for (j, v) in row_c.iter().enumerate() {
            columns[j].push(*v);
        }
        for (j, v) in row_v.iter().enumerate() {
            columns[from_controller.len() + j].push(*v);
        }
    }
    controller.terminate().map_err(|e| e.to_string())?;
    vehicle.terminate().map_err(|e| e.to_string())?;
    let mut map = BTreeMap::new();
    for (name, col) in from_controller.iter().chain(from_vehicle.iter()).zip(columns) {
        map.insert((*name).to_string(), col);
    }
    Ok(EpisodeRecord {
        id: spec.id.clone(),
        start_time: t0,
        step: h,
        collisions_before: collisions_before[ci],
        columns: map,
        q_table_file: Some(spec.q_save_file.clone()),
    })
}
