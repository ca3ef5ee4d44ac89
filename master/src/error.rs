//! Typed errors of the library; the CLI turns each into one line on stderr.

use std::path::PathBuf;

use state_codec::Short;

use crate::import::FmiError;
pub use crate::import::{ImportError, InterfaceError};
pub use crate::integrator::SolverError;
pub use crate::value::ValueError;

/// Errors in a system description or in how it fits the FMUs it names.
#[derive(Debug, thiserror::Error)]
pub enum SystemError {
    #[error("{source_name}: {reason}")]
    Parse { source_name: String, reason: String },
    #[error("{source_name}: unknown component {component:?} in {context}")]
    UnknownComponent {
        source_name: String,
        component: String,
        context: String,
    },
    #[error("component {component:?} ({fmu}): no variable named {variable:?} ({context})")]
    UnknownVariable {
        component: String,
        fmu: String,
        variable: String,
        context: String,
    },
    #[error("{context}: type mismatch, {what}")]
    TypeMismatch { context: String, what: String },
    #[error("{context}: {what}")]
    BadConnection { context: String, what: String },
    #[error("algebraic loop (outputs that depend directly on inputs form a cycle): {cycle}")]
    AlgebraicLoop { cycle: String },
    #[error("component {component:?}: cannot find {source_name:?} (looked in {looked})")]
    MissingFmu {
        component: String,
        source_name: String,
        looked: String,
    },
}

/// Why times do not make a [`Schedule`](crate::algorithm::Schedule).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    #[error("start time {}, step {} and stop time {} must be finite", Short(*.t0), Short(*.h), Short(*.stop))]
    NotFinite { t0: f64, h: f64, stop: f64 },
    #[error("step size {} must be positive", Short(*.0))]
    Step(f64),
    #[error("stop time {} must be after the start time {}", Short(*.stop), Short(*.t0))]
    StopBeforeStart { t0: f64, stop: f64 },
    /// More than 10^15 steps (the count, not rounded).
    #[error("{} steps are too many", Short(*.0))]
    TooMany(f64),
}

/// An `--interface` value that is not `cs`, `me`, `COMPONENT=cs` or `COMPONENT=me`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum InterfaceArgError {
    #[error("--interface {0:?}: expected cs, me, COMPONENT=cs or COMPONENT=me")]
    Expected(String),
    #[error("--interface {0:?}: no component name before =")]
    NoComponent(String),
}

/// A `--param` that is not `component.variable=value`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--param {0:?}: expected component.variable=value")]
pub struct ParamSyntaxError(pub String);

/// Why names are not a Gauss-Seidel order of a [`Plan`](crate::system::Plan) (`--order`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OrderError {
    #[error("--order: unknown component {0:?}")]
    Unknown(String),
    #[error("--order: {0:?} is named twice")]
    Twice(String),
    /// The components not named, comma-separated.
    #[error("--order must name every component; missing {0}")]
    Missing(String),
}

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    System(#[from] SystemError),
    #[error(transparent)]
    Fmi(#[from] FmiError),
    #[error("{0}")]
    Config(String),
    /// Times that do not make a schedule of communication points.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
    /// A Model Exchange solver setting out of its range.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// An `--interface` value that is none.
    #[error(transparent)]
    InterfaceArg(#[from] InterfaceArgError),
    /// A component's FMU without the interface asked for.
    #[error(transparent)]
    Interface(#[from] InterfaceError),
    /// An `--order` that is not an order of the system's components.
    #[error(transparent)]
    Order(#[from] OrderError),
    /// A `--param` that is not `component.variable=value`.
    #[error(transparent)]
    ParamSyntax(#[from] ParamSyntaxError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Other(String),
    /// An episode stopped because another one failed (the runner reports only the failure).
    #[error("cancelled because another episode failed")]
    Cancelled,
    /// The run was interrupted (Ctrl-C, SIGTERM); what was done is written (the text says what).
    #[error("interrupted: {0}")]
    Interrupted(String),
}

impl Error {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Words (paths, names, numbers) longer than this are cut in a one-line message.
pub const MAX_WORD: usize = 160;

/// `line` with every word longer than [`MAX_WORD`] characters cut to its head and tail joined by
/// "…" (a 5,000-character path stays readable, and the line one line).
#[must_use]
pub fn cut_long_words(line: &str) -> String {
    let mut out = String::with_capacity(line.len().min(4096));
    for (i, word) in line.split(' ').enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let n = word.chars().count();
        if n > MAX_WORD {
            let head: String = word.chars().take(MAX_WORD / 2).collect();
            let tail: String = word.chars().skip(n - MAX_WORD / 2 + 10).collect();
            out.push_str(&head);
            out.push_str(&format!(
                "…({} characters)…",
                n - head.chars().count() - tail.chars().count()
            ));
            out.push_str(&tail);
        } else {
            out.push_str(word);
        }
    }
    out
}

#[cfg(test)]
mod cut_tests {
    use super::cut_long_words;

    #[test]
    fn long_words_are_cut_short_ones_kept() {
        assert_eq!(cut_long_words("a short line"), "a short line");
        let path = format!("/{}/x.fmu", "d".repeat(5000));
        let line = cut_long_words(&format!("{path}: No such file or directory"));
        assert!(line.len() < 300, "{line}");
        assert!(line.starts_with("/ddd") && line.ends_with("d/x.fmu: No such file or directory"));
        assert!(line.contains("characters)"), "{line}");
    }
}
