//! The URIS system's connections as code, for the in-process loops (`uris bench`, the examples,
//! the tests): the controller reads the vehicle's sensors, the vehicle the controller's
//! set-points — the same data flow as `systems/uris.ssd`, written once.
//!
//! The sonar order is a contract of both crates: the vehicle's `SensorReadings::sonar` is in the
//! order of `fmu_vehicle::sensors::SONAR_BEARINGS_DEG` and then the down sonar
//! (`SONAR_DOWN` = 6), the controller's `Sensors::horizontal` in the order of
//! `fmu_controller::sensors::HORIZONTAL_SONARS`; both are 0°, 40°, −40°, 90°, −90°, 180°
//! (`sonar_0`, `sonar_40`, `sonar_m40`, `sonar_90`, `sonar_m90`, `sonar_180`), which
//! `the_sonar_order_is_the_same_in_both_crates` checks.

use fmu_controller::{Outputs, Sensors};
use fmu_vehicle::{SensorReadings, Setpoints};

/// The controller's inputs from the vehicle's readings: the horizontal sonars in the same
/// order, the down sonar, the camera.
#[must_use]
pub fn controller_sensors(s: &SensorReadings) -> Sensors {
    let mut horizontal = [0.0; 6];
    horizontal.copy_from_slice(&s.sonar[..6]);
    Sensors {
        horizontal,
        down: s.sonar[fmu_vehicle::sensors::SONAR_DOWN],
        target_visible: s.target_visible,
        target: s.target_body,
    }
}

/// The vehicle's set-points from the controller's outputs.
#[must_use]
pub fn vehicle_setpoints(out: &Outputs) -> Setpoints {
    Setpoints {
        u: out.u,
        w: out.w,
        r: out.r,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_sonar_order_is_the_same_in_both_crates() {
        let vehicle = fmu_vehicle::sensors::SONAR_BEARINGS_DEG;
        let controller = fmu_controller::sensors::HORIZONTAL_SONARS;
        assert_eq!(vehicle.len(), controller.len());
        for (v, (name, c)) in vehicle.iter().zip(controller) {
            assert_eq!(v, &c, "{name}");
        }
        assert_eq!(fmu_vehicle::sensors::SONAR_DOWN, 6);
    }
}
