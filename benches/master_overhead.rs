//! The master's own cost per communication step (not a test): the demo C FMU of the tests
//! (`tests/data/demo_fmu.c`: a doStep of a few assignments), every output read after every step
//! and recorded, for `steps` steps of 1 s. What is left per step is the master's: the FMI calls
//! through the function table, the sample of every output, the summary statistics and the
//! record. Each case is run `repeat` times, alternating; the median and the fastest are
//! printed, in µs per step.
//!
//!     cargo bench --bench master_overhead [-- steps [repeat [case]]]
//!
//! Cases: one FMU recorded in memory (`keep_series`, no files: the overhead of the loop), the
//! same writing `episode_1.csv` (plus the number formatting and the file), and two demo FMUs
//! with a connection (`y` → `u`, Gauss-Seidel: a set of the input per step as well).

#[path = "../tests/master_support/mod.rs"]
mod master_support;

use std::path::Path;
use std::time::Instant;

use uris::algorithm::{run_system, RunConfig, SystemSource};

fn config(system: &Path, steps: u64, output: Option<&Path>) -> RunConfig {
    RunConfig {
        start_time: Some(0.0),
        stop_time: Some(steps as f64),
        step: Some(1.0),
        episodes: 1,
        decimate: 1,
        keep_series: output.is_none(),
        output: output.map(Path::to_owned),
        ..RunConfig::new(SystemSource::Path(system.to_owned()))
    }
}

fn main() {
    let mut args = std::env::args().skip(1).filter(|a| a != "--bench");
    let steps: u64 = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let repeat: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(5);
    // Only this case (1, 2, 3), e.g. under a profiler.
    let only: Option<usize> = args.next().and_then(|s| s.parse().ok());
    let dir = master_support::scratch("bench-master");
    let one = master_support::demo_fmu(dir.path(), "demo");
    let pair = master_support::demo_pair(dir.path(), "pair.ssd", "dst", &[]);
    let csv_dir = dir.path().join("out");
    let cases: [(&str, RunConfig); 3] = [
        (
            "1 FMU, every output recorded in memory",
            config(&one, steps, None),
        ),
        (
            "1 FMU, every output written to CSV",
            config(&one, steps, Some(&csv_dir)),
        ),
        (
            "2 FMUs connected, every output in memory",
            config(&pair, steps, None),
        ),
    ];
    let mut times = vec![Vec::new(); cases.len()];
    for _ in 0..repeat.max(1) {
        for (i, (_, cfg)) in cases.iter().enumerate() {
            if only.is_some_and(|k| k != i + 1) {
                continue;
            }
            let t = Instant::now();
            let result = run_system(cfg).expect("the demo run");
            let wall = t.elapsed().as_secs_f64();
            assert_eq!(result.steps, steps);
            times[i].push(wall);
        }
    }
    println!("{steps} steps of 1 s, {repeat} runs of each case (alternating):");
    for ((label, _), t) in cases.iter().zip(&mut times) {
        if t.is_empty() {
            continue;
        }
        t.sort_by(f64::total_cmp);
        let per = |s: f64| s / steps as f64 * 1e6;
        println!(
            "  {label}: median {:.3} µs/step, fastest {:.3} µs/step (whole run, with opening the FMUs)",
            per(t[t.len() / 2]),
            per(t[0])
        );
    }
}
