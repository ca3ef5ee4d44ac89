//! Small statistics over recorded series: mean ± standard deviation across episodes, the
//! convergence window of a learner, per-block aggregation of mission indexes and point-wise
//! averaging of curves.
//!
//! Every function is pure and works on plain slices, one value per iteration.

use std::ops::Range;

use serde::Serialize;

/// Mean and sample standard deviation (n − 1 in the denominator) of a set of values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanSd {
    pub mean: f64,
    /// Sample standard deviation; 0 when there is a single value.
    pub sd: f64,
    /// Number of values the statistics were computed from.
    pub n: usize,
}

/// Mean ± sample standard deviation of `values`, skipping non-finite ones; `None` if none is left.
#[must_use]
pub fn mean_sd(values: &[f64]) -> Option<MeanSd> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let n = finite.len();
    if n == 0 {
        return None;
    }
    let mean = finite.iter().sum::<f64>() / n as f64;
    let sd = if n < 2 {
        0.0
    } else {
        let ss: f64 = finite.iter().map(|v| (v - mean) * (v - mean)).sum();
        (ss / (n - 1) as f64).sqrt()
    };
    Some(MeanSd { mean, sd, n })
}

/// Mean of `values[i]` over the indices `i` of `range` where `mask[i]` holds; `None` when the mask
/// selects nothing there.
#[must_use]
pub fn masked_mean(values: &[f64], mask: &[bool], range: Range<usize>) -> Option<f64> {
    let end = range.end.min(values.len()).min(mask.len());
    let mut sum = 0.0;
    let mut count = 0usize;
    for i in range.start.min(end)..end {
        if mask[i] {
            sum += values[i];
            count += 1;
        }
    }
    (count > 0).then(|| sum / count as f64)
}

/// The convergence window: the last `window` iterations of a series of `len` (all of it if shorter).
#[must_use]
pub fn last_window(len: usize, window: usize) -> Range<usize> {
    len.saturating_sub(window)..len
}

/// A learner's reward "at convergence": the mean of its rewards over the iterations in the last
/// `window` iterations in which it was active (`active[i]`). `None` if it was never active there.
#[must_use]
pub fn convergence_reward(reward: &[f64], active: &[bool], window: usize) -> Option<f64> {
    masked_mean(
        reward,
        active,
        last_window(reward.len().min(active.len()), window),
    )
}

/// Consecutive blocks of `block` iterations covering `0..len`; a shorter last block is kept only
/// if it holds at least half a block (so that its indexes are comparable with the others).
#[must_use]
pub fn blocks(len: usize, block: usize) -> Vec<Range<usize>> {
    assert!(block > 0, "block length must be positive");
    let mut out = Vec::new();
    let mut start = 0;
    while start < len {
        let end = (start + block).min(len);
        if end - start == block || 2 * (end - start) >= block {
            out.push(start..end);
        }
        start = end;
    }
    out
}

/// Mission indexes of one block of iterations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissionBlock {
    /// First iteration of the block (0-based).
    pub start: usize,
    /// Number of iterations in the block.
    pub iterations: usize,
    /// New collisions in the block.
    pub collisions: i64,
    /// New collisions per 1000 iterations.
    pub collisions_per_1000: f64,
    /// Share (0..1) of the block's iterations with the target in view.
    pub visible_share: f64,
    /// Mean distance (m) of the target from the desired position over the visible iterations;
    /// `None` when the target was never in view in the block.
    pub mean_distance: Option<f64>,
}

/// Aggregates the mission series per block. `collisions` is the vehicle's cumulative collision
/// counter after each iteration (its value before the first iteration is `collisions_before`),
/// `visible` the target-in-view flag and `distance` the distance to the desired position (only
/// read where visible).
#[must_use]
pub fn mission_blocks(
    collisions: &[f64],
    collisions_before: f64,
    visible: &[bool],
    distance: &[f64],
    block: usize,
) -> Vec<MissionBlock> {
    let len = collisions.len().min(visible.len()).min(distance.len());
    blocks(len, block)
        .into_iter()
        .map(|r| {
            let before = if r.start == 0 {
                collisions_before
            } else {
                collisions[r.start - 1]
            };
            let new = (collisions[r.end - 1] - before).round() as i64;
            let n = r.len();
            let seen = visible[r.clone()].iter().filter(|v| **v).count();
            MissionBlock {
                start: r.start,
                iterations: n,
                collisions: new,
                collisions_per_1000: new as f64 * 1000.0 / n as f64,
                visible_share: seen as f64 / n as f64,
                mean_distance: masked_mean(distance, visible, r),
            }
        })
        .collect()
}

/// Point-wise mean and sample standard deviation of several curves sampled at the same points
/// (truncated to the shortest). Non-finite points are skipped; a point with no finite value is NaN.
#[must_use]
pub fn mean_curve(curves: &[&[f64]]) -> (Vec<f64>, Vec<f64>) {
    let len = curves.iter().map(|c| c.len()).min().unwrap_or(0);
    let mut mean = Vec::with_capacity(len);
    let mut sd = Vec::with_capacity(len);
    let mut column = Vec::with_capacity(curves.len());
    for i in 0..len {
        column.clear();
        column.extend(curves.iter().map(|c| c[i]));
        match mean_sd(&column) {
            Some(s) => {
                mean.push(s.mean);
                sd.push(s.sd);
            }
            None => {
                mean.push(f64::NAN);
                sd.push(f64::NAN);
            }
        }
    }
    (mean, sd)
}

/// Every `stride`-th value: indices `stride−1, 2·stride−1, …` (the value at the end of each stride).
#[must_use]
pub fn decimate(values: &[f64], stride: usize) -> Vec<f64> {
    assert!(stride > 0, "stride must be positive");
    values
        .iter()
        .skip(stride - 1)
        .step_by(stride)
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn mean_sd_by_hand() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sum of squares 32, sample variance 32/7.
        let s = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert!(close(s.mean, 5.0));
        assert!(close(s.sd, (32.0f64 / 7.0).sqrt()));
        assert_eq!(s.n, 8);
        let one = mean_sd(&[-0.35]).unwrap();
        assert_eq!((one.mean, one.sd, one.n), (-0.35, 0.0, 1));
        assert_eq!(mean_sd(&[]), None);
        // Non-finite values are skipped, not propagated.
        let s = mean_sd(&[1.0, f64::NAN, 3.0]).unwrap();
        assert!(close(s.mean, 2.0) && close(s.sd, 2f64.sqrt()) && s.n == 2);
        assert_eq!(mean_sd(&[f64::NAN]), None);
    }

    #[test]
    fn convergence_window_uses_only_active_iterations_at_the_end() {
        let reward = [-3.0, -3.0, -1.0, 0.0, -1.0, -7.0, 0.0, -1.0];
        let active = [true, true, true, false, true, false, true, true];
        // Last 4: indices 4..8, active 4, 6, 7 -> (-1 + 0 - 1) / 3.
        assert!(close(
            convergence_reward(&reward, &active, 4).unwrap(),
            -2.0 / 3.0
        ));
        // Window longer than the series: all active ones: (-3 -3 -1 -1 +0 -1) / 6.
        assert!(close(
            convergence_reward(&reward, &active, 100).unwrap(),
            -9.0 / 6.0
        ));
        // Never active in the window.
        assert_eq!(convergence_reward(&reward, &[false; 8], 4), None);
        assert_eq!(last_window(10, 3), 7..10);
        assert_eq!(last_window(2, 3), 0..2);
    }

    #[test]
    fn blocks_cover_the_series_and_drop_a_short_tail() {
        assert_eq!(blocks(10, 5), vec![0..5, 5..10]);
        assert_eq!(blocks(12, 5), vec![0..5, 5..10]); // tail of 2 < 2.5 dropped
        assert_eq!(blocks(13, 5), vec![0..5, 5..10, 10..13]); // tail of 3 kept
        assert_eq!(blocks(3, 5), vec![0..3]);
        assert_eq!(blocks(0, 5), Vec::<Range<usize>>::new());
    }

    #[test]
    fn mission_blocks_by_hand() {
        // Cumulative collisions: one in block 0 (at index 1), two in block 1, none in block 2.
        let collisions = [0.0, 1.0, 1.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0];
        let visible = [false, true, true, true, true, false, true, true, true];
        let distance = [99.0, 1.0, 2.0, 3.0, 5.0, 99.0, 0.5, 0.5, 2.0];
        let b = mission_blocks(&collisions, 0.0, &visible, &distance, 3);
        assert_eq!(b.len(), 3);
        assert_eq!((b[0].start, b[0].iterations, b[0].collisions), (0, 3, 1));
        assert!(close(b[0].collisions_per_1000, 1000.0 / 3.0));
        assert!(close(b[0].visible_share, 2.0 / 3.0));
        assert!(close(b[0].mean_distance.unwrap(), 1.5));
        assert_eq!(b[1].collisions, 2);
        assert!(close(b[1].mean_distance.unwrap(), 4.0));
        assert_eq!(b[2].collisions, 0);
        assert!(close(b[2].visible_share, 1.0));
        assert!(close(b[2].mean_distance.unwrap(), 1.0));
        // A counter that was already at 2 before the first iteration.
        let b = mission_blocks(&[2.0, 2.0], 2.0, &[false, false], &[0.0, 0.0], 2);
        assert_eq!(b[0].collisions, 0);
        assert_eq!(b[0].mean_distance, None);
        assert_eq!(b[0].visible_share, 0.0);
    }

    #[test]
    fn curves_average_point_wise_and_decimate_keeps_the_last_point() {
        let a = [1.0, 2.0, 3.0];
        let b = [3.0, 2.0, f64::NAN, 9.0];
        let (m, s) = mean_curve(&[&a, &b]);
        assert_eq!(m.len(), 3);
        assert!(close(m[0], 2.0) && close(s[0], 2f64.sqrt()));
        assert!(close(m[1], 2.0) && close(s[1], 0.0));
        assert!(close(m[2], 3.0) && close(s[2], 0.0));
        assert_eq!(
            decimate(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], 3),
            vec![3.0, 6.0]
        );
        assert_eq!(decimate(&[1.0, 2.0, 3.0], 1), vec![1.0, 2.0, 3.0]);
    }
}
