//! Input files (`uris run --input profile.csv`).
//!
//! An input file is a CSV table: a header `time,<name>,<name>,...` and one row per change. Each
//! `<name>` is an input variable: `component.variable`, or just `variable` when the system has
//! one component (as a bare `.fmu` has). The signals are piecewise constant (zero-order hold):
//! the value applied at a communication point `t` is the one of the **last row with time ≤ t**,
//! so a row whose time repeats the previous one is a step at that instant. Before the first row
//! an input keeps its start value. Times count as equal within `1e-9·max(1, |t|)`, so that
//! `t0 + n·h` lands on a row time written in decimal.
//!
//! Real, Integer and Boolean inputs can be fed (Integer cells must be integral, Boolean cells are
//! `0`/`1` or `false`/`true`). An input that the system also connects is an error: it would have
//! two sources.

use std::collections::HashMap;
use std::path::Path;

use fmi2::{Causality, VarType};

use crate::error::{Error, Result};
use crate::import::{FmiError, Instance};
use crate::system::Plan;

/// Relative tolerance under which a communication point counts as reaching a row's time.
const TIME_EPS: f64 = 1e-9;

/// A parsed input file: column names and rows of numbers (Booleans as 0/1).
#[derive(Clone, Debug, PartialEq)]
pub struct InputTable {
    /// Shown in messages (the file name).
    pub origin: String,
    /// The signal columns (without `time`).
    pub columns: Vec<String>,
    times: Vec<f64>,
    /// One row per time, `columns.len()` values each.
    rows: Vec<Vec<f64>>,
}

impl InputTable {
    /// Reads and parses the CSV file at `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string()).map_err(Error::Config)
    }

    /// Parses CSV text; `origin` names it in error messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self, String> {
        let text = text.trim_start_matches('\u{feff}');
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let mut records = reader.records().filter(|r| {
            r.as_ref().map_or(true, |r| {
                !(r.len() == 1 && r.get(0).is_some_and(str::is_empty))
            })
        });
        let bad = |e: csv::Error| format!("{origin}: {e}");
        let header = records
            .next()
            .ok_or_else(|| format!("{origin}: empty input file (expected a header time,...)"))?
            .map_err(bad)?;
        let names: Vec<String> = header.iter().map(str::to_owned).collect();
        if names.first().map(String::as_str) != Some("time") {
            return Err(format!(
                "{origin}: the first column must be `time`, found {:?}",
                names.first().map_or("", String::as_str)
            ));
        }
        let columns = names[1..].to_vec();
        if columns.is_empty() {
            return Err(format!("{origin}: no input columns besides time"));
        }
        for (i, c) in columns.iter().enumerate() {
            if c.is_empty() {
                return Err(format!("{origin}: column {} has no name", i + 2));
            }
            if columns[..i].contains(c) {
                return Err(format!("{origin}: column {c:?} appears twice"));
            }
        }
        let mut times = Vec::new();
        let mut rows = Vec::new();
        for record in records {
            let record = record.map_err(bad)?;
            let line_no = record.position().map_or(0, csv::Position::line);
            let cells: Vec<&str> = record.iter().collect();
            if cells.len() != names.len() {
                return Err(format!(
                    "{origin}:{line_no}: {} cells, the header has {}",
                    cells.len(),
                    names.len()
                ));
            }
            let mut values = Vec::with_capacity(cells.len());
            for (cell, name) in cells.iter().zip(&names) {
                let v = match cell.to_ascii_lowercase().as_str() {
                    "true" => 1.0,
                    "false" => 0.0,
                    s => s.parse::<f64>().map_err(|_| {
                        format!("{origin}:{line_no}: {name}: {cell:?} is not a number")
                    })?,
                };
                if !v.is_finite() {
                    return Err(format!("{origin}:{line_no}: {name}: {cell} is not finite"));
                }
                values.push(v);
            }
            let t = values.remove(0);
            if let Some(&prev) = times.last() {
                if t < prev {
                    return Err(format!(
                        "{origin}:{line_no}: time {t} is before the previous row's {prev}"
                    ));
                }
            }
            times.push(t);
            rows.push(values);
        }
        if rows.is_empty() {
            return Err(format!("{origin}: no data rows"));
        }
        Ok(Self {
            origin: origin.to_owned(),
            columns,
            times,
            rows,
        })
    }

    /// Number of data rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The row in force at `t`: the last one with time ≤ t (within the tolerance); `None`
    /// before the first row.
    #[must_use]
    pub fn row_at(&self, t: f64) -> Option<&[f64]> {
        let eps = TIME_EPS * t.abs().max(1.0);
        let n = self.times.partition_point(|&ti| ti <= t + eps);
        n.checked_sub(1).map(|i| self.rows[i].as_slice())
    }

    /// Binds the columns to the input variables of `plan`'s components.
    pub fn bind(self, plan: &Plan) -> Result<BoundInputs> {
        let bad = |m: String| Error::Config(format!("{}: {m}", self.origin));
        let mut per_component: Vec<ComponentInputs> = (0..plan.components.len())
            .map(|_| ComponentInputs::default())
            .collect();
        let connected: HashMap<(usize, usize), String> = plan
            .connections
            .iter()
            .map(|c| (c.to, plan.endpoint_name(c.from)))
            .collect();
        for (col, name) in self.columns.iter().enumerate() {
            let (ci, var) = resolve(plan, name).ok_or_else(|| {
                bad(format!(
                    "column {name:?} names no component.variable of the system ({})",
                    component_names(plan)
                ))
            })?;
            let md = plan.components[ci].fmu.model_description();
            let vi = md
                .variables
                .iter()
                .position(|v| v.name == var)
                .ok_or_else(|| {
                    bad(format!(
                        "column {name:?}: {} has no variable {var:?}",
                        plan.components[ci].name
                    ))
                })?;
            let v = &md.variables[vi];
            if v.causality != Causality::Input {
                return Err(bad(format!(
                    "column {name:?}: {var} is not an input (causality {:?})",
                    v.causality
                )));
            }
            if let Some(src) = connected.get(&(ci, vi)) {
                return Err(bad(format!(
                    "column {name:?}: the input is already connected to {src}"
                )));
            }
            for (r, row) in self.rows.iter().enumerate() {
                let x = row[col];
                let ok = match v.ty {
                    VarType::Real => true,
                    VarType::Integer => {
                        x == x.trunc() && x >= f64::from(i32::MIN) && x <= f64::from(i32::MAX)
                    }
                    VarType::Boolean => x == 0.0 || x == 1.0,
                    VarType::String => false,
                };
                if !ok {
                    return Err(bad(format!(
                        "column {name:?}, data row {}: {x} is not a valid {:?} value",
                        r + 1,
                        v.ty
                    )));
                }
            }
            let target = &mut per_component[ci];
            let vr = v.value_reference;
            match v.ty {
                VarType::Real => target.real.push((vr, col)),
                VarType::Integer => target.int.push((vr, col)),
                VarType::Boolean => target.bools.push((vr, col)),
                VarType::String => unreachable!("rejected above"),
            }
            target
                .names
                .push(format!("{}.{}", plan.components[ci].name, var));
        }
        Ok(BoundInputs {
            table: self,
            per_component,
        })
    }
}

/// `component.variable`, or a bare variable name when the system has one component.
fn resolve<'a>(plan: &Plan, name: &'a str) -> Option<(usize, &'a str)> {
    if let Some((comp, var)) = name.split_once('.') {
        if let Some(ci) = plan.component_index(comp) {
            return Some((ci, var));
        }
    }
    (plan.components.len() == 1).then_some((0, name))
}

fn component_names(plan: &Plan) -> String {
    let names: Vec<&str> = plan.components.iter().map(|c| c.name.as_str()).collect();
    format!("components: {}", names.join(", "))
}

/// The inputs one component takes from the file: (value reference, column).
#[derive(Clone, Debug, Default)]
struct ComponentInputs {
    real: Vec<(u32, usize)>,
    int: Vec<(u32, usize)>,
    bools: Vec<(u32, usize)>,
    /// `component.variable` of each fed input.
    names: Vec<String>,
}

/// An input table bound to a plan: which column feeds which component's value reference.
#[derive(Clone, Debug)]
pub struct BoundInputs {
    table: InputTable,
    per_component: Vec<ComponentInputs>,
}

impl BoundInputs {
    /// `component.variable` of every input the file feeds.
    pub fn fed_inputs(&self) -> impl Iterator<Item = &str> {
        self.per_component
            .iter()
            .flat_map(|c| c.names.iter().map(String::as_str))
    }

    /// Sets component `ci`'s file inputs to their values at `t` (nothing before the first row).
    pub fn apply(&self, ci: usize, t: f64, inst: &mut Instance) -> Result<(), FmiError> {
        let Some(c) = self.per_component.get(ci) else {
            return Ok(());
        };
        let Some(row) = self.table.row_at(t) else {
            return Ok(());
        };
        if !c.real.is_empty() {
            let (vrs, vals): (Vec<u32>, Vec<f64>) =
                c.real.iter().map(|&(vr, col)| (vr, row[col])).unzip();
            inst.set_real(&vrs, &vals)?;
        }
        if !c.int.is_empty() {
            // integral and in range: checked by `bind`
            let (vrs, vals): (Vec<u32>, Vec<i32>) =
                c.int.iter().map(|&(vr, col)| (vr, row[col] as i32)).unzip();
            inst.set_integer(&vrs, &vals)?;
        }
        if !c.bools.is_empty() {
            let (vrs, vals): (Vec<u32>, Vec<bool>) = c
                .bools
                .iter()
                .map(|&(vr, col)| (vr, row[col] != 0.0))
                .unzip();
            inst.set_boolean(&vrs, &vals)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::InputTable;

    #[test]
    fn structured_names_with_commas_round_trip_through_the_csv_writer() {
        let names = vec!["a[1,2]".to_string(), "plain".to_string()];
        let mut w = crate::record::CsvWriter::new(Vec::new(), &names).unwrap();
        w.row(0.0, &[1.5, -2.0]).unwrap();
        w.row(1.0, &[0.1, 3.0]).unwrap();
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert_eq!(text, "time,\"a[1,2]\",plain\n0,1.5,-2\n1,0.1,3\n");
        let t = InputTable::parse(&text, "w.csv").unwrap();
        assert_eq!(t.columns, names);
        assert_eq!(t.rows, [vec![1.5, -2.0], vec![0.1, 3.0]]);
    }

    fn table(text: &str) -> InputTable {
        InputTable::parse(text, "t.csv").unwrap()
    }

    #[test]
    fn zero_order_hold_takes_the_last_row_at_or_before_t() {
        let t = table("time,a,b\n0,1,10\n5,2,20\n5,3,30\n10,4,40\n");
        let check = |at: f64, want: Option<[f64; 2]>| {
            assert_eq!(t.row_at(at).map(|r| [r[0], r[1]]), want, "t = {at}");
        };
        check(-1.0, None);
        check(0.0, Some([1.0, 10.0]));
        check(4.999, Some([1.0, 10.0]));
        // a repeated time is a step: the later row wins at the instant itself
        check(5.0, Some([3.0, 30.0]));
        // t0 + n·h that lands a rounding error short of the row time still takes it
        check(0.1 * 50.0 - 1e-14, Some([3.0, 30.0]));
        check(9.0, Some([3.0, 30.0]));
        check(1e6, Some([4.0, 40.0]));
    }

    #[test]
    fn bad_files_are_errors_naming_the_line() {
        let err = |text: &str| InputTable::parse(text, "p.csv").unwrap_err();
        assert!(err("").contains("empty"));
        assert!(err("t,a\n0,1\n").contains("first column must be `time`"));
        assert!(err("time\n0\n").contains("no input columns"));
        assert!(err("time,a,a\n0,1,2\n").contains("appears twice"));
        assert!(err("time,a\n").contains("no data rows"));
        assert!(err("time,a\n0,1\n1\n").starts_with("p.csv:3:"));
        assert!(err("time,a\n0,x\n").contains("\"x\" is not a number"));
        assert!(err("time,a\n0,nan\n").contains("not finite"));
        assert!(err("time,a\n2,1\n1,1\n").contains("before the previous row"));
    }

    #[test]
    fn comments_blank_lines_and_booleans() {
        let t = table("# profile\ntime, a ,b\n\n0,true,1.5\n1,false,-2\n");
        assert_eq!(t.columns, ["a", "b"]);
        assert_eq!(t.len(), 2);
        assert_eq!(t.row_at(0.5), Some(&[1.0, 1.5][..]));
        assert_eq!(t.row_at(1.0), Some(&[0.0, -2.0][..]));
    }
}
