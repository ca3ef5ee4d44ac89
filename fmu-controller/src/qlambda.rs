//! Peng & Williams' Q(λ) (1996) exactly as the paper's Figure 5, with the learning rate scaled
//! by the control level and sparse eligibility traces.
//!
//! One [`QLambda::update`] for the transition `(x_t, a_t) → r_t, x_{t+1}` with control level
//! `c_t`:
//!
//! ```text
//! V(x)  = max_a Q(x, a)
//! e'_t  = r_t + γ V(x_{t+1}) − Q(x_t, a_t)
//! e_t   = r_t + γ V(x_{t+1}) − V(x_t)
//! for every traced (x, a):  Tr(x, a) ← γλ Tr(x, a);  Q(x, a) ← Q(x, a) + α c_t Tr(x, a) e_t
//! Q(x_t, a_t) ← Q(x_t, a_t) + α c_t e'_t
//! Tr(x_t, a_t) ← Tr(x_t, a_t) + 1
//! ```
//!
//! V, e and e' are computed from the table before any change of this update.
//!
//! **Sparse traces.** Only pairs with a trace are stored, as a short list. After decaying, a
//! pair whose trace is no longer above the cut-off is dropped *before* it would update Q (its
//! contribution `α c Tr e` with `Tr ≤ cut-off` is skipped, then and forever). The cut-off is
//! absolute, i.e. relative to the increment 1 a trace receives. With cut-off 0 only traces
//! that are exactly 0 are dropped, and since each pair's Q is updated by its own trace alone,
//! the sparse learner then gives bit-for-bit the results of the dense reference
//! ([`dense::DenseQLambda`]). With cut-off `κ` the list holds at most
//! `⌈ln κ / ln γλ⌉ + 1` pairs (≈ 17 for OA, 9 for TF at the default 1e-4).

use crate::codec::{Reader, StateError, Writer};
pub use crate::error::TableError;
use crate::rng::{self, Rng};

/// λ, γ, α of one learner (Table 3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QParams {
    /// Eligibility trace decay λ ∈ [0, 1].
    pub lambda: f64,
    /// Discount γ ∈ [0, 1].
    pub gamma: f64,
    /// Learning rate α ∈ [0, 1] (scaled by the control level).
    pub alpha: f64,
}

impl QParams {
    /// Table 3, obstacle avoidance (both planes).
    pub const OBSTACLE_AVOIDANCE: Self = Self {
        lambda: 0.8,
        gamma: 0.7,
        alpha: 0.2,
    };
    /// Table 3, target following (both planes).
    pub const TARGET_FOLLOWING: Self = Self {
        lambda: 0.4,
        gamma: 0.3,
        alpha: 0.1,
    };
}

/// A Q table with the record of which entries were ever updated.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    pub n_states: usize,
    pub n_actions: usize,
    /// `q[x·n_actions + a]`.
    pub q: Vec<f64>,
    /// Whether entry `x·n_actions + a` has been the `(x_t, a_t)` of an update. An entry
    /// never updated has Q = 0.
    pub updated: Vec<bool>,
    n_updated: usize,
}

impl QTable {
    /// All zero, nothing updated.
    #[must_use]
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        let n = n_states * n_actions;
        Self {
            n_states,
            n_actions,
            q: vec![0.0; n],
            updated: vec![false; n],
            n_updated: 0,
        }
    }

    /// A table from values and the updated record (lengths must be `n_states·n_actions`).
    pub fn from_parts(
        n_states: usize,
        n_actions: usize,
        q: Vec<f64>,
        updated: Vec<bool>,
    ) -> Result<Self, TableError> {
        let n = n_states
            .checked_mul(n_actions)
            .ok_or(TableError::TooLarge {
                n_states,
                n_actions,
            })?;
        if q.len() != n || updated.len() != n {
            return Err(TableError::Size {
                n_states,
                n_actions,
                values: q.len(),
                flags: updated.len(),
            });
        }
        if let Some(i) = q
            .iter()
            .zip(&updated)
            .position(|(&v, &u)| !v.is_finite() || (!u && v != 0.0))
        {
            return Err(TableError::Entry {
                index: i,
                value: q[i],
                updated: updated[i],
            });
        }
        let n_updated = updated.iter().filter(|&&u| u).count();
        Ok(Self {
            n_states,
            n_actions,
            q,
            updated,
            n_updated,
        })
    }

    #[must_use]
    pub fn len(&self) -> usize {
        self.q.len()
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    #[must_use]
    pub fn row(&self, x: usize) -> &[f64] {
        &self.q[x * self.n_actions..(x + 1) * self.n_actions]
    }

    /// V(x) = max_a Q(x, a).
    #[must_use]
    pub fn value(&self, x: usize) -> f64 {
        self.row(x)
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Share 0..1 of entries never updated.
    #[must_use]
    pub fn null_share(&self) -> f64 {
        if self.q.is_empty() {
            return 0.0;
        }
        (self.q.len() - self.n_updated) as f64 / self.q.len() as f64
    }

    fn mark(&mut self, i: usize) {
        if !self.updated[i] {
            self.updated[i] = true;
            self.n_updated += 1;
        }
    }

    /// A greedy action in state `x`: argmax_a Q(x, a), ties broken uniformly at random.
    /// The generator is drawn from only when there is a tie.
    pub fn greedy(&self, x: usize, rng: &mut Rng) -> usize {
        self.greedy_by(x, |_, v| v, rng)
    }

    /// [`QTable::greedy`], with every entry never updated valued at `untried` instead of its 0
    /// (ties broken alike); `untried` = 0 is [`QTable::greedy`] exactly.
    pub fn greedy_untried(&self, x: usize, untried: f64, rng: &mut Rng) -> usize {
        if untried == 0.0 {
            return self.greedy(x, rng);
        }
        let n = self.n_actions;
        let flags = &self.updated[x * n..(x + 1) * n];
        self.greedy_by(x, |a, v| if flags[a] { v } else { untried }, rng)
    }

    /// argmax_a value(a, Q(x, a)), ties broken uniformly at random (drawing only on a tie).
    fn greedy_by(&self, x: usize, value: impl Fn(usize, f64) -> f64, rng: &mut Rng) -> usize {
        let row = self.row(x);
        let mut best = f64::NEG_INFINITY;
        let mut ties = 0;
        for (a, &v) in row.iter().enumerate() {
            let v = value(a, v);
            if v > best {
                best = v;
                ties = 1;
            } else if v == best {
                ties += 1;
            }
        }
        let pick = if ties > 1 { rng::below(rng, ties) } else { 0 };
        row.iter()
            .enumerate()
            .filter(|&(a, &v)| value(a, v) == best)
            .nth(pick)
            .map_or(0, |(a, _)| a)
    }

    /// ε-greedy with untried entries valued at `untried` ([`QTable::greedy_untried`]).
    pub fn choose_untried(&self, x: usize, epsilon: f64, untried: f64, rng: &mut Rng) -> usize {
        if epsilon > 0.0 && rng::unit(rng) < epsilon {
            rng::below(rng, self.n_actions)
        } else {
            self.greedy_untried(x, untried, rng)
        }
    }

    /// ε-greedy: with probability ε a uniformly random action, else [`QTable::greedy`]. With
    /// ε = 0 no extra number is drawn.
    pub fn choose(&self, x: usize, epsilon: f64, rng: &mut Rng) -> usize {
        if epsilon > 0.0 && rng::unit(rng) < epsilon {
            rng::below(rng, self.n_actions)
        } else {
            self.greedy(x, rng)
        }
    }

    pub(crate) fn encode(&self, e: &mut Writer) {
        e.usize(self.n_states);
        e.usize(self.n_actions);
        e.f64s(&self.q);
        e.bools(&self.updated);
    }

    pub(crate) fn decode(d: &mut Reader<'_>) -> Result<Self, StateError> {
        let n_states = d.usize()?;
        let n_actions = d.usize()?;
        let q = d.f64s()?;
        let updated = d.bools()?;
        Self::from_parts(n_states, n_actions, q, updated).map_err(StateError::Table)
    }
}

/// One Q(λ) learner: its table, parameters and sparse traces.
#[derive(Clone, Debug, PartialEq)]
pub struct QLambda {
    pub table: QTable,
    pub params: QParams,
    /// Traces at or below this are dropped (see the module docs).
    pub cutoff: f64,
    /// `(entry index, trace)`, each entry at most once, every trace > `cutoff`.
    traces: Vec<(usize, f64)>,
}

impl QLambda {
    #[must_use]
    pub fn new(n_states: usize, n_actions: usize, params: QParams, cutoff: f64) -> Self {
        Self {
            table: QTable::new(n_states, n_actions),
            params,
            cutoff,
            traces: Vec::new(),
        }
    }

    /// The stored traces `(entry index, trace)`.
    #[must_use]
    pub fn traces(&self) -> &[(usize, f64)] {
        &self.traces
    }

    /// Forget all traces (the experience is no longer a contiguous sequence).
    pub fn clear_traces(&mut self) {
        self.traces.clear();
    }

    /// Replace the table (e.g. one loaded from a file); traces are cleared.
    pub fn set_table(&mut self, table: QTable) {
        self.table = table;
        self.traces.clear();
    }

    /// One learning update for `(x0, a0) → r, x1` at control level `c` (rate α·c).
    pub fn update(&mut self, x0: usize, a0: usize, r: f64, x1: usize, c: f64) {
        let v1 = self.table.value(x1);
        self.update_with(x0, a0, r, v1, c);
    }

    /// The update for a transition that ends the learner's episode: as [`QLambda::update`]
    /// with `V(x_{t+1}) = 0` (there is no next state to bootstrap from).
    pub fn update_terminal(&mut self, x0: usize, a0: usize, r: f64, c: f64) {
        self.update_with(x0, a0, r, 0.0, c);
    }

    fn update_with(&mut self, x0: usize, a0: usize, r: f64, v1: f64, c: f64) {
        let QParams {
            lambda,
            gamma,
            alpha,
        } = self.params;
        let na = self.table.n_actions;
        let i0 = x0 * na + a0;
        let v0 = self.table.value(x0);
        let e_prime = r + gamma * v1 - self.table.q[i0];
        let e = r + gamma * v1 - v0;
        let decay = gamma * lambda;
        let rate = alpha * c;
        let cutoff = self.cutoff;
        let q = &mut self.table.q;
        self.traces.retain_mut(|(i, tr)| {
            *tr *= decay;
            if *tr > cutoff {
                q[*i] += rate * *tr * e;
                true
            } else {
                false
            }
        });
        q[i0] += rate * e_prime;
        self.table.mark(i0);
        match self.traces.iter_mut().find(|(i, _)| *i == i0) {
            Some((_, tr)) => *tr += 1.0,
            None => self.traces.push((i0, 1.0)),
        }
    }

    pub(crate) fn encode(&self, e: &mut Writer) {
        self.table.encode(e);
        e.usize(self.traces.len());
        for &(i, tr) in &self.traces {
            e.usize(i);
            e.f64(tr);
        }
    }

    /// Restore table and traces written by `encode` (parameters and cut-off are kept).
    pub(crate) fn decode_into(&mut self, d: &mut Reader<'_>) -> Result<(), StateError> {
        let table = QTable::decode(d)?;
        if (table.n_states, table.n_actions) != (self.table.n_states, self.table.n_actions) {
            return Err(StateError::TableShape {
                found: (table.n_states, table.n_actions),
                expected: (self.table.n_states, self.table.n_actions),
            });
        }
        let n = d.usize()?;
        if n > table.len() {
            return Err(StateError::Corrupt("trace count"));
        }
        let mut traces = Vec::with_capacity(n);
        for _ in 0..n {
            let i = d.usize()?;
            let tr = d.f64()?;
            if i >= table.len() || !tr.is_finite() {
                return Err(StateError::Corrupt("trace entry"));
            }
            traces.push((i, tr));
        }
        self.table = table;
        self.traces = traces;
        Ok(())
    }
}

/// The dense reference implementation: a full trace table, every entry updated every step.
/// Used to show the sparse learner is the same algorithm.
pub mod dense {
    use super::{QParams, QTable};

    #[derive(Clone, Debug)]
    pub struct DenseQLambda {
        pub table: QTable,
        pub params: QParams,
        pub traces: Vec<f64>,
    }

    impl DenseQLambda {
        #[must_use]
        pub fn new(n_states: usize, n_actions: usize, params: QParams) -> Self {
            Self {
                table: QTable::new(n_states, n_actions),
                params,
                traces: vec![0.0; n_states * n_actions],
            }
        }

        pub fn clear_traces(&mut self) {
            self.traces.fill(0.0);
        }

        /// Figure 5 of the paper, literally: steps (d)–(h) over every state-action pair.
        pub fn update(&mut self, x0: usize, a0: usize, r: f64, x1: usize, c: f64) {
            let QParams {
                lambda,
                gamma,
                alpha,
            } = self.params;
            let i0 = x0 * self.table.n_actions + a0;
            let v1 = self.table.value(x1);
            let v0 = self.table.value(x0);
            let e_prime = r + gamma * v1 - self.table.q[i0];
            let e = r + gamma * v1 - v0;
            for (q, tr) in self.table.q.iter_mut().zip(self.traces.iter_mut()) {
                *tr *= gamma * lambda;
                *q += alpha * c * *tr * e;
            }
            self.table.q[i0] += alpha * c * e_prime;
            self.table.mark(i0);
            self.traces[i0] += 1.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::dense::DenseQLambda;
    use super::*;
    use crate::codec::reader;

    const P: QParams = QParams {
        lambda: 0.8,
        gamma: 0.7,
        alpha: 0.2,
    };

    #[test]
    fn one_update_by_hand() {
        // 2 states × 2 actions. Start from a table with known values and one trace.
        let mut l = QLambda::new(2, 2, P, 0.0);
        // Step 1: (x0=0, a0=1) → r = −1, x1 = 1, c = 0.5 on an all-zero table:
        // V(1) = 0, V(0) = 0, e' = −1, e = −1; no traces yet;
        // Q(0,1) = 0 + 0.2·0.5·(−1) = −0.1; Tr(0,1) = 1.
        l.update(0, 1, -1.0, 1, 0.5);
        assert_eq!(l.table.q, [0.0, -0.1, 0.0, 0.0]);
        assert_eq!(l.traces(), [(1, 1.0)]);
        // Step 2: (x0=1, a0=0) → r = −3, x1 = 0, c = 1.
        // V(0) = max(0, −0.1) = 0, V(1) = 0, Q(1,0) = 0.
        // e' = −3 + 0.7·0 − 0 = −3, e = −3 + 0 − 0 = −3.
        // Tr(0,1) = 0.56 → Q(0,1) = −0.1 + 0.2·1·0.56·(−3) = −0.436.
        // Q(1,0) = 0 + 0.2·(−3) = −0.6; Tr(1,0) = 1.
        l.update(1, 0, -3.0, 0, 1.0);
        let want = [0.0, -0.1 + 0.2 * 0.56 * -3.0, -0.6, 0.0];
        for (g, w) in l.table.q.iter().zip(want) {
            assert!((g - w).abs() < 1e-15, "{:?} vs {want:?}", l.table.q);
        }
        assert!((l.table.q[1] - -0.436).abs() < 1e-12);
        assert_eq!(l.traces().len(), 2);
        assert!((l.traces()[0].1 - 0.56).abs() < 1e-15);
        // Step 3: (x0=0, a0=0) → r = 0, x1 = 1, c = 1.
        // V(1) = max(−0.6, 0) = 0, V(0) = max(0, −0.436) = 0, Q(0,0) = 0: e' = 0, e = 0.
        // Traces decay to 0.3136 and 0.56, Q unchanged; Tr(0,0) = 1.
        let before = l.table.q.clone();
        l.update(0, 0, 0.0, 1, 1.0);
        assert_eq!(l.table.q, before);
        assert_eq!(l.table.null_share(), 1.0 / 4.0);
        let mut tr: Vec<_> = l.traces().to_vec();
        tr.sort_by_key(|t| t.0);
        assert_eq!(tr[0], (0, 1.0));
        assert!((tr[1].1 - 0.56 * 0.56).abs() < 1e-15 && (tr[2].1 - 0.56).abs() < 1e-15);
    }

    #[test]
    fn terminal_update_bootstraps_from_zero() {
        let mut l = QLambda::new(2, 2, P, 0.0);
        l.update(0, 1, -1.0, 1, 1.0); // Q(0,1) = −0.2
        l.update(1, 0, -3.0, 0, 1.0); // Q(1,0) = −0.6, Q(0,1) = −0.2 − 0.2·0.56·3
        let (q01, q10) = (l.table.q[1], l.table.q[2]);
        // Terminal from (0, 0), r = −7, c = 0.5: V(x_{t+1}) = 0, V(0) = max(0, q01) = 0,
        // e' = e = −7; rate 0.1.
        l.update_terminal(0, 0, -7.0, 0.5);
        assert!((l.table.q[0] - 0.1 * -7.0).abs() < 1e-15);
        assert!((l.table.q[1] - (q01 + 0.1 * 0.56 * 0.56 * -7.0)).abs() < 1e-15);
        assert!((l.table.q[2] - (q10 + 0.1 * 0.56 * -7.0)).abs() < 1e-15);
    }

    #[test]
    fn repeated_pair_accumulates_its_trace() {
        let mut l = QLambda::new(1, 1, P, 0.0);
        l.update(0, 0, -1.0, 0, 1.0);
        l.update(0, 0, -1.0, 0, 1.0);
        assert_eq!(l.traces().len(), 1);
        assert!((l.traces()[0].1 - 1.56).abs() < 1e-15);
        // Q after 1: −0.2. Update 2: V = −0.2, e' = −1 − 0.14 + 0.2 = −0.94, e = −1 − 0.14 + 0.2
        // = −0.94; trace part 0.2·0.56·(−0.94), direct part 0.2·(−0.94).
        let want = -0.2 + 0.2 * 0.56 * -0.94 + 0.2 * -0.94;
        assert!((l.table.q[0] - want).abs() < 1e-15);
    }

    /// Plain one-step Q-learning: Q(x,a) += α c (r + γ max Q(x') − Q(x,a)), for the transition
    /// (x, a, r, x').
    fn q_learning(
        q: &mut [f64],
        na: usize,
        (x0, a0, r, x1): (usize, usize, f64, usize),
        c: f64,
        p: QParams,
    ) {
        let v1 = q[x1 * na..(x1 + 1) * na]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        q[x0 * na + a0] += p.alpha * c * (r + p.gamma * v1 - q[x0 * na + a0]);
    }

    #[test]
    fn lambda_zero_is_one_step_q_learning() {
        let p = QParams {
            lambda: 0.0,
            gamma: 0.9,
            alpha: 0.3,
        };
        let (ns, na) = (6, 3);
        let mut l = QLambda::new(ns, na, p, 1e-4);
        let mut q = vec![0.0; ns * na];
        let mut rng = rng::seeded(3);
        for _ in 0..5000 {
            let x0 = rng::below(&mut rng, ns);
            let a0 = rng::below(&mut rng, na);
            let x1 = rng::below(&mut rng, ns);
            let r = -(rng::below(&mut rng, 4) as f64);
            let c = rng::unit(&mut rng);
            l.update(x0, a0, r, x1, c);
            q_learning(&mut q, na, (x0, a0, r, x1), c, p);
            assert!(l.traces().len() <= 1);
        }
        for (a, b) in l.table.q.iter().zip(&q) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn sparse_equals_dense_over_10000_random_steps() {
        // Cut-off 0: the sparse list keeps every non-zero trace, so it must equal the dense
        // reference (to 1e-12; in fact bit for bit). Includes trace clearing at c = 0.
        for (params, (ns, na)) in [
            (QParams::OBSTACLE_AVOIDANCE, (13, 7)),
            (QParams::TARGET_FOLLOWING, (11, 11)),
            (
                QParams {
                    lambda: 0.95,
                    gamma: 0.99,
                    alpha: 0.5,
                },
                (5, 4),
            ),
        ] {
            let mut sparse = QLambda::new(ns, na, params, 0.0);
            let mut dense = DenseQLambda::new(ns, na, params);
            let mut rng = rng::seeded(11);
            let mut x = 0;
            for step in 0..10_000 {
                let a = rng::below(&mut rng, na);
                let x1 = (x + rng::below(&mut rng, 3)) % ns;
                let r = [0.0, -1.0, -3.0, -5.0][rng::below(&mut rng, 4)];
                if rng::below(&mut rng, 50) == 0 {
                    sparse.clear_traces();
                    dense.clear_traces();
                } else {
                    let c = if step % 7 == 0 {
                        1.0
                    } else {
                        rng::unit(&mut rng)
                    };
                    sparse.update(x, a, r, x1, c);
                    dense.update(x, a, r, x1, c);
                }
                x = x1;
            }
            let worst = sparse
                .table
                .q
                .iter()
                .zip(&dense.table.q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst <= 1e-12, "max |sparse − dense| = {worst}");
            assert_eq!(sparse.table.updated, dense.table.updated);
            assert!(sparse.table.q.iter().any(|&v| v != 0.0));
        }
    }

    #[test]
    fn default_cutoff_bounds_the_trace_list() {
        for params in [QParams::OBSTACLE_AVOIDANCE, QParams::TARGET_FOLLOWING] {
            let mut l = QLambda::new(143, 25, params, 1e-4);
            let mut rng = rng::seeded(5);
            let bound = (1e-4f64.ln() / (params.gamma * params.lambda).ln()).ceil() as usize + 1;
            for _ in 0..2000 {
                let x0 = rng::below(&mut rng, 143);
                let a0 = rng::below(&mut rng, 25);
                l.update(x0, a0, -1.0, rng::below(&mut rng, 143), 1.0);
                assert!(l.traces().len() <= bound, "{} > {bound}", l.traces().len());
                assert!(l.traces().iter().all(|&(_, t)| t > 1e-4));
            }
        }
    }

    #[test]
    fn ties_are_broken_at_random_and_reproducibly() {
        let t = QTable::new(1, 5);
        let picks = |seed| {
            let mut rng = rng::seeded(seed);
            (0..50).map(|_| t.greedy(0, &mut rng)).collect::<Vec<_>>()
        };
        let a = picks(1);
        assert_eq!(a, picks(1));
        assert_ne!(a, picks(2));
        for act in 0..5 {
            assert!(a.contains(&act));
        }
        // A unique maximum is always chosen.
        let t = QTable::from_parts(1, 3, vec![-1.0, -0.5, -2.0], vec![true; 3]).unwrap();
        let mut rng = rng::seeded(1);
        assert!((0..20).all(|_| t.greedy(0, &mut rng) == 1));
        // ε = 1: uniformly random actions, the maximum is not always chosen.
        let picks: Vec<_> = (0..60).map(|_| t.choose(0, 1.0, &mut rng)).collect();
        assert!(picks.contains(&0) && picks.contains(&2));
    }

    #[test]
    fn untried_actions_take_the_untried_value_in_the_greedy_choice() {
        // tried: a0 = -3, a2 = -1; untried a1, a3 (Q 0)
        let t = QTable::from_parts(
            1,
            4,
            vec![-3.0, 0.0, -1.0, 0.0],
            vec![true, false, true, false],
        )
        .unwrap();
        let mut rng = rng::seeded(3);
        // 0: the untried ones win (ties between them at random), as greedy
        let mut a = rng::seeded(3);
        for _ in 0..20 {
            assert_eq!(t.greedy_untried(0, 0.0, &mut rng), t.greedy(0, &mut a));
        }
        // -10: the best tried action
        assert!((0..20).all(|_| t.greedy_untried(0, -10.0, &mut rng) == 2));
        // -2: untried beat a0 but not a2
        assert!((0..20).all(|_| t.greedy_untried(0, -2.0, &mut rng) == 2));
        // -0.5: the untried ones again, both drawn
        let picks: Vec<_> = (0..40)
            .map(|_| t.greedy_untried(0, -0.5, &mut rng))
            .collect();
        assert!(
            picks.iter().all(|&p| p == 1 || p == 3) && picks.contains(&1) && picks.contains(&3)
        );
    }

    /// A deterministic chain 0 – 1 – … – 5: actions 0 = left, 1 = right; reward −1 per step,
    /// 0 on reaching the goal 5, which restarts at 0. The optimal policy is "right" everywhere.
    #[test]
    fn chain_mdp_converges_to_the_optimal_policy() {
        const N: usize = 6;
        for params in [
            QParams {
                lambda: 0.8,
                gamma: 0.9,
                alpha: 0.2,
            },
            QParams {
                lambda: 0.0,
                gamma: 0.9,
                alpha: 0.2,
            },
        ] {
            let mut l = QLambda::new(N, 2, params, 1e-4);
            let mut rng = rng::seeded(9);
            let mut x = 0;
            for step in 0..20_000 {
                // Explore for the first half; then act greedily, where Peng's Q(λ) (which
                // mixes the behavior policy's returns into its targets while λ > 0) is on
                // policy and its fixed point is Q*.
                let epsilon = if step < 10_000 { 0.2 } else { 0.0 };
                let a = l.table.choose(x, epsilon, &mut rng);
                let x1 = if a == 1 { x + 1 } else { x.saturating_sub(1) };
                let (r, next) = if x1 == N - 1 { (0.0, 0) } else { (-1.0, x1) };
                l.update(x, a, r, x1, 1.0);
                if x1 == N - 1 {
                    // Episode ends: the goal is absorbing with V = 0; restart.
                    l.clear_traces();
                }
                x = next;
            }
            for s in 0..N - 1 {
                let row = l.table.row(s);
                assert!(row[1] > row[0], "state {s}: {row:?} with {params:?}");
            }
            // Known optimal values: Q*(s, right) = −(1 + γ + … + γ^(n−2)) for n moves to go
            // (the move into the goal pays 0).
            let gamma: f64 = params.gamma;
            for s in 0..N - 1 {
                let steps = N - 1 - s; // moves to reach the goal
                let want: f64 = -(0..steps - 1).map(|k| gamma.powi(k as i32)).sum::<f64>();
                assert!(
                    (l.table.row(s)[1] - want).abs() < 0.05,
                    "Q({s}, right) = {} vs {want}",
                    l.table.row(s)[1]
                );
            }
        }
    }

    #[test]
    fn state_round_trip() {
        let mut l = QLambda::new(3, 2, P, 1e-4);
        l.update(0, 1, -1.0, 2, 1.0);
        l.update(2, 0, -3.0, 1, 0.5);
        let mut e = Writer::default();
        l.encode(&mut e);
        let mut m = QLambda::new(3, 2, P, 1e-4);
        m.decode_into(&mut reader(&e.bytes)).unwrap();
        assert_eq!(l, m);
        assert!(m
            .decode_into(&mut reader(&e.bytes[..e.bytes.len() - 1]))
            .is_err());
        let mut wrong = QLambda::new(2, 3, P, 1e-4);
        assert!(wrong.decode_into(&mut reader(&e.bytes)).is_err());
    }
}
