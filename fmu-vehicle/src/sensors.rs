//! Seven sonars and the tracking camera, sampled from the vehicle's pose and the scenario.

use crate::geometry::{cast_ray_among, segment_blocked, V3};
use crate::params::VehicleParams;
use crate::rng::NoiseRng;
use crate::scenario::Scenario;

/// Body bearings of the six horizontal sonars (degrees), in output order
/// `sonar_0, sonar_40, sonar_m40, sonar_90, sonar_m90, sonar_180`; the seventh points down.
pub const SONAR_BEARINGS_DEG: [f64; 6] = [0.0, 40.0, -40.0, 90.0, -90.0, 180.0];
/// Number of sonars; index 6 is the downward one.
pub const N_SONARS: usize = 7;
/// Index of the downward sonar.
pub const SONAR_DOWN: usize = 6;

/// One sample of every sensor, held until the next sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorReadings {
    /// Sonar ranges (m), in [0, max range]; exactly the max range when there is no echo.
    pub sonar: [f64; N_SONARS],
    pub target_visible: bool,
    /// Target position in the body frame (m), 0 when not visible.
    pub target_body: [f64; 3],
}

/// The world-frame direction of sonar `i` for heading `psi`.
#[must_use]
pub fn sonar_direction(i: usize, psi: f64) -> V3 {
    if i == SONAR_DOWN {
        V3::new(0.0, 0.0, 1.0)
    } else {
        let a = psi + SONAR_BEARINGS_DEG[i].to_radians();
        V3::new(a.cos(), a.sin(), 0.0)
    }
}

/// Range to the nearest surface in the beam of sonar `i`, capped at the maximum range, without
/// noise.
///
/// The downward sonar's beam is its centre ray plus four rays on a cone of half-angle
/// `sonar_half_angle` (fore, aft, port, starboard of the centre). A horizontal sonar's beam is a
/// fan in the horizontal plane: its centre ray plus two rays at ±`sonar_half_angle` in yaw. It
/// has no vertical spread, so the water surface and the pool bottom, which a horizontal beam
/// would only graze (a grazing beam is reflected away from the transducer, not back to it),
/// never return an echo to a horizontal sonar; walls and obstacles at the vehicle's depth do.
/// The nearest echo among the rays wins.
#[must_use]
pub fn sonar_range(p: &VehicleParams, scenario: &Scenario, pos: &V3, psi: f64, i: usize) -> f64 {
    Beams::new(p, scenario, pos, psi).range(p, scenario, pos, i)
}

/// What the sonars of one sample share, computed once per sample instead of once per sonar or
/// ray: the heading with its sine and cosine, the sine and cosine of the beams' half-angle, and
/// the obstacles within the maximum range.
struct Beams {
    psi: f64,
    heading: (f64, f64),
    half: (f64, f64),
    /// Bit j: obstacle j may be within the maximum range of `pos`. A ray meets any other
    /// farther than the maximum range (a unit ray's t is at least the distance to the
    /// obstacle's bounding box; the margin covers rounding), where the reading is the maximum
    /// range whether it meets it or not: those are not cast against.
    near: u64,
}

/// Margin (m) of the maximum range for the rounding of a ray's distances.
const RANGE_MARGIN: f64 = 1e-6;

impl Beams {
    fn new(p: &VehicleParams, scenario: &Scenario, pos: &V3, psi: f64) -> Self {
        let reach = p.sonar_max_range + RANGE_MARGIN;
        let near = scenario
            .obstacles
            .iter()
            .take(64)
            .enumerate()
            .filter(|(_, ob)| {
                // Only a finite distance beyond the reach drops an obstacle (NaN keeps it).
                let beyond = ob.bounds_distance_squared(pos) > reach * reach;
                !beyond
            })
            .fold(0u64, |m, (j, _)| m | 1 << j);
        Self {
            psi,
            heading: (psi.sin(), psi.cos()),
            half: p.sonar_half_angle.sin_cos(),
            near,
        }
    }

    /// [`sonar_range`] of sonar `i`.
    fn range(&self, p: &VehicleParams, scenario: &Scenario, pos: &V3, i: usize) -> f64 {
        let d = sonar_direction(i, self.psi);
        let cast =
            |dir: &V3| cast_ray_among(&scenario.pool, &scenario.obstacles, self.near, pos, dir);
        let mut range = cast(&d);
        if p.sonar_half_angle > 0.0 {
            let (s, c) = self.half;
            if i == SONAR_DOWN {
                let (sin, cos) = self.heading;
                let e1 = V3::new(cos, sin, 0.0);
                let e2 = V3::new(-sin, cos, 0.0);
                for e in [e1, -e1, e2, -e2] {
                    range = range.min(cast(&(d * c + e * s)));
                }
            } else {
                let side = V3::new(-d.y, d.x, 0.0);
                for e in [side, -side] {
                    range = range.min(cast(&(d * c + e * s)));
                }
            }
        }
        range.min(p.sonar_max_range)
    }
}

/// Target position in the body frame if the camera sees it (no noise): within range, inside the
/// field of view, and no obstacle on the line of sight.
#[must_use]
pub fn camera_view(
    p: &VehicleParams,
    scenario: &Scenario,
    pos: &V3,
    psi: f64,
    target: &V3,
) -> Option<V3> {
    camera_view_at(p, scenario, pos, (psi.sin(), psi.cos()), target)
}

/// [`camera_view`] with (sin ψ, cos ψ) of the heading given.
fn camera_view_at(
    p: &VehicleParams,
    scenario: &Scenario,
    pos: &V3,
    (s, c): (f64, f64),
    target: &V3,
) -> Option<V3> {
    let rel = target - pos;
    let body = V3::new(c * rel.x + s * rel.y, -s * rel.x + c * rel.y, rel.z);
    let dist = body.norm();
    if body.x <= 0.0 || dist > p.camera_range {
        return None;
    }
    if body.y.atan2(body.x).abs() > p.camera_fov_h || body.z.atan2(body.x).abs() > p.camera_fov_v {
        return None;
    }
    if segment_blocked(&scenario.obstacles, pos, target) {
        return None;
    }
    Some(body)
}

/// Samples every sensor. Exactly ten Gaussian values are drawn per call (seven sonars, three
/// camera coordinates), whatever the geometry, so the generator's position depends only on the
/// number of samples taken.
pub fn sample(
    p: &VehicleParams,
    scenario: &Scenario,
    pos: &V3,
    psi: f64,
    target: &V3,
    rng: &mut NoiseRng,
) -> SensorReadings {
    let beams = Beams::new(p, scenario, pos, psi);
    let mut sonar = [0.0; N_SONARS];
    for (i, reading) in sonar.iter_mut().enumerate() {
        let exact = beams.range(p, scenario, pos, i);
        let n = rng.normal();
        *reading = if exact >= p.sonar_max_range {
            p.sonar_max_range
        } else {
            (exact + p.sonar_noise_sd * n).clamp(0.0, p.sonar_max_range)
        };
    }
    let noise = [rng.normal(), rng.normal(), rng.normal()];
    match camera_view_at(p, scenario, pos, beams.heading, target) {
        Some(b) => {
            let sd = p.camera_noise_rel * b.norm();
            SensorReadings {
                sonar,
                target_visible: true,
                target_body: [
                    b.x + sd * noise[0],
                    b.y + sd * noise[1],
                    b.z + sd * noise[2],
                ],
            }
        }
        None => SensorReadings {
            sonar,
            target_visible: false,
            target_body: [0.0; 3],
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{cast_ray, Aabb, Cylinder, Obstacle};

    /// The sonar range as it was before the obstacles out of range were skipped: every ray cast
    /// against every obstacle.
    fn sonar_range_reference(
        p: &VehicleParams,
        sc: &Scenario,
        pos: &V3,
        psi: f64,
        i: usize,
    ) -> f64 {
        let d = sonar_direction(i, psi);
        let cast = |dir: &V3| cast_ray(&sc.pool, &sc.obstacles, pos, dir);
        let mut range = cast(&d);
        let (s, c) = p.sonar_half_angle.sin_cos();
        if i == SONAR_DOWN {
            let e1 = V3::new(psi.cos(), psi.sin(), 0.0);
            let e2 = V3::new(-psi.sin(), psi.cos(), 0.0);
            for e in [e1, -e1, e2, -e2] {
                range = range.min(cast(&(d * c + e * s)));
            }
        } else {
            let side = V3::new(-d.y, d.x, 0.0);
            for e in [side, -side] {
                range = range.min(cast(&(d * c + e * s)));
            }
        }
        range.min(p.sonar_max_range)
    }

    /// Skipping the obstacles beyond the maximum range changes no reading: the default pool and
    /// one crowded with pillars and boxes, at ranges from 0.5 m to 40 m, bit for bit, also at
    /// poses whose nearest obstacle is right at the maximum range.
    #[test]
    fn sonars_skip_only_obstacles_beyond_their_range() {
        let mut crowded = (*Scenario::default_shared()).clone();
        for k in 0..70 {
            let (x, y) = (1.0 + f64::from(k % 10) * 2.9, 1.0 + f64::from(k / 10) * 2.7);
            crowded.obstacles.push(if k % 3 == 0 {
                Obstacle::Box(Aabb {
                    min: V3::new(x, y, 2.0 + f64::from(k % 4)),
                    max: V3::new(x + 0.6, y + 0.4, 8.0),
                })
            } else {
                Obstacle::Cylinder(Cylinder {
                    cx: x,
                    cy: y,
                    radius: 0.2 + 0.05 * f64::from(k % 5),
                    z_min: 0.0,
                    z_max: 8.0 - f64::from(k % 3),
                })
            });
        }
        let mut unit = crate::test_unit_stream(5);
        let mut compared = 0;
        for sc in [(*Scenario::default_shared()).clone(), crowded] {
            for k in 0..4000 {
                let p = VehicleParams {
                    sonar_max_range: [0.5, 2.0, 6.0, 11.0, 40.0][k % 5],
                    ..VehicleParams::default()
                };
                let (lo, hi) = (sc.pool.min, sc.pool.max);
                let mut pos = V3::new(
                    lo.x + (hi.x - lo.x) * unit(),
                    lo.y + (hi.y - lo.y) * unit(),
                    lo.z + (hi.z - lo.z) * unit(),
                );
                // Every fourth pose exactly at the maximum range from the first obstacle's box.
                if k % 4 == 0 {
                    if let Some(Obstacle::Cylinder(c)) = sc.obstacles.first() {
                        pos.x = c.cx + c.radius + p.sonar_max_range;
                        pos.y = c.cy;
                    }
                }
                if sc
                    .obstacles
                    .iter()
                    .any(|ob| ob.ray_hit(&pos, &V3::new(0.0, 0.0, 1.0)) == Some(0.0))
                {
                    continue; // inside an obstacle
                }
                let psi = 20.0 * (unit() - 0.5);
                for i in 0..N_SONARS {
                    let want = sonar_range_reference(&p, &sc, &pos, psi, i);
                    let got = sonar_range(&p, &sc, &pos, psi, i);
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "sonar {i} at {pos:?}, ψ {psi}"
                    );
                    compared += 1;
                }
            }
        }
        assert!(compared > 40_000, "{compared} readings compared");
    }
}
