//! What a run says without failing: [`Diagnostic`]s, handed to the run's [`DiagnosticSink`]
//! ([`super::RunConfig::diagnostics`]) as they happen. The library prints nothing; the `uris`
//! binary's sink prints each as one line on stderr, `"{severity}: {diagnostic}"`.

use std::fmt;
use std::sync::Arc;

/// How a [`Diagnostic`] is labelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// Something the user may want to change.
    Warning,
    /// A default the run chose.
    Note,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Warning => "warning",
            Self::Note => "note",
        })
    }
}

/// One thing a run reports without failing. Its `Display` is the message without the
/// severity.
#[derive(Clone, Debug, PartialEq)]
pub enum Diagnostic {
    /// A finding of binding the system to its FMUs (an input nothing feeds, …), also listed
    /// under `warnings` in `summary.json`.
    System(String),
    /// A stop time or step the run chose where nothing gave one (a [`Severity::Note`]), also
    /// listed under `warnings` in `summary.json`.
    Default(String),
    /// An FMU can be instantiated only once per process, so the episodes run one after another.
    OncePerProcess,
    /// With `--isolate`, a component running as Model Exchange is not isolated.
    NotIsolated { component: String },
    /// A component that cannot handle variable communication step sizes gets a shorter last step.
    ShorterLastStep { component: String, last_step: f64 },
    /// A recorded Real (`component.variable`) is not finite after the step from `time`;
    /// reported once per variable and episode.
    NonFinite {
        variable: String,
        value: f64,
        time: f64,
    },
    /// Files an earlier run wrote into the output directory that this run does not rewrite
    /// (episodes beyond its own, FMI call logs it does not make) were removed (a
    /// [`Severity::Note`]).
    RemovedEarlier { dir: String, files: Vec<String> },
}

impl Diagnostic {
    #[must_use]
    pub fn severity(&self) -> Severity {
        match self {
            Self::Default(_) | Self::RemovedEarlier { .. } => Severity::Note,
            _ => Severity::Warning,
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::System(m) | Self::Default(m) => f.write_str(m),
            Self::RemovedEarlier { dir, files } => {
                let shown: Vec<&str> = files.iter().take(3).map(String::as_str).collect();
                write!(
                    f,
                    "removed {} file{} of an earlier run in {dir} that this run does not rewrite ({}{})",
                    files.len(),
                    if files.len() == 1 { "" } else { "s" },
                    shown.join(", "),
                    if files.len() > 3 { ", ..." } else { "" }
                )
            }
            Self::OncePerProcess => f.write_str(
                "an FMU can be instantiated only once per process: episodes run one after another",
            ),
            Self::NotIsolated { component } => write!(
                f,
                "{component} runs as Model Exchange, which --isolate does not isolate (its \
                 instances run in the master's process)"
            ),
            Self::ShorterLastStep {
                component,
                last_step,
            } => write!(
                f,
                "{component} cannot handle variable communication step sizes, but the last step \
                 is shorter ({last_step})"
            ),
            Self::NonFinite {
                variable,
                value,
                time,
            } => write!(
                f,
                "{variable} is {value} after the step from t = {time} (reported once per variable)"
            ),
        }
    }
}

/// Where a run's diagnostics go: a function called with each as it happens, from the thread
/// that found it (episodes run on worker threads). The default drops them.
#[derive(Clone, Default)]
pub struct DiagnosticSink(Option<Arc<ReportFn>>);

/// What a [`DiagnosticSink`] calls.
type ReportFn = dyn Fn(&Diagnostic) + Send + Sync;

impl DiagnosticSink {
    /// A sink calling `f` with every diagnostic.
    pub fn new(f: impl Fn(&Diagnostic) + Send + Sync + 'static) -> Self {
        Self(Some(Arc::new(f)))
    }

    /// Hands `d` to the sink.
    pub fn report(&self, d: Diagnostic) {
        if let Some(f) = &self.0 {
            f(&d);
        }
    }
}

impl fmt::Debug for DiagnosticSink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "DiagnosticSink(..)"
        } else {
            "DiagnosticSink(dropped)"
        })
    }
}
