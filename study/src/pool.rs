//! The study's one runner of many episodes: a shared queue drained by worker threads (the
//! experiment, the ablation and the local sweep). Episodes are independent and deterministic, so
//! the order in which the workers take them changes no result.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The number of cores (at least 1).
#[must_use]
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// Runs `f` on every item on `workers` threads (at least one, at most one per item), the items
/// taken in order; returns the results in the items' order. A panic in `f` is the caller's: it
/// propagates when the workers are joined.
pub fn map<T: Sync, R: Send>(items: &[T], workers: usize, f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(items.len()));
    std::thread::scope(|scope| {
        for _ in 0..workers.clamp(1, items.len().max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(item) = items.get(i) else {
                    break;
                };
                let r = f(item);
                if let Ok(mut g) = results.lock() {
                    g.push((i, r));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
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
}
