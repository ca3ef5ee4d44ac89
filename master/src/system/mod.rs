//! Systems of connected FMUs: the SSP 1.0 description ([`ssd`]), loading it from a `.ssd`, a
//! `.ssp` archive or a description compiled into the program ([`BuiltinSystem`]), and binding it to opened FMUs into a checked
//! [`Plan`] with its Gauss-Seidel order ([`gauss_seidel_order`]).

mod single_fmu;
pub mod ssd;

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2::{Causality, VarType, Variability};
use tempfile::TempDir;

use crate::error::{Error, SystemError};
pub use crate::error::{OrderError, ParamSyntaxError};
use crate::import::Fmu;
use crate::value::Value;
pub use single_fmu::single_fmu_system;
pub use ssd::{ComponentDecl, Connection, Endpoint, Experiment, SystemDescription};

/// A system description compiled into a program (e.g. the URIS study's `systems/uris.ssd`);
/// its component sources are looked up in the run's FMU directories.
#[derive(Debug, PartialEq, Eq)]
pub struct BuiltinSystem {
    /// Where the text came from, in a parse error (`built-in systems/uris.ssd`).
    pub file: &'static str,
    /// The system in messages (`the default URIS system`).
    pub origin: &'static str,
    /// The `.ssd` text.
    pub ssd: &'static str,
}

/// A system description and where its relative paths point.
pub struct LoadedSystem {
    pub description: SystemDescription,
    /// Directory that component sources are relative to (`None` for a built-in system).
    pub base_dir: Option<PathBuf>,
    /// Shown in messages: the file, or the built-in system's `origin`.
    pub origin: String,
    _unpacked: Option<TempDir>,
}

impl LoadedSystem {
    /// A system compiled into the program.
    pub fn builtin(system: &BuiltinSystem) -> Result<Self, Error> {
        let description =
            ssd::parse_ssd(system.ssd, None).map_err(|reason| SystemError::Parse {
                source_name: system.file.into(),
                reason,
            })?;
        Ok(Self {
            description,
            base_dir: None,
            origin: system.origin.into(),
            _unpacked: None,
        })
    }

    /// A `.ssd` file, a directory holding `SystemStructure.ssd`, an `.ssp` archive, or a bare
    /// `.fmu` (a one-component system, see [`single_fmu_system`]).
    pub fn load(path: &Path) -> Result<Self, Error> {
        let origin = path.display().to_string();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
        {
            return Ok(Self {
                description: single_fmu_system(path)?,
                base_dir: None,
                origin,
                _unpacked: None,
            });
        }
        let (ssd_path, unpacked) = if path.is_dir() {
            (path.join("SystemStructure.ssd"), None)
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
        {
            let dir = crate::import::archive::extract(path)?;
            (dir.path().join("SystemStructure.ssd"), Some(dir))
        } else {
            (path.to_owned(), None)
        };
        let text = std::fs::read_to_string(&ssd_path).map_err(|e| Error::io(&ssd_path, e))?;
        let base_dir = ssd_path.parent().map(Path::to_owned);
        let description =
            ssd::parse_ssd(&text, base_dir.as_deref()).map_err(|reason| SystemError::Parse {
                source_name: origin.clone(),
                reason,
            })?;
        Ok(Self {
            description,
            base_dir,
            origin,
            _unpacked: unpacked,
        })
    }

    /// Where the FMU of `comp` is: relative to the `.ssd` first, then in each of `fmu_dirs`
    /// (as written, then by file name).
    pub fn resolve_source(
        &self,
        comp: &ComponentDecl,
        fmu_dirs: &[PathBuf],
    ) -> Result<PathBuf, SystemError> {
        let src = comp
            .source
            .strip_prefix("file://")
            .or_else(|| comp.source.strip_prefix("file:"))
            .unwrap_or(&comp.source);
        let rel = Path::new(src);
        let mut tried = Vec::new();
        let mut candidates = Vec::new();
        if rel.is_absolute() {
            candidates.push(rel.to_owned());
        } else {
            if let Some(b) = &self.base_dir {
                candidates.push(b.join(rel));
            }
            for d in fmu_dirs {
                candidates.push(d.join(rel));
                if let Some(name) = rel.file_name() {
                    candidates.push(d.join(name));
                }
            }
        }
        for c in candidates {
            if c.is_file() {
                return Ok(c);
            }
            tried.push(c.display().to_string());
        }
        tried.dedup();
        Err(SystemError::MissingFmu {
            component: comp.name.clone(),
            source_name: comp.source.clone(),
            looked: if tried.is_empty() {
                "nowhere".into()
            } else {
                tried.join(", ")
            },
        })
    }
}

/// An FMU's file name for a message (the component's name says which one; the directory may
/// be a temporary one of the master's).
#[must_use]
pub fn file_name(path: &std::path::Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Whether `value` lies within the `min` and `max` the modelDescription declares for `var`
/// (the FMU would refuse it, after the run had started); the message says which bound.
fn check_bounds(var: &crate::import::ScalarVariable, value: &Value) -> Result<(), String> {
    let Some(v) = value.as_f64() else {
        return Ok(());
    };
    if let Some(min) = var.min.filter(|&m| v < m) {
        return Err(format!(
            "below the minimum {} that the FMU declares for {}",
            state_codec::Short(min),
            var.name
        ));
    }
    if let Some(max) = var.max.filter(|&m| v > m) {
        return Err(format!(
            "above the maximum {} that the FMU declares for {}",
            state_codec::Short(max),
            var.name
        ));
    }
    Ok(())
}

/// A `--param comp.var=value` given on the command line (parsed against the FMU's type).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamOverride {
    pub component: String,
    pub variable: String,
    pub value: String,
}

impl std::str::FromStr for ParamOverride {
    type Err = ParamSyntaxError;
    fn from_str(s: &str) -> Result<Self, ParamSyntaxError> {
        let bad = || ParamSyntaxError(s.to_owned());
        let (lhs, value) = s.split_once('=').ok_or_else(bad)?;
        let (component, variable) = lhs.split_once('.').ok_or_else(bad)?;
        if component.is_empty() || variable.is_empty() {
            return Err(bad());
        }
        Ok(Self {
            component: component.to_owned(),
            variable: variable.to_owned(),
            value: value.to_owned(),
        })
    }
}

/// One component of a bound system.
pub struct PlannedComponent {
    pub name: String,
    pub fmu: Arc<Fmu>,
    /// Start values to set before initialization: (variable index, value).
    pub parameters: Vec<(usize, Value)>,
}

/// A connection resolved to variable indices of the components' model descriptions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlannedConnection {
    pub from: (usize, usize),
    pub to: (usize, usize),
    pub ty: VarType,
}

/// A system bound to its FMUs and checked.
pub struct Plan {
    pub components: Vec<PlannedComponent>,
    pub connections: Vec<PlannedConnection>,
    /// Gauss-Seidel order (component indices).
    pub order: Vec<usize>,
    /// Connections whose source steps after their destination in `order` (the destination sees
    /// the source's outputs of the start of the step).
    pub delayed: Vec<usize>,
    /// An algebraic loop found from declared output dependencies, if any.
    pub algebraic_loop: Option<String>,
    pub warnings: Vec<String>,
}

impl Plan {
    #[must_use]
    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }

    /// Replaces the derived Gauss-Seidel order by `names`, which must name every component once.
    pub fn set_order(&mut self, names: &[String]) -> Result<(), OrderError> {
        let mut order = Vec::with_capacity(names.len());
        for n in names {
            let i = self
                .component_index(n)
                .ok_or_else(|| OrderError::Unknown(n.clone()))?;
            if order.contains(&i) {
                return Err(OrderError::Twice(n.clone()));
            }
            order.push(i);
        }
        if order.len() != self.components.len() {
            let missing: Vec<&str> = (0..self.components.len())
                .filter(|i| !order.contains(i))
                .map(|i| self.components[i].name.as_str())
                .collect();
            return Err(OrderError::Missing(missing.join(", ")));
        }
        self.delayed = delayed_connections(&order, &self.connections);
        self.order = order;
        Ok(())
    }

    /// `component.variable` of an endpoint, for messages.
    #[must_use]
    pub fn endpoint_name(&self, (c, v): (usize, usize)) -> String {
        let comp = &self.components[c];
        format!(
            "{}.{}",
            comp.name,
            comp.fmu.model_description().variables[v].name
        )
    }
}

/// Binds `desc` to `fmus` (one per component, same order) and applies `overrides`.
pub fn bind(
    desc: &SystemDescription,
    origin: &str,
    fmus: Vec<Arc<Fmu>>,
    overrides: &[ParamOverride],
) -> Result<Plan, SystemError> {
    let index: HashMap<&str, usize> = desc
        .components
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();
    let var_maps: Vec<HashMap<&str, usize>> = fmus
        .iter()
        .map(|f| f.model_description().index_by_name())
        .collect();
    let fmu_name = |i: usize| file_name(fmus[i].path());
    let lookup = |c: usize, var: &str, context: &str| -> Result<usize, SystemError> {
        var_maps[c]
            .get(var)
            .copied()
            .ok_or_else(|| SystemError::UnknownVariable {
                component: desc.components[c].name.clone(),
                fmu: fmu_name(c),
                variable: var.to_owned(),
                context: context.to_owned(),
            })
    };
    let comp_index = |name: &str, context: &str| -> Result<usize, SystemError> {
        index
            .get(name)
            .copied()
            .ok_or_else(|| SystemError::UnknownComponent {
                source_name: origin.to_owned(),
                component: name.to_owned(),
                context: context.to_owned(),
            })
    };
    let mut warnings = Vec::new();

    // Declared connectors must exist with the declared type.
    for (ci, comp) in desc.components.iter().enumerate() {
        for con in &comp.connectors {
            let vi = lookup(ci, &con.name, "declared as a connector")?;
            let var = &fmus[ci].model_description().variables[vi];
            if let Some(ty) = con.ty {
                if ty != var.ty {
                    return Err(SystemError::TypeMismatch {
                        context: format!("connector {}.{}", comp.name, con.name),
                        what: format!(
                            "declared {} but the FMU variable is {}",
                            ty.name(),
                            var.ty.name()
                        ),
                    });
                }
            }
        }
    }

    // Connections: output -> input, same type, one source per input.
    let mut connections = Vec::new();
    let mut fed: HashMap<(usize, usize), String> = HashMap::new();
    for c in &desc.connections {
        let context = format!("connection {} -> {}", c.from, c.to);
        let sc = comp_index(&c.from.component, &context)?;
        let dc = comp_index(&c.to.component, &context)?;
        let sv = lookup(sc, &c.from.variable, &context)?;
        let dv = lookup(dc, &c.to.variable, &context)?;
        let s = &fmus[sc].model_description().variables[sv];
        let d = &fmus[dc].model_description().variables[dv];
        if s.causality != Causality::Output {
            return Err(SystemError::BadConnection {
                context,
                what: format!("{} is not an output (causality {:?})", c.from, s.causality),
            });
        }
        if d.causality != Causality::Input {
            return Err(SystemError::BadConnection {
                context,
                what: format!("{} is not an input (causality {:?})", c.to, d.causality),
            });
        }
        if s.ty != d.ty {
            return Err(SystemError::TypeMismatch {
                context,
                what: format!(
                    "{} is {} but {} is {}",
                    c.from,
                    s.ty.name(),
                    c.to,
                    d.ty.name()
                ),
            });
        }
        if let Some(prev) = fed.insert((dc, dv), c.from.to_string()) {
            return Err(SystemError::BadConnection {
                context,
                what: format!("{} is already connected to {prev}", c.to),
            });
        }
        connections.push(PlannedConnection {
            from: (sc, sv),
            to: (dc, dv),
            ty: s.ty,
        });
    }

    // Parameters: ssd values, then command-line overrides.
    let mut params: Vec<Vec<(usize, Value)>> = vec![Vec::new(); desc.components.len()];
    let check_settable =
        |c: usize, vi: usize, value: &Value, context: &str| -> Result<(), SystemError> {
            let var = &fmus[c].model_description().variables[vi];
            if var.ty != value.ty() {
                return Err(SystemError::TypeMismatch {
                    context: context.to_owned(),
                    what: format!(
                        "value {value} is {} but the FMU variable is {}",
                        value.ty().name(),
                        var.ty.name()
                    ),
                });
            }
            let settable = matches!(var.causality, Causality::Parameter | Causality::Input)
                && var.variability != Variability::Constant;
            if !settable {
                return Err(SystemError::BadConnection {
                    context: context.to_owned(),
                    what: format!(
                        "{} has causality {:?}, variability {:?}: it cannot be set",
                        var.name, var.causality, var.variability
                    ),
                });
            }
            Ok(())
        };
    for (ci, comp) in desc.components.iter().enumerate() {
        for (name, value) in &comp.parameters {
            let context = format!("parameter {}.{name}", comp.name);
            let vi = lookup(ci, name, &context)?;
            check_settable(ci, vi, value, &context)?;
            set_param(&mut params[ci], vi, value.clone());
        }
    }
    for o in overrides {
        let context = format!("--param {}.{}", o.component, o.variable);
        let ci = comp_index(&o.component, &context)?;
        let vi = lookup(ci, &o.variable, &context)?;
        let ty = fmus[ci].model_description().variables[vi].ty;
        let value = Value::parse(ty, &o.value).map_err(|e| SystemError::TypeMismatch {
            context: context.clone(),
            what: e.to_string(),
        })?;
        check_settable(ci, vi, &value, &context)?;
        check_bounds(&fmus[ci].model_description().variables[vi], &value).map_err(|what| {
            SystemError::BadConnection {
                context: format!("{context}={}", o.value.trim()),
                what,
            }
        })?;
        set_param(&mut params[ci], vi, value);
    }

    // Unconnected inputs keep their start values: a warning.
    for (ci, f) in fmus.iter().enumerate() {
        for (vi, v) in f.model_description().variables.iter().enumerate() {
            if v.causality == Causality::Input && !fed.contains_key(&(ci, vi)) {
                let start = v.start.as_ref().map_or_else(
                    || "no start value".to_owned(),
                    |s| format!("start value {s}"),
                );
                warnings.push(format!(
                    "input {}.{} is not connected ({start})",
                    desc.components[ci].name, v.name
                ));
            }
        }
    }

    let edges: Vec<(usize, usize)> = connections.iter().map(|c| (c.from.0, c.to.0)).collect();
    let order = gauss_seidel_order(desc.components.len(), &edges);
    let delayed = delayed_connections(&order, &connections);

    let components: Vec<PlannedComponent> = desc
        .components
        .iter()
        .zip(fmus)
        .zip(params)
        .map(|((d, fmu), parameters)| PlannedComponent {
            name: d.name.clone(),
            fmu,
            parameters,
        })
        .collect();
    let algebraic_loop = find_algebraic_loop(&components, &connections);
    Ok(Plan {
        components,
        connections,
        order,
        delayed,
        algebraic_loop,
        warnings,
    })
}

/// Indices of the connections whose source does not step before its destination in `order`.
fn delayed_connections(order: &[usize], connections: &[PlannedConnection]) -> Vec<usize> {
    let mut pos = vec![0; order.len()];
    for (p, &c) in order.iter().enumerate() {
        pos[c] = p;
    }
    connections
        .iter()
        .enumerate()
        .filter(|(_, c)| pos[c.from.0] >= pos[c.to.0])
        .map(|(i, _)| i)
        .collect()
}

fn set_param(list: &mut Vec<(usize, Value)>, vi: usize, value: Value) {
    if let Some(slot) = list.iter_mut().find(|(i, _)| *i == vi) {
        slot.1 = value;
    } else {
        list.push((vi, value));
    }
}

/// The Gauss-Seidel stepping order of `n` components (indices in declared order) given the
/// data-flow edges `(source, destination)` of the connections.
///
/// Rule: a component steps after every component it takes inputs from, so that it sees their
/// outputs at the end of the step. Where the connections form a cycle (strongly connected
/// components of the graph), that is impossible for every edge: inside a cycle the component
/// declared first in the system steps first and its inputs from the rest of the cycle are
/// delayed (they carry the outputs at the start of the step); the rest of the cycle is ordered by
/// the same rule, recursively. Unrelated components keep their declared order.
///
/// For URIS (controller declared first; controller ⇄ vehicle) this gives controller, vehicle:
/// the vehicle flies each step on the set-points the controller computed from the sensors at
/// the start of that step.
#[must_use]
pub fn gauss_seidel_order(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let edges: BTreeSet<(usize, usize)> = edges
        .iter()
        .copied()
        .filter(|(a, b)| a != b && *a < n && *b < n)
        .collect();
    let mut out = Vec::with_capacity(n);
    order_subset(&(0..n).collect::<Vec<_>>(), &edges, &mut out);
    out
}

fn order_subset(nodes: &[usize], edges: &BTreeSet<(usize, usize)>, out: &mut Vec<usize>) {
    let inside: BTreeSet<usize> = nodes.iter().copied().collect();
    let sub: Vec<(usize, usize)> = edges
        .iter()
        .copied()
        .filter(|(a, b)| inside.contains(a) && inside.contains(b))
        .collect();
    let sccs = strongly_connected(nodes, &sub);
    // Condensation in topological order, ties by the smallest declared index.
    let mut scc_of: HashMap<usize, usize> = HashMap::new();
    for (i, s) in sccs.iter().enumerate() {
        for &v in s {
            scc_of.insert(v, i);
        }
    }
    let mut indeg = vec![0usize; sccs.len()];
    let mut succ: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); sccs.len()];
    for &(a, b) in &sub {
        let (sa, sb) = (scc_of[&a], scc_of[&b]);
        if sa != sb && succ[sa].insert(sb) {
            indeg[sb] += 1;
        }
    }
    let key = |s: usize| sccs[s].iter().min().copied().unwrap_or(usize::MAX);
    let mut ready: BTreeSet<(usize, usize)> = (0..sccs.len())
        .filter(|&s| indeg[s] == 0)
        .map(|s| (key(s), s))
        .collect();
    while let Some(&(k, s)) = ready.iter().next() {
        ready.remove(&(k, s));
        let members = &sccs[s];
        if members.len() == 1 {
            out.push(members[0]);
        } else {
            let first = *members.iter().min().unwrap_or(&members[0]);
            out.push(first);
            let rest: Vec<usize> = {
                let mut r: Vec<usize> = members.iter().copied().filter(|&v| v != first).collect();
                r.sort_unstable();
                r
            };
            order_subset(&rest, edges, out);
        }
        for &t in &succ[s] {
            indeg[t] -= 1;
            if indeg[t] == 0 {
                ready.insert((key(t), t));
            }
        }
    }
}

/// Tarjan's algorithm (iterative), returning the strongly connected components.
fn strongly_connected(nodes: &[usize], edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut adj: HashMap<usize, Vec<usize>> = HashMap::new();
    for &(a, b) in edges {
        adj.entry(a).or_default().push(b);
    }
    let mut index = 0usize;
    let mut idx: HashMap<usize, usize> = HashMap::new();
    let mut low: HashMap<usize, usize> = HashMap::new();
    let mut on_stack: BTreeSet<usize> = BTreeSet::new();
    let mut stack = Vec::new();
    let mut out = Vec::new();
    for &root in nodes {
        if idx.contains_key(&root) {
            continue;
        }
        let mut work: Vec<(usize, usize)> = vec![(root, 0)];
        while let Some((v, i)) = work.pop() {
            if i == 0 {
                idx.insert(v, index);
                low.insert(v, index);
                index += 1;
                stack.push(v);
                on_stack.insert(v);
            }
            let succ = adj.get(&v).map(Vec::as_slice).unwrap_or(&[]);
            if let Some(&w) = succ.get(i) {
                work.push((v, i + 1));
                if !idx.contains_key(&w) {
                    work.push((w, 0));
                } else if on_stack.contains(&w) {
                    let l = low[&v].min(idx[&w]);
                    low.insert(v, l);
                }
                continue;
            }
            if low[&v] == idx[&v] {
                let mut comp = Vec::new();
                while let Some(w) = stack.pop() {
                    on_stack.remove(&w);
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                out.push(comp);
            }
            if let Some(&(parent, _)) = work.last() {
                let l = low[&parent].min(low[&v]);
                low.insert(parent, l);
            }
        }
    }
    out
}

/// A cycle of connections and declared direct feedthrough (`<ModelStructure><Outputs>
/// dependencies` naming an input), which no fixed-step order can evaluate without iteration.
fn find_algebraic_loop(
    components: &[PlannedComponent],
    connections: &[PlannedConnection],
) -> Option<String> {
    // Nodes are (component, variable); edges: connection output -> input, and input -> output
    // where the output declares a dependency on that input.
    let mut adj: HashMap<(usize, usize), Vec<(usize, usize)>> = HashMap::new();
    for c in connections {
        adj.entry(c.from).or_default().push(c.to);
    }
    for (ci, comp) in components.iter().enumerate() {
        let md = comp.fmu.model_description();
        for o in &md.outputs {
            for &d in o.dependencies.iter().flatten() {
                if md
                    .variables
                    .get(d)
                    .is_some_and(|v| v.causality == Causality::Input)
                {
                    adj.entry((ci, d)).or_default().push((ci, o.variable));
                }
            }
        }
    }
    // Depth-first search with colours; a back edge closes a cycle.
    let mut colour: HashMap<(usize, usize), u8> = HashMap::new();
    let mut keys: Vec<(usize, usize)> = adj.keys().copied().collect();
    keys.sort_unstable();
    for start in keys {
        if colour.contains_key(&start) {
            continue;
        }
        let mut path: Vec<((usize, usize), usize)> = vec![(start, 0)];
        colour.insert(start, 1);
        while let Some(&(v, i)) = path.last() {
            let succ = adj.get(&v).map(Vec::as_slice).unwrap_or(&[]);
            if let Some(&w) = succ.get(i) {
                if let Some(top) = path.last_mut() {
                    top.1 += 1;
                }
                match colour.get(&w) {
                    None => {
                        colour.insert(w, 1);
                        path.push((w, 0));
                    }
                    Some(1) => {
                        let from = path.iter().position(|(n, _)| *n == w).unwrap_or(0);
                        let mut names: Vec<String> = path[from..]
                            .iter()
                            .map(|((c, v), _)| {
                                format!(
                                    "{}.{}",
                                    components[*c].name,
                                    components[*c].fmu.model_description().variables[*v].name
                                )
                            })
                            .collect();
                        names.push(names[0].clone());
                        return Some(names.join(" -> "));
                    }
                    _ => {}
                }
            } else {
                colour.insert(v, 2);
                path.pop();
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(n: usize, edges: &[(usize, usize)], want: &[usize]) {
        assert_eq!(gauss_seidel_order(n, edges), want, "edges {edges:?}");
    }

    #[test]
    fn order_follows_data_flow_and_breaks_cycles_by_declared_order() {
        // no connections: declared order
        check(3, &[], &[0, 1, 2]);
        // a chain declared backwards: sources first
        check(3, &[(2, 1), (1, 0)], &[2, 1, 0]);
        // URIS: 0 = controller, 1 = vehicle, connected both ways: declared first goes first
        check(2, &[(1, 0), (0, 1), (1, 0)], &[0, 1]);
        check(2, &[(0, 1), (1, 0)], &[0, 1]);
        // a cycle fed by a source declared later: the source still goes first
        check(3, &[(2, 0), (0, 1), (1, 0)], &[2, 0, 1]);
        // a 3-cycle 0 -> 2 -> 1 -> 0: 0 first, then the rest by data flow (2 then 1)
        check(3, &[(0, 2), (2, 1), (1, 0)], &[0, 2, 1]);
        // a consumer of the cycle goes after it
        check(3, &[(1, 0), (0, 1), (0, 2)], &[0, 1, 2]);
        check(4, &[(3, 1), (1, 3), (0, 2)], &[0, 1, 3, 2]);
        // self-loops are ignored
        check(2, &[(1, 1), (1, 0)], &[1, 0]);
    }

    #[test]
    fn params_parse_from_the_command_line() {
        let p: ParamOverride = "vehicle.sonar_noise_sd=0.1".parse().unwrap();
        assert_eq!(
            (p.component.as_str(), p.variable.as_str(), p.value.as_str()),
            ("vehicle", "sonar_noise_sd", "0.1")
        );
        let p: ParamOverride = "c.file=a=b".parse().unwrap();
        assert_eq!(p.value, "a=b");
        assert!("novalue".parse::<ParamOverride>().is_err());
        assert!("x=1".parse::<ParamOverride>().is_err());
        assert!(".x=1".parse::<ParamOverride>().is_err());
    }
}
