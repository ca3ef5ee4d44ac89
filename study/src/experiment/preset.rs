//! The controller presets (`fmu_controller::presets`) as start values of the URIS system's
//! `controller` component: what `--preset` adds before the user's own `--param`s.

use fmu_controller::params;
use fmu_controller::presets::{Change, Preset};

use uris::system::ParamOverride;

/// The component of the default URIS system a preset applies to.
pub const CONTROLLER: &str = "controller";

/// The preset called `name`, or an error listing the presets there are.
pub fn named(name: &str) -> Result<&'static Preset, String> {
    Preset::named(name).ok_or_else(|| {
        let names: Vec<&str> = fmu_controller::presets::PRESETS
            .iter()
            .map(|p| p.name)
            .collect();
        format!(
            "there is no preset '{name}' (there are: {})",
            names.join(", ")
        )
    })
}

/// One change as the start value `controller.name=value` (Integer parameters as integers).
#[must_use]
pub fn param(change: &Change) -> ParamOverride {
    let value = if params::int(change.name).is_some() {
        format!("{}", change.value as i64)
    } else {
        format!("{}", change.value)
    };
    ParamOverride {
        component: CONTROLLER.into(),
        variable: change.name.into(),
        value,
    }
}

/// Every change of a preset as start values.
#[must_use]
pub fn params_of(preset: &Preset) -> Vec<ParamOverride> {
    preset.changes().map(param).collect()
}

/// `--preset` followed by the user's `--param`s (the user's come later and win).
pub fn with_preset(
    name: Option<&str>,
    user: &[ParamOverride],
) -> Result<Vec<ParamOverride>, String> {
    let mut out = match name {
        Some(n) => params_of(named(n)?),
        None => Vec::new(),
    };
    out.extend_from_slice(user);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mission_becomes_controller_start_values_and_user_values_come_last() {
        let user: ParamOverride = "controller.guard_range=0".parse().unwrap();
        let p = with_preset(Some("mission"), std::slice::from_ref(&user)).unwrap();
        assert_eq!(p.last(), Some(&user));
        assert!(p
            .iter()
            .any(|p| p.variable == "oa_h_act_range" && p.value == "2"));
        assert!(p
            .iter()
            .any(|p| p.variable == "guard_span" && p.value == "0.4"));
        assert!(p.iter().all(|p| p.component == CONTROLLER));
        assert_eq!(with_preset(Some("paper"), &[]).unwrap(), vec![]);
        assert_eq!(with_preset(None, &[]).unwrap(), vec![]);
        let e = with_preset(Some("fast"), &[]).unwrap_err();
        assert!(e.contains("paper, mission"), "{e}");
    }
}
