//! Behavior coordination (paper §3): the hybrid node and its hierarchy, and the competitive and
//! cooperative coordinators it is compared with.
//!
//! A response is a normalized vector `v` (horizontal plane: `(u, r)`, N = 2; vertical plane:
//! `w`, N = 1) with an activation `a ∈ [0, 1]`. Behaviors are given in priority order
//! (obstacle avoidance, target following, target recovery).
//!
//! Hybrid node, dominant `(v_d, a_d)`, non-dominant `(v_nd, a_nd)`, dominance exponent `k`:
//!
//! ```text
//! a = a_d + a_nd (1 − a_d)^k
//! v = (a_d v_d + a_nd (1 − a_d)^k v_nd) / a          (v = 0, a = 0 when a = 0)
//! if |v| > 1: v = v / |v|
//! ```
//!
//! `|v|` is the Euclidean norm: for the horizontal plane the 2-vector `(u, r)` is scaled as a
//! whole, which keeps its direction (the ratio of surge to yaw). Because `v` is a convex
//! combination of the inputs, the normalization acts only when an input itself has norm > 1
//! (e.g. the action `(u, r) = (1, 1)`).
//!
//! The hierarchy is `node(b_0, node(b_1, node(b_2, …)))`. The control level of a behavior is
//! the product, along its path to the root, of its share of each node's output: `a_d/a` for the
//! dominant input, `a_nd (1 − a_d)^k / a` for the other. Over active behaviors they sum to 1
//! (when any behavior is active).

use crate::error::ParamError;

/// Which coordinator combines the behaviors (FMI parameter `coordination`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Coordination {
    /// The paper's hierarchy of hybrid nodes (0).
    #[default]
    Hybrid,
    /// The highest-priority active behavior takes full control (1).
    Competitive,
    /// All active behaviors blend in proportion to their activations (2).
    Cooperative,
}

impl Coordination {
    /// From the FMI Integer code.
    pub fn from_code(code: i32) -> Result<Self, ParamError> {
        match code {
            0 => Ok(Self::Hybrid),
            1 => Ok(Self::Competitive),
            2 => Ok(Self::Cooperative),
            _ => Err(ParamError::Code {
                name: "coordination",
                expected: "0 (hybrid), 1 (competitive) or 2 (cooperative)",
                value: code,
            }),
        }
    }

    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            Self::Hybrid => 0,
            Self::Competitive => 1,
            Self::Cooperative => 2,
        }
    }
}

/// A behavior's (or a node's) response in one plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Response<const N: usize> {
    pub v: [f64; N],
    pub activation: f64,
}

impl<const N: usize> Response<N> {
    pub const NONE: Self = Self {
        v: [0.0; N],
        activation: 0.0,
    };
}

fn norm<const N: usize>(v: &[f64; N]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// One hybrid node: the merged response and the shares `(dominant, non-dominant)` of its
/// output activation.
#[must_use]
pub fn hybrid_node<const N: usize>(
    dominant: Response<N>,
    other: Response<N>,
    k: f64,
) -> (Response<N>, f64, f64) {
    let a_d = dominant.activation;
    let w_nd = other.activation * (1.0 - a_d).powf(k);
    let a = a_d + w_nd;
    if a <= 0.0 {
        return (Response::NONE, 0.0, 0.0);
    }
    let mut v = [0.0; N];
    for (i, vi) in v.iter_mut().enumerate() {
        *vi = (a_d * dominant.v[i] + w_nd * other.v[i]) / a;
    }
    let n = norm(&v);
    if n > 1.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
    (Response { v, activation: a }, a_d / a, w_nd / a)
}

/// Coordinate `B` behaviors (priority order) in one plane: the output and each behavior's
/// control level.
#[must_use]
pub fn coordinate<const N: usize, const B: usize>(
    how: Coordination,
    behaviors: &[Response<N>; B],
    k: f64,
) -> (Response<N>, [f64; B]) {
    let mut levels = [0.0; B];
    if B == 0 {
        return (Response::NONE, levels);
    }
    match how {
        Coordination::Hybrid => {
            // Fold from the lowest priority up: acc = node(b_i, acc).
            let mut acc = behaviors[B - 1];
            levels[B - 1] = 1.0;
            for i in (0..B - 1).rev() {
                let (out, share_d, share_nd) = hybrid_node(behaviors[i], acc, k);
                levels[i + 1..].iter_mut().for_each(|c| *c *= share_nd);
                levels[i] = share_d;
                acc = out;
            }
            if acc.activation <= 0.0 {
                levels = [0.0; B];
            }
            (acc, levels)
        }
        Coordination::Competitive => match behaviors.iter().position(|b| b.activation > 0.0) {
            Some(i) => {
                levels[i] = 1.0;
                (behaviors[i], levels)
            }
            None => (Response::NONE, levels),
        },
        Coordination::Cooperative => {
            let total: f64 = behaviors.iter().map(|b| b.activation).sum();
            if total <= 0.0 {
                return (Response::NONE, levels);
            }
            let mut v = [0.0; N];
            for (b, c) in behaviors.iter().zip(levels.iter_mut()) {
                *c = b.activation / total;
                for (vi, bi) in v.iter_mut().zip(b.v) {
                    *vi += *c * bi;
                }
            }
            (
                Response {
                    v,
                    activation: total.min(1.0),
                },
                levels,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng;

    fn r2(u: f64, r: f64, a: f64) -> Response<2> {
        Response {
            v: [u, r],
            activation: a,
        }
    }

    /// Random responses with |v| ≤ 1 (so that normalization does not act) and activations
    /// that include the exact ends 0 and 1.
    fn random_behaviors(g: &mut rng::Rng) -> [Response<2>; 3] {
        let mut b = [Response::NONE; 3];
        for x in &mut b {
            let ang = rng::unit(g) * std::f64::consts::TAU;
            let len = rng::unit(g);
            let a = match rng::below(g, 5) {
                0 => 0.0,
                1 => 1.0,
                _ => rng::unit(g),
            };
            *x = r2(len * ang.cos(), len * ang.sin(), a);
        }
        b
    }

    #[test]
    fn fully_active_dominant_suppresses_the_other() {
        for k in [0.5, 1.0, 2.0, 5.0] {
            let (out, sd, snd) = hybrid_node(r2(0.3, -0.4, 1.0), r2(-1.0, 1.0, 1.0), k);
            assert_eq!(out, r2(0.3, -0.4, 1.0));
            assert_eq!((sd, snd), (1.0, 0.0));
            // In the chain: OA fully active, TF and TR get control level 0.
            let (out, levels) = coordinate(
                Coordination::Hybrid,
                &[r2(0.5, 0.5, 1.0), r2(1.0, 0.0, 1.0), r2(0.0, 1.0, 0.7)],
                k,
            );
            assert_eq!(out.v, [0.5, 0.5]);
            assert_eq!(levels, [1.0, 0.0, 0.0]);
        }
    }

    #[test]
    fn activation_at_most_one_convex_combination_and_levels_sum_to_one() {
        let mut g = rng::seeded(42);
        for _ in 0..20_000 {
            let b = random_behaviors(&mut g);
            let k = [1.0, 2.0, 3.0][rng::below(&mut g, 3)];
            let (out, levels) = coordinate(Coordination::Hybrid, &b, k);
            assert!(
                (0.0..=1.0 + 1e-15).contains(&out.activation),
                "{b:?} → {out:?}"
            );
            let any_active = b.iter().any(|x| x.activation > 0.0);
            if any_active {
                let sum: f64 = levels.iter().sum();
                assert!((sum - 1.0).abs() < 1e-12, "levels {levels:?} sum to {sum}");
                // Output = Σ c_i v_i: a convex combination of the inputs with weights c_i ≥ 0.
                for d in 0..2 {
                    let mix: f64 = levels.iter().zip(&b).map(|(c, x)| c * x.v[d]).sum();
                    assert!(
                        (mix - out.v[d]).abs() < 1e-12,
                        "{b:?}: {mix} vs {:?}",
                        out.v
                    );
                }
                assert!(levels.iter().all(|&c| c >= 0.0));
            } else {
                assert_eq!((out, levels), (Response::NONE, [0.0; 3]));
            }
            // Inactive behaviors get no control.
            for (c, x) in levels.iter().zip(&b) {
                if x.activation == 0.0 {
                    assert_eq!(*c, 0.0);
                }
            }
        }
    }

    #[test]
    fn normalization_keeps_the_direction() {
        let (out, _, _) = hybrid_node(r2(1.0, 1.0, 0.5), r2(1.0, 1.0, 0.5), 2.0);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((out.v[0] - s).abs() < 1e-15 && (out.v[1] - s).abs() < 1e-15);
        let (out, _, _) = hybrid_node(
            Response {
                v: [1.0],
                activation: 0.3,
            },
            Response {
                v: [-0.2],
                activation: 1.0,
            },
            2.0,
        );
        // a = 0.3 + 0.49 = 0.79, v = (0.3 − 0.098)/0.79
        assert!((out.activation - 0.79).abs() < 1e-15);
        assert!((out.v[0] - (0.3 - 0.098) / 0.79).abs() < 1e-15);
    }

    #[test]
    fn large_k_approaches_competitive() {
        let mut g = rng::seeded(7);
        for _ in 0..2000 {
            let mut b = random_behaviors(&mut g);
            // Keep activations away from 0 so the competitive winner is well defined.
            for x in &mut b {
                if x.activation > 0.0 {
                    x.activation = x.activation.max(0.05);
                }
            }
            if b.iter().all(|x| x.activation == 0.0) {
                continue;
            }
            let (comp, comp_levels) = coordinate(Coordination::Competitive, &b, 2.0);
            let gap = |k: f64| {
                let (hyb, levels) = coordinate(Coordination::Hybrid, &b, k);
                levels
                    .iter()
                    .zip(&comp_levels)
                    .map(|(a, c)| (a - c).abs())
                    .fold(0.0, f64::max)
                    + (hyb.v[0] - comp.v[0]).abs()
                    + (hyb.v[1] - comp.v[1]).abs()
            };
            let previous_gap = gap(2000.0);
            assert!(previous_gap <= gap(2.0) + 1e-12);
            assert!(
                previous_gap < 1e-6,
                "k = 2000 still {previous_gap} from competitive for {b:?}"
            );
        }
    }

    #[test]
    fn competitive_and_cooperative() {
        let b = [r2(0.0, 0.0, 0.0), r2(1.0, 0.0, 0.25), r2(0.0, 1.0, 0.75)];
        let (out, levels) = coordinate(Coordination::Competitive, &b, 2.0);
        assert_eq!((out, levels), (b[1], [0.0, 1.0, 0.0]));
        let (out, levels) = coordinate(Coordination::Cooperative, &b, 2.0);
        assert_eq!(levels, [0.0, 0.25, 0.75]);
        assert_eq!(out.v, [0.25, 0.75]);
        let none = [Response::<1>::NONE; 3];
        assert_eq!(
            coordinate(Coordination::Cooperative, &none, 2.0).1,
            [0.0; 3]
        );
        assert_eq!(
            coordinate(Coordination::Competitive, &none, 2.0).1,
            [0.0; 3]
        );
        assert_eq!(coordinate(Coordination::Hybrid, &none, 2.0).1, [0.0; 3]);
        for code in 0..3 {
            assert_eq!(Coordination::from_code(code).unwrap().code(), code);
        }
        assert!(Coordination::from_code(3).is_err());
    }
}
