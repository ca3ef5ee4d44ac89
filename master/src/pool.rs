//! The one runner of many independent jobs: a shared queue of indices drained by worker
//! threads. The master's episodes (`algorithm::runner`) and the study's experiments, ablations
//! and local sweeps all run on it. Jobs are taken in index order; the order in which they finish
//! changes no result, because each result comes back with its index.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// The number of cores (at least 1).
#[must_use]
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// Runs `job(i)` for `i` in `0..n` on `workers` threads (at least one, at most one per job) and
/// returns `(i, result)` sorted by `i`. Once `cancel` is set (by a job, or by anyone holding it)
/// no further job is started, so the results may then lack some indices. A panic in `job` is
/// the caller's: it propagates when the workers are joined.
pub fn run_indexed<R: Send>(
    n: usize,
    workers: usize,
    cancel: &AtomicBool,
    job: &(dyn Fn(usize) -> R + Sync),
) -> Vec<(usize, R)> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(n));
    std::thread::scope(|scope| {
        for _ in 0..workers.clamp(1, n.max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n || cancel.load(Ordering::Relaxed) {
                    break;
                }
                let r = job(i);
                if let Ok(mut g) = results.lock() {
                    g.push((i, r));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    results
}

/// Runs `f` on every item on `workers` threads and returns the results in the items' order.
pub fn map<T: Sync, R: Send>(items: &[T], workers: usize, f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
    let never = AtomicBool::new(false);
    run_indexed(items.len(), workers, &never, &|i| f(&items[i]))
        .into_iter()
        .map(|(_, r)| r)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_the_items_order_on_any_number_of_workers() {
        let items: Vec<u64> = (0..50).collect();
        for workers in [0, 1, 3, 64] {
            let out = map(&items, workers, &|&k| k * k);
            assert_eq!(out, items.iter().map(|k| k * k).collect::<Vec<_>>());
        }
        assert!(map(&[] as &[u8], 4, &|_| 0).is_empty());
    }

    #[test]
    fn a_cancelled_run_starts_no_further_job() {
        let cancel = AtomicBool::new(false);
        // One worker: jobs run in order, job 3 cancels, so 0..=3 ran and nothing after.
        let out = run_indexed(10, 1, &cancel, &|i| {
            if i == 3 {
                cancel.store(true, Ordering::Relaxed);
            }
            i
        });
        assert_eq!(out, (0..=3).map(|i| (i, i)).collect::<Vec<_>>());
        // Cancelled before the start: nothing runs.
        assert!(run_indexed(10, 4, &cancel, &|i| i).is_empty());
    }
}
