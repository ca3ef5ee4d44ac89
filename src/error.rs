//! Typed errors of the library; the CLI turns each into one line on stderr.

use std::path::PathBuf;

use crate::import::FmiError;

/// Errors while opening an FMU archive and loading its binary.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a zip archive ({reason})", path.display())]
    NotZip { path: PathBuf, reason: String },
    #[error("{}: unsafe or broken archive: {reason}", path.display())]
    BadArchive { path: PathBuf, reason: String },
    #[error("{}: the archive has no modelDescription.xml", path.display())]
    NoModelDescription { path: PathBuf },
    #[error("{}: modelDescription.xml: {reason}", path.display())]
    BadModelDescription { path: PathBuf, reason: String },
    #[error("{}: the FMU does not support Co-Simulation (no <CoSimulation> element)", path.display())]
    NoCoSimulation { path: PathBuf },
    #[error("{}: missing binary {binary} (no Linux x86_64 build in the FMU)", path.display())]
    MissingBinary { path: PathBuf, binary: String },
    #[error("{}: cannot load {binary}: {reason}", path.display())]
    Load {
        path: PathBuf,
        binary: String,
        reason: String,
    },
    #[error("{}: {binary} does not export the required function {symbol}", path.display())]
    MissingSymbol {
        path: PathBuf,
        binary: String,
        symbol: &'static str,
    },
}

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
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Other(String),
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
