//! Shared by the tests that read CSV results: the repository root, the built-in vehicle FMU, and
//! a CSV table by column name.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `uris_vehicle.fmu` as built into `uris-study` (from the current sources), written to
/// `$CARGO_TARGET_TMPDIR/uris-fmus`.
pub fn vehicle_fmu() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("uris-fmus");
    uris_study::fmus::write(&dir).expect("write the built-in FMUs");
    dir.join("uris_vehicle.fmu")
}

/// A CSV table: header names and rows of numbers.
pub struct CsvTable {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl CsvTable {
    pub fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
            panic!(
                "{}: {e} (golden files: scripts/regen-golden)",
                path.display()
            )
        });
        let mut lines = text.lines();
        let columns = lines
            .next()
            .expect("header")
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .filter(|l| !l.is_empty())
            .map(|l| {
                l.split(',')
                    .map(|c| {
                        c.parse()
                            .unwrap_or_else(|_| panic!("{}: bad cell {c:?}", path.display()))
                    })
                    .collect()
            })
            .collect();
        Self { columns, rows }
    }

    /// The column `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The column `name`; a missing one is a test failure naming the columns there are.
    pub fn col(&self, name: &str) -> Vec<f64> {
        self.column(name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns))
    }

    /// The distinct values a column takes, in order (e.g. each new `last_bounce_time`).
    pub fn changes(&self, name: &str) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        for v in self.col(name) {
            if out.last() != Some(&v) {
                out.push(v);
            }
        }
        out
    }
}
