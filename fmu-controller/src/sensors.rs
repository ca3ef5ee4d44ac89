//! What the controller reads at the start of every step, and the sonar layout it assumes.
//!
//! Frames: body frame, +X prow, +Y starboard, +Z down (the vehicle's convention). A sonar
//! bearing is measured from the prow, positive towards starboard.

/// Maximum sonar range (m). A sonar reading this value (or more) has no echo.
pub const SONAR_MAX_RANGE: f64 = 6.0;

/// The six horizontal sonars: (variable name, body bearing in degrees), in the order of
/// [`Sensors::horizontal`].
pub const HORIZONTAL_SONARS: [(&str, f64); 6] = [
    ("sonar_0", 0.0),
    ("sonar_40", 40.0),
    ("sonar_m40", -40.0),
    ("sonar_90", 90.0),
    ("sonar_m90", -90.0),
    ("sonar_180", 180.0),
];

/// The sensor vector of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Ranges of the horizontal sonars (m), in the order of [`HORIZONTAL_SONARS`].
    pub horizontal: [f64; 6],
    /// Range of the downward sonar (m).
    pub down: f64,
    /// Whether the tracking board sees the target.
    pub target_visible: bool,
    /// Target position in the body frame (X, Y, Z) in m; meaningful only when visible.
    pub target: [f64; 3],
}

impl Default for Sensors {
    /// Nothing in view: every sonar at maximum range, target not visible.
    fn default() -> Self {
        Self {
            horizontal: [SONAR_MAX_RANGE; 6],
            down: SONAR_MAX_RANGE,
            target_visible: false,
            target: [0.0; 3],
        }
    }
}

impl Sensors {
    /// The nearest echo among the horizontal sonars as its body-frame position (X, Y) in m.
    ///
    /// A reading at or beyond [`SONAR_MAX_RANGE`] is no echo; when no sonar has an echo the
    /// result is the point straight ahead at maximum range, (6, 0), whose distance 6 m gives
    /// activation 0 and reward 0. Ties go to the first sonar in [`HORIZONTAL_SONARS`] order.
    #[must_use]
    pub fn nearest_echo(&self) -> [f64; 2] {
        let mut best: Option<(f64, f64)> = None;
        for (&range, &(_, bearing)) in self.horizontal.iter().zip(HORIZONTAL_SONARS.iter()) {
            let range = range.max(0.0);
            if range < SONAR_MAX_RANGE && best.map(|(r, _)| range < r).unwrap_or(true) {
                best = Some((range, bearing));
            }
        }
        match best {
            Some((range, bearing)) => {
                let b = bearing.to_radians();
                [range * b.cos(), range * b.sin()]
            }
            None => [SONAR_MAX_RANGE, 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_echo_geometry() {
        let check = |sonar: usize, range: f64, want: [f64; 2]| {
            let mut s = Sensors::default();
            s.horizontal[sonar] = range;
            let got = s.nearest_echo();
            assert!(
                (got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12,
                "{sonar}: {got:?} != {want:?}"
            );
        };
        check(0, 2.0, [2.0, 0.0]);
        check(3, 2.0, [0.0, 2.0]); // 90° = starboard = +Y
        check(4, 3.0, [0.0, -3.0]); // -90° = port
        check(5, 1.0, [-1.0, 0.0]);
        let c40 = 40f64.to_radians();
        check(1, 5.0, [5.0 * c40.cos(), 5.0 * c40.sin()]);
        check(2, 5.0, [5.0 * c40.cos(), -5.0 * c40.sin()]);
        // No echo anywhere: straight ahead at maximum range.
        assert_eq!(Sensors::default().nearest_echo(), [SONAR_MAX_RANGE, 0.0]);
        // The nearest wins.
        let s = Sensors {
            horizontal: [4.0, 3.0, 5.0, 2.5, 5.5, 1.5],
            ..Sensors::default()
        };
        assert_eq!(s.nearest_echo(), [-1.5, 1.5 * 180f64.to_radians().sin()]);
    }
}
