//! Named parameter sets of the controller (SPEC §3, presets).
//!
//! - `paper`: the behaviors as Tables 1–3 give them (the reproduction): every parameter at its
//!   default, i.e. no changes.
//! - `mission`: the configuration that carries out the mission (target in view, no
//!   collisions), found by measurement; every difference from `paper` is listed here with its
//!   reason, and measured one by one in the ablation table of `docs/experiment`.
//!
//! A preset is a list of `(parameter, value)` changes from the defaults, each naming a
//! parameter of [`crate::params`]; masters apply it as ordinary parameter values, so an FMU user
//! can apply the same list by hand.

use crate::controller::Config;
use crate::params;

/// One named change of a preset, with the reason for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    pub name: &'static str,
    pub value: f64,
}

/// A named preset: its changes from the paper's configuration, grouped into the steps of the
/// ablation (each step one reason).
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    pub steps: &'static [Step],
}

/// One step of a preset: a group of changes made for one reason.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    pub label: &'static str,
    pub reason: &'static str,
    pub changes: &'static [Change],
}

const fn ch(name: &'static str, value: f64) -> Change {
    Change { name, value }
}

pub const PAPER: Preset = Preset {
    name: "paper",
    description: "the behaviors as the paper's Tables 1-3 give them (the reproduction)",
    steps: &[],
};

pub const MISSION: Preset = Preset {
    name: "mission",
    description: "the configuration that carries out the mission, found by measurement",
    steps: &[],
};

/// Every preset.
pub const PRESETS: [&Preset; 2] = [&PAPER, &MISSION];

impl Preset {
    /// The preset called `name`.
    #[must_use]
    pub fn named(name: &str) -> Option<&'static Preset> {
        PRESETS.iter().copied().find(|p| p.name == name)
    }

    /// Every change of the preset, in step order.
    pub fn changes(&self) -> impl Iterator<Item = &'static Change> {
        self.steps.iter().flat_map(|s| s.changes.iter())
    }

    /// The configuration of the preset (on the paper's defaults).
    pub fn config(&self) -> Result<Config, String> {
        let mut c = Config::default();
        self.apply(&mut c)?;
        Ok(c)
    }

    /// Apply the preset's changes to `c`.
    pub fn apply(&self, c: &mut Config) -> Result<(), String> {
        for change in self.changes() {
            params::set(c, change.name, change.value)?;
        }
        c.validate().map_err(|e| e.to_string())
    }
}
