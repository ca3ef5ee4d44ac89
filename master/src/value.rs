//! A typed scalar value: start values, parameter values, command-line `--param` values.

use std::fmt;

use fmi2::VarType;

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// Text that is not a value of the type asked for.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{text:?} is not {}", match .ty {
    VarType::Real => "a finite Real",
    VarType::Integer => "an Integer",
    _ => "a Boolean (true/false)",
})]
pub struct ValueError {
    pub ty: VarType,
    pub text: String,
}

impl Value {
    #[must_use]
    pub fn ty(&self) -> VarType {
        match self {
            Self::Real(_) => VarType::Real,
            Self::Integer(_) => VarType::Integer,
            Self::Boolean(_) => VarType::Boolean,
            Self::String(_) => VarType::String,
        }
    }

    /// Parses `text` as a value of type `ty` (`true`/`false`/`1`/`0` for Boolean).
    pub fn parse(ty: VarType, text: &str) -> Result<Self, ValueError> {
        let t = text.trim();
        let bad = || ValueError {
            ty,
            text: text.to_owned(),
        };
        match ty {
            // inf and NaN parse, but no FMU parameter wants them: refused here, before a run
            // starts, as the CSV input reader refuses them.
            VarType::Real => t
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Self::Real)
                .ok_or_else(bad),
            VarType::Integer => t.parse::<i32>().map(Self::Integer).map_err(|_| bad()),
            VarType::Boolean => match t {
                "true" | "1" => Ok(Self::Boolean(true)),
                "false" | "0" => Ok(Self::Boolean(false)),
                _ => Err(bad()),
            },
            VarType::String => Ok(Self::String(text.to_owned())),
        }
    }

    /// The value as f64 for recording (Boolean 0/1); `None` for strings.
    #[must_use]
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Real(v) => Some(*v),
            Self::Integer(v) => Some(f64::from(*v)),
            Self::Boolean(v) => Some(if *v { 1.0 } else { 0.0 }),
            Self::String(_) => None,
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Real(v) => write!(f, "{}", state_codec::Short(*v)),
            Self::Integer(v) => write!(f, "{v}"),
            Self::Boolean(v) => write!(f, "{v}"),
            Self::String(v) => write!(f, "{v:?}"),
        }
    }
}
