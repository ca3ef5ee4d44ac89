//! Ray casts and sphere contacts against the pool and its obstacles (world frame, NED).

use nalgebra::Vector3;

/// A point or direction in the world frame (m).
pub type V3 = Vector3<f64>;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: V3,
    pub max: V3,
}

/// A vertical cylinder (axis along z) between `z_min` and `z_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub cx: f64,
    pub cy: f64,
    pub radius: f64,
    pub z_min: f64,
    pub z_max: f64,
}

/// A solid obstacle inside the pool.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obstacle {
    Box(Aabb),
    Cylinder(Cylinder),
}

/// Signed distance from a solid's surface (negative inside) and the outward unit normal at the
/// nearest surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceDistance {
    pub distance: f64,
    pub normal: V3,
}

const PARALLEL: f64 = 1e-300;

impl Aabb {
    /// Distance along the unit ray `o + t·d` (o inside the box) to the box boundary.
    #[must_use]
    pub fn ray_exit(&self, o: &V3, d: &V3) -> f64 {
        let mut t = f64::INFINITY;
        for i in 0..3 {
            if d[i] > PARALLEL {
                t = t.min((self.max[i] - o[i]) / d[i]);
            } else if d[i] < -PARALLEL {
                t = t.min((self.min[i] - o[i]) / d[i]);
            }
        }
        t.max(0.0)
    }

    /// First hit of the ray `o + t·d`, t ≥ 0, with the solid box (0 if `o` is inside).
    #[must_use]
    pub fn ray_hit(&self, o: &V3, d: &V3) -> Option<f64> {
        let (mut t0, mut t1) = (0.0_f64, f64::INFINITY);
        for i in 0..3 {
            if d[i].abs() <= PARALLEL {
                if o[i] < self.min[i] || o[i] > self.max[i] {
                    return None;
                }
            } else {
                let inv = 1.0 / d[i];
                let (a, b) = ((self.min[i] - o[i]) * inv, (self.max[i] - o[i]) * inv);
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                t0 = t0.max(a);
                t1 = t1.min(b);
                if t0 > t1 {
                    return None;
                }
            }
        }
        Some(t0)
    }

    /// Signed distance of `p` from the box surface.
    #[must_use]
    pub fn surface_distance(&self, p: &V3) -> SurfaceDistance {
        let c = (self.min + self.max) * 0.5;
        let h = (self.max - self.min) * 0.5;
        let rel = p - c;
        let q = V3::new(rel.x.abs() - h.x, rel.y.abs() - h.y, rel.z.abs() - h.z);
        let outside = V3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0));
        let len = outside.norm();
        if len > 0.0 {
            let n = V3::new(
                outside.x * rel.x.signum(),
                outside.y * rel.y.signum(),
                outside.z * rel.z.signum(),
            ) / len;
            SurfaceDistance {
                distance: len,
                normal: n,
            }
        } else {
            let i = q.imax();
            let mut n = V3::zeros();
            n[i] = if rel[i] >= 0.0 { 1.0 } else { -1.0 };
            SurfaceDistance {
                distance: q[i],
                normal: n,
            }
        }
    }
}

impl Cylinder {
    /// First hit of the ray `o + t·d`, t ≥ 0, with the solid cylinder (0 if `o` is inside).
    #[must_use]
    pub fn ray_hit(&self, o: &V3, d: &V3) -> Option<f64> {
        let (ox, oy) = (o.x - self.cx, o.y - self.cy);
        let rr = self.radius * self.radius;
        // Interval of t inside the infinite cylinder.
        let a = d.x * d.x + d.y * d.y;
        let c = ox * ox + oy * oy - rr;
        let (mut t0, mut t1) = if a <= PARALLEL {
            if c > 0.0 {
                return None;
            }
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            let b = ox * d.x + oy * d.y;
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let s = disc.sqrt();
            ((-b - s) / a, (-b + s) / a)
        };
        // Intersect with the slab z_min ≤ z ≤ z_max.
        if d.z.abs() <= PARALLEL {
            if o.z < self.z_min || o.z > self.z_max {
                return None;
            }
        } else {
            let (za, zb) = ((self.z_min - o.z) / d.z, (self.z_max - o.z) / d.z);
            let (za, zb) = if za <= zb { (za, zb) } else { (zb, za) };
            t0 = t0.max(za);
            t1 = t1.min(zb);
        }
        if t1 < t0.max(0.0) {
            return None;
        }
        Some(t0.max(0.0))
    }

    /// Signed distance of `p` from the cylinder surface.
    #[must_use]
    pub fn surface_distance(&self, p: &V3) -> SurfaceDistance {
        let (dx, dy) = (p.x - self.cx, p.y - self.cy);
        let rho = (dx * dx + dy * dy).sqrt();
        let (ex, ey) = if rho > 0.0 {
            (dx / rho, dy / rho)
        } else {
            (1.0, 0.0)
        };
        let zc = 0.5 * (self.z_min + self.z_max);
        let hz = 0.5 * (self.z_max - self.z_min);
        let sz = if p.z >= zc { 1.0 } else { -1.0 };
        let qr = rho - self.radius;
        let qz = (p.z - zc).abs() - hz;
        if qr > 0.0 || qz > 0.0 {
            let (a, b) = (qr.max(0.0), qz.max(0.0));
            let len = (a * a + b * b).sqrt();
            SurfaceDistance {
                distance: len,
                normal: V3::new(a * ex / len, a * ey / len, b * sz / len),
            }
        } else if qr > qz {
            SurfaceDistance {
                distance: qr,
                normal: V3::new(ex, ey, 0.0),
            }
        } else {
            SurfaceDistance {
                distance: qz,
                normal: V3::new(0.0, 0.0, sz),
            }
        }
    }
}

impl Obstacle {
    /// `true` when `p` is farther than `margin` from the obstacle's bounding box (a cheap test
    /// that lets contact checks skip the exact distance).
    #[must_use]
    #[inline]
    pub fn far_from(&self, p: &V3, margin: f64) -> bool {
        let (lo, hi) = self.bounds();
        (0..3).any(|i| p[i] < lo[i] - margin || p[i] > hi[i] + margin)
    }

    /// How far `p` may move (in every coordinate at most this much) before [`Obstacle::far_from`]
    /// of `margin` can turn false: the largest gap between `p` and the bounding box grown by
    /// `margin` along one axis; ≤ 0 when `far_from` is false.
    #[must_use]
    #[inline]
    pub fn far_slack(&self, p: &V3, margin: f64) -> f64 {
        let (lo, hi) = self.bounds();
        (0..3)
            .map(|i| (lo[i] - margin - p[i]).max(p[i] - (hi[i] + margin)))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The square of the distance from `p` to the obstacle's bounding box (0 inside it): no
    /// point of the obstacle is nearer.
    #[must_use]
    #[inline]
    pub fn bounds_distance_squared(&self, p: &V3) -> f64 {
        let (lo, hi) = self.bounds();
        (0..3)
            .map(|i| (lo[i] - p[i]).max(p[i] - hi[i]).max(0.0))
            .map(|g| g * g)
            .sum()
    }

    /// The obstacle's axis-aligned bounding box (min, max).
    #[must_use]
    #[inline]
    fn bounds(&self) -> (V3, V3) {
        match self {
            Obstacle::Box(b) => (b.min, b.max),
            Obstacle::Cylinder(c) => (
                V3::new(c.cx - c.radius, c.cy - c.radius, c.z_min),
                V3::new(c.cx + c.radius, c.cy + c.radius, c.z_max),
            ),
        }
    }

    #[must_use]
    pub fn ray_hit(&self, o: &V3, d: &V3) -> Option<f64> {
        match self {
            Obstacle::Box(b) => b.ray_hit(o, d),
            Obstacle::Cylinder(c) => c.ray_hit(o, d),
        }
    }

    #[must_use]
    pub fn surface_distance(&self, p: &V3) -> SurfaceDistance {
        match self {
            Obstacle::Box(b) => b.surface_distance(p),
            Obstacle::Cylinder(c) => c.surface_distance(p),
        }
    }
}

/// Distance along the unit ray `o + t·d` from a point inside the pool to the first surface:
/// a pool face (walls, bottom, water surface) or an obstacle.
#[must_use]
pub fn cast_ray(pool: &Aabb, obstacles: &[Obstacle], o: &V3, d: &V3) -> f64 {
    cast_ray_among(pool, obstacles, u64::MAX, o, d)
}

/// [`cast_ray`] against the obstacles `j` with bit `j` of `among` set (and every obstacle from
/// the 64th on).
#[must_use]
pub fn cast_ray_among(pool: &Aabb, obstacles: &[Obstacle], among: u64, o: &V3, d: &V3) -> f64 {
    let mut t = pool.ray_exit(o, d);
    for (j, ob) in obstacles.iter().enumerate() {
        if j < 64 && among & (1 << j) == 0 {
            continue;
        }
        if let Some(h) = ob.ray_hit(o, d) {
            t = t.min(h);
        }
    }
    t
}

/// `true` if an obstacle intersects the open segment from `a` to `b`.
#[must_use]
pub fn segment_blocked(obstacles: &[Obstacle], a: &V3, b: &V3) -> bool {
    let delta = b - a;
    let len = delta.norm();
    if len == 0.0 {
        return false;
    }
    let d = delta / len;
    obstacles
        .iter()
        .any(|ob| ob.ray_hit(a, &d).is_some_and(|t| t < len))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> V3 {
        V3::new(x, y, z)
    }

    #[test]
    fn ray_casts_on_hand_built_shapes() {
        let pool = Aabb {
            min: v(0.0, 0.0, 0.0),
            max: v(10.0, 10.0, 5.0),
        };
        let pillar = Obstacle::Cylinder(Cylinder {
            cx: 5.0,
            cy: 5.0,
            radius: 1.0,
            z_min: 0.0,
            z_max: 5.0,
        });
        let block = Obstacle::Box(Aabb {
            min: v(1.0, 1.0, 4.0),
            max: v(2.0, 2.0, 5.0),
        });
        let obstacles = [pillar, block];
        // (origin, direction, expected distance)
        let cases = [
            (v(1.0, 5.0, 2.0), v(1.0, 0.0, 0.0), 3.0), // to the pillar's side
            (v(1.0, 5.0, 2.0), v(-1.0, 0.0, 0.0), 1.0), // to the x = 0 wall
            (v(1.0, 5.0, 2.0), v(0.0, 0.0, 1.0), 3.0), // to the bottom
            (v(1.0, 5.0, 2.0), v(0.0, 0.0, -1.0), 2.0), // to the surface
            (v(1.5, 1.5, 1.0), v(0.0, 0.0, 1.0), 3.0), // onto the block's top
            (v(1.0, 8.0, 2.0), v(1.0, 0.0, 0.0), 9.0), // misses the pillar, to the far wall
            (v(5.0, 8.0, 2.0), v(0.0, -1.0, 0.0), 2.0), // pillar from the north side
        ];
        for (o, d, want) in cases {
            let got = cast_ray(&pool, &obstacles, &o, &d);
            assert!(
                (got - want).abs() < 1e-12,
                "ray from {o:?} along {d:?}: got {got}, want {want}"
            );
        }
        let diag = v(1.0, 1.0, 0.0).normalize();
        let got = cast_ray(&pool, &obstacles, &v(2.0, 2.0, 2.0), &diag);
        let want = (5.0 - 2.0) * 2f64.sqrt() - 1.0;
        assert!(
            (got - want).abs() < 1e-9,
            "diagonal ray: got {got}, want {want}"
        );
    }

    #[test]
    fn surface_distances_and_normals() {
        let b = Aabb {
            min: v(0.0, 0.0, 0.0),
            max: v(2.0, 2.0, 2.0),
        };
        let c = Cylinder {
            cx: 0.0,
            cy: 0.0,
            radius: 1.0,
            z_min: 0.0,
            z_max: 4.0,
        };
        let cases: [(Obstacle, V3, f64, V3); 6] = [
            (Obstacle::Box(b), v(3.0, 1.0, 1.0), 1.0, v(1.0, 0.0, 0.0)),
            (Obstacle::Box(b), v(1.0, 1.0, 1.8), -0.2, v(0.0, 0.0, 1.0)),
            (
                Obstacle::Box(b),
                v(3.0, 3.0, 1.0),
                2f64.sqrt(),
                v(1.0, 1.0, 0.0).normalize(),
            ),
            (
                Obstacle::Cylinder(c),
                v(0.0, 3.0, 2.0),
                2.0,
                v(0.0, 1.0, 0.0),
            ),
            (
                Obstacle::Cylinder(c),
                v(0.2, 0.0, -0.5),
                0.5,
                v(0.0, 0.0, -1.0),
            ),
            (
                Obstacle::Cylinder(c),
                v(0.9, 0.0, 2.0),
                -0.1,
                v(1.0, 0.0, 0.0),
            ),
        ];
        for (ob, p, dist, n) in cases {
            let s = ob.surface_distance(&p);
            assert!(
                (s.distance - dist).abs() < 1e-12,
                "{ob:?} at {p:?}: distance {}",
                s.distance
            );
            assert!(
                (s.normal - n).norm() < 1e-12,
                "{ob:?} at {p:?}: normal {:?}",
                s.normal
            );
        }
    }
}
