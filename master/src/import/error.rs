//! The importer's errors: opening an FMU archive and loading its binary.

use std::path::PathBuf;

/// Why an opened FMU cannot run with the interface asked for
/// ([`super::Fmu::choose_interface`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum InterfaceError {
    #[error("{}: cannot use Model Exchange: {why}", path.display())]
    NoModelExchange { path: PathBuf, why: String },
    #[error("{}: the FMU has no <CoSimulation> interface (it has Model Exchange)", path.display())]
    NoCoSimulation { path: PathBuf },
}

/// Errors while opening an FMU archive and loading its binary.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: is a directory; an FMU is a .fmu file (a zip archive)", path.display())]
    Directory { path: PathBuf },
    #[error("{}: not a zip archive ({reason})", path.display())]
    NotZip { path: PathBuf, reason: String },
    #[error("{}: unsafe or broken archive: {reason}", path.display())]
    BadArchive { path: PathBuf, reason: String },
    #[error("{}: the archive has no modelDescription.xml", path.display())]
    NoModelDescription { path: PathBuf },
    #[error("{}: modelDescription.xml: {reason}", path.display())]
    BadModelDescription { path: PathBuf, reason: String },
    #[error("{}: the FMU declares neither <CoSimulation> nor <ModelExchange>", path.display())]
    NoInterface { path: PathBuf },
    #[error("{}: missing binary {binary} (no Linux x86_64 build in the FMU)", path.display())]
    MissingBinary { path: PathBuf, binary: String },
    #[error("{}: cannot load {binary}: {reason}", path.display())]
    Load {
        path: PathBuf,
        binary: String,
        reason: String,
    },
    #[error(
        "{}: {binary} says fmi2GetVersion \"{version}\" and fmi2GetTypesPlatform \"{platform}\" \
         (an FMI 2.0 binary says \"2.0\" and \"default\"): not an FMI 2.0 binary this master can call",
        path.display()
    )]
    WrongBinary {
        path: PathBuf,
        binary: String,
        version: String,
        platform: String,
    },
    #[error("{}: {binary} does not export the required function {symbol}", path.display())]
    MissingSymbol {
        path: PathBuf,
        binary: String,
        symbol: &'static str,
    },
}
