//! The crate's bottom layer: the errors that more than one module returns or wraps, importing
//! nothing of the crate (each is re-exported where it was first declared: `params::ParamError`,
//! `qlambda::TableError`, `controller::ConfigError`).

/// Why a configuration does not make a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A configuration value outside its range.
    #[error("parameter {name} = {} is outside {range}", state_codec::Short(*.value))]
    Value {
        name: String,
        value: f64,
        range: &'static str,
    },
    /// A learner definition that is not of the learner it stands for: another kind of percept
    /// than the paper's learner at its index, or an activation rule not its percept's.
    #[error("learner {learner}: {problem}")]
    Learner {
        learner: &'static str,
        problem: &'static str,
    },
}

/// Why a value is refused for a controller parameter; the text is the message the FMU face logs.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// An Integer that is none of the parameter's codes (`expected` lists them).
    #[error("{name} must be {expected}, not {value}")]
    Code {
        name: &'static str,
        expected: &'static str,
        value: i32,
    },
    /// An Integer outside `0..=max`.
    #[error("{name} must be 0 to {max}, not {value}")]
    Range {
        name: &'static str,
        max: u32,
        value: i32,
    },
    /// A Real outside its domain.
    #[error("parameter {name} = {} is outside {domain}", state_codec::Short(*.value))]
    Domain {
        name: String,
        value: f64,
        domain: &'static str,
    },
    /// A value for an Integer parameter that is not a whole number in its range.
    #[error("parameter {name} = {} is not a whole number in [{min}, {max}]", state_codec::Short(*.value))]
    NotWhole {
        name: String,
        value: f64,
        min: i32,
        max: i32,
    },
    #[error("the controller has no parameter '{0}'")]
    Unknown(String),
}

/// Why values and flags do not make a [`QTable`](crate::qlambda::QTable); the text is the message logged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("table of {n_states}×{n_actions} entries is too large")]
    TooLarge { n_states: usize, n_actions: usize },
    #[error(
        "table of {n_states}×{n_actions} needs {} entries, got {values} values and {flags} flags",
        .n_states * .n_actions
    )]
    Size {
        n_states: usize,
        n_actions: usize,
        values: usize,
        flags: usize,
    },
    /// An entry that is not finite, or not 0 though never updated.
    #[error(
        "entry {index} is {value} but {}",
        if *.updated { "not finite" } else { "marked never updated" }
    )]
    Entry {
        index: usize,
        value: f64,
        updated: bool,
    },
}
