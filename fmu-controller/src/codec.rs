//! The controller's state as bytes: the workspace's one little-endian codec
//! ([`state_codec`]: [`Writer`], [`Reader`]), read with [`reader`] so that its errors speak of
//! the "controller state", and [`StateError`], why bytes are not one. The FMI face wraps these
//! bytes in the glue's framing of a serialized FMU state.

pub use state_codec::{DecodeError, DecodeErrorKind, Reader, Writer};

/// What the controller's readers name in their errors.
pub const SUBJECT: &str = "controller state";

/// A reader of controller bytes (a state or a configuration).
#[must_use]
pub fn reader(bytes: &[u8]) -> Reader<'_> {
    Reader::with_subject(bytes, SUBJECT)
}

/// Why bytes are not a controller state (or a configuration) that a [`Writer`] wrote; the text
/// of each is the message the FMU face logs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// Bytes the codec cannot read: too few, a bad length or boolean byte (its message names
    /// the "controller state", [`SUBJECT`]).
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// The named part of the controller's state is out of its range.
    #[error("controller state corrupt: {0}")]
    Corrupt(&'static str),
    /// A learner's table of another size than the learner's.
    #[error(
        "controller state corrupt: table {}×{} where {}×{} was expected",
        .found.0, .found.1, .expected.0, .expected.1
    )]
    TableShape {
        found: (usize, usize),
        expected: (usize, usize),
    },
    /// A table's entries that do not make a table.
    #[error("{0}")]
    Table(crate::error::TableError),
    /// The decoded configuration does not make a controller.
    #[error("controller state corrupt: {0}")]
    Controller(crate::error::ConfigError),
    /// A configuration value out of its domain, or what the configuration's bytes are not.
    #[error("configuration state corrupt: {0}")]
    Config(String),
}
