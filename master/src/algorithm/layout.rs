//! The recording layout: which variables each component's sample holds (every non-String
//! output, the connections' sources, the recorded variables), the CSV columns, the summary's
//! probes and the components' `seed` parameters.

use std::collections::HashMap;

use fmi2::{Causality, VarType};

use super::RunConfig;
use crate::error::{Error, Result, SystemError};
use crate::record::Probe;
use crate::section::{ComponentView, SectionAccumulator, SectionLayout};
use crate::system::Plan;
use crate::value::Value;

/// Where every value of a run is read from.
pub(super) struct Layout {
    /// Per component, the variables of its sample: (variable index, value reference, type).
    pub samples: Vec<Vec<(usize, u32, VarType)>>,
    /// Per destination component, each connection: (type, value reference, source, slot).
    pub input_sources: Vec<Vec<(VarType, u32, usize, usize)>>,
    /// The recorded columns (`component.variable`) and where each is read.
    pub column_names: Vec<String>,
    pub columns: Vec<Probe>,
    /// The study's summary sections, bound to these components.
    pub sections: Vec<(&'static SectionLayout, Box<dyn SectionAccumulator>)>,
    /// Integer (not enumeration) and Boolean outputs, summarised by name.
    pub integers: Vec<(String, Probe)>,
    pub booleans: Vec<(String, Probe)>,
    /// Components with an Integer parameter `seed`: (component, variable index, base value).
    pub seeds: Vec<(usize, usize, i32)>,
}

/// The layout of `plan` for `cfg` (`origin` names the system in messages).
pub(super) fn build(plan: &Plan, origin: &str, cfg: &RunConfig) -> Result<Layout> {
    // Sample layout: every non-String output, connection sources, recorded variables.
    let n = plan.components.len();
    let mut layout: Vec<Vec<(usize, u32, VarType)>> = vec![Vec::new(); n];
    let mut slot_of: Vec<HashMap<usize, usize>> = vec![HashMap::new(); n];
    let mut watch =
        |c: usize, vi: usize, layout: &mut Vec<Vec<(usize, u32, VarType)>>| -> Option<usize> {
            if let Some(&s) = slot_of[c].get(&vi) {
                return Some(s);
            }
            let v = &plan.components[c].fmu.model_description().variables[vi];
            if v.ty == VarType::String {
                return None;
            }
            layout[c].push((vi, v.value_reference, v.ty));
            slot_of[c].insert(vi, layout[c].len() - 1);
            Some(layout[c].len() - 1)
        };
    let mut output_columns = Vec::new();
    for (ci, c) in plan.components.iter().enumerate() {
        for (vi, v) in c.fmu.model_description().variables.iter().enumerate() {
            if v.causality == Causality::Output {
                if let Some(slot) = watch(ci, vi, &mut layout) {
                    output_columns.push((
                        format!("{}.{}", c.name, v.name),
                        Probe {
                            component: ci,
                            slot,
                        },
                    ));
                }
            }
        }
    }
    let mut input_sources: Vec<Vec<(VarType, u32, usize, usize)>> = vec![Vec::new(); n];
    for conn in &plan.connections {
        let (sc, sv) = conn.from;
        let (dc, dv) = conn.to;
        let Some(slot) = watch(sc, sv, &mut layout) else {
            return Err(Error::Config(format!(
                "connection {} -> {}: String connections are not supported",
                plan.endpoint_name(conn.from),
                plan.endpoint_name(conn.to)
            )));
        };
        let vr = plan.components[dc].fmu.model_description().variables[dv].value_reference;
        input_sources[dc].push((conn.ty, vr, sc, slot));
    }
    let (column_names, columns): (Vec<String>, Vec<Probe>) = match &cfg.variables {
        None => output_columns.iter().cloned().unzip(),
        Some(list) => {
            let mut names = Vec::new();
            let mut probes = Vec::new();
            for item in list {
                let (comp, var) = item.split_once('.').unwrap_or((item.as_str(), ""));
                let ci =
                    plan.component_index(comp)
                        .ok_or_else(|| SystemError::UnknownComponent {
                            source_name: origin.to_owned(),
                            component: comp.to_owned(),
                            context: "--variables".into(),
                        })?;
                let md = plan.components[ci].fmu.model_description();
                let vi = md
                    .variables
                    .iter()
                    .position(|v| v.name == var)
                    .ok_or_else(|| SystemError::UnknownVariable {
                        component: comp.to_owned(),
                        fmu: crate::system::file_name(plan.components[ci].fmu.path()),
                        variable: var.to_owned(),
                        context: "--variables".into(),
                    })?;
                let slot = watch(ci, vi, &mut layout).ok_or_else(|| {
                    Error::Config(format!(
                        "--variables {item}: String variables cannot be recorded"
                    ))
                })?;
                names.push(item.clone());
                probes.push(Probe {
                    component: ci,
                    slot,
                });
            }
            (names, probes)
        }
    };

    // Summary probes, found by output names.
    let output = |ci: usize, name: &str| -> Option<Probe> {
        let md = plan.components[ci].fmu.model_description();
        let vi = md
            .variables
            .iter()
            .position(|v| v.name == name && v.causality == Causality::Output)?;
        slot_of_get(&layout[ci], vi).map(|slot| Probe {
            component: ci,
            slot,
        })
    };
    let views: Vec<ComponentView<'_>> = plan
        .components
        .iter()
        .map(|c| ComponentView {
            name: &c.name,
            model: c.fmu.model_description(),
        })
        .collect();
    let sections = cfg
        .sections
        .iter()
        .map(|s| (s.layout(), s.bind(&views, &output)))
        .collect();
    let mut integers = Vec::new();
    let mut booleans = Vec::new();
    for (ci, c) in plan.components.iter().enumerate() {
        let md = c.fmu.model_description();
        let output_slot = |name: &str| -> Option<usize> {
            let vi = md
                .variables
                .iter()
                .position(|v| v.name == name && v.causality == Causality::Output)?;
            slot_of_get(&layout[ci], vi)
        };
        for v in &md.variables {
            if v.causality != Causality::Output {
                continue;
            }
            match v.ty {
                VarType::Integer if !v.is_enumeration => {
                    if let Some(s) = output_slot(&v.name) {
                        integers.push((
                            format!("{}.{}", c.name, v.name),
                            Probe {
                                component: ci,
                                slot: s,
                            },
                        ));
                    }
                }
                VarType::Boolean => {
                    if let Some(s) = output_slot(&v.name) {
                        booleans.push((
                            format!("{}.{}", c.name, v.name),
                            Probe {
                                component: ci,
                                slot: s,
                            },
                        ));
                    }
                }
                _ => {}
            }
        }
    }

    // Seeds: every Integer parameter named `seed`.
    let mut seeds = Vec::new();
    for (ci, c) in plan.components.iter().enumerate() {
        let md = c.fmu.model_description();
        if let Some(vi) = md.variables.iter().position(|v| {
            v.name == "seed" && v.ty == VarType::Integer && v.causality == Causality::Parameter
        }) {
            let base = c
                .parameters
                .iter()
                .find(|(i, _)| *i == vi)
                .and_then(|(_, v)| match v {
                    Value::Integer(s) => Some(*s),
                    _ => None,
                })
                .or_else(|| match md.variables[vi].start {
                    Some(Value::Integer(s)) => Some(s),
                    _ => None,
                })
                .unwrap_or(0);
            seeds.push((ci, vi, base));
        }
    }
    Ok(Layout {
        samples: layout,
        input_sources,
        column_names,
        columns,
        sections,
        integers,
        booleans,
        seeds,
    })
}

fn slot_of_get(layout: &[(usize, u32, VarType)], vi: usize) -> Option<usize> {
    layout.iter().position(|&(v, _, _)| v == vi)
}
