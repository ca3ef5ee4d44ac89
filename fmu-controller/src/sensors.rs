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
    /// The horizontal echoes: readings below `range` (m), as (range, bearing in rad).
    #[must_use]
    pub fn echoes(&self, range: f64) -> Echoes {
        let mut e = Echoes::default();
        for (k, (&r, &(_, bearing))) in self
            .horizontal
            .iter()
            .zip(HORIZONTAL_SONARS.iter())
            .enumerate()
        {
            let r = r.max(0.0);
            if r < range && r < SONAR_MAX_RANGE {
                e.echo[k] = Some((r, bearing.to_radians()));
            }
        }
        e
    }

    /// The nearest echo among the horizontal sonars as its body-frame position (X, Y) in m.
    ///
    /// A reading at or beyond [`SONAR_MAX_RANGE`] is no echo; when no sonar has an echo the
    /// result is the point straight ahead at maximum range, (6, 0), whose distance 6 m gives
    /// activation 0 and reward 0. Ties go to the first sonar in [`HORIZONTAL_SONARS`] order.
    #[must_use]
    pub fn nearest_echo(&self) -> [f64; 2] {
        self.echoes(SONAR_MAX_RANGE)
            .nearest()
            .unwrap_or([SONAR_MAX_RANGE, 0.0])
    }
}

/// Sonars whose beam looks fore or aft (0°, ±40°, 180°): they give obstacle avoidance its X.
pub const FORE_AFT: [usize; 4] = [0, 1, 2, 5];
/// Sonars whose beam looks to a side (±40°, ±90°): they give obstacle avoidance its Y.
pub const LATERAL: [usize; 4] = [1, 2, 3, 4];

/// The echoes of the six horizontal sonars, in [`HORIZONTAL_SONARS`] order: `(range m,
/// bearing rad)`, `None` without an echo.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Echoes {
    pub echo: [Option<(f64, f64)>; 6],
}

impl Echoes {
    /// The nearest echo among the sonars `among` (ties to the first listed).
    fn nearest_of(&self, among: &[usize]) -> Option<(f64, f64)> {
        among
            .iter()
            .filter_map(|&k| self.echo[k])
            .fold(None, |best: Option<(f64, f64)>, e| match best {
                Some(b) if b.0 <= e.0 => Some(b),
                _ => Some(e),
            })
    }

    /// Range of the nearest echo among all six; +∞ without any.
    #[must_use]
    pub fn nearest_range(&self) -> f64 {
        self.nearest_of(&[0, 1, 2, 3, 4, 5])
            .map_or(f64::INFINITY, |(r, _)| r)
    }

    /// Body-frame (X, Y) of the single nearest echo.
    #[must_use]
    pub fn nearest(&self) -> Option<[f64; 2]> {
        self.nearest_of(&[0, 1, 2, 3, 4, 5])
            .map(|(r, b)| [r * b.cos(), r * b.sin()])
    }

    /// X = body-X of the nearest fore/aft echo, Y = body-Y of the nearest lateral echo; a
    /// coordinate without an echo is +∞ (the upper edge bin of any range).
    #[must_use]
    pub fn split(&self) -> [f64; 2] {
        let x = self
            .nearest_of(&FORE_AFT)
            .map_or(f64::INFINITY, |(r, b)| r * b.cos());
        let y = self
            .nearest_of(&LATERAL)
            .map_or(f64::INFINITY, |(r, b)| r * b.sin());
        [x, y]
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
