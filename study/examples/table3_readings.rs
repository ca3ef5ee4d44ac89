//! What makes each of the twelve Table 3 indexes what it is (issue 25), in-process against the
//! pure libraries (the loop of `mission_study`, bit-identical to the FMU path), for the seeds of
//! `uris experiment` (hybrid 1–4, competitive 5–8 by default).
//!
//! ```text
//! cargo run --release --example table3_readings -- [--preset paper|mission]
//!     [--iterations N] [--window W] [--episodes E] [--quiet]
//! ```
//!
//! Hybrid episodes have seeds 1..=E, competitive ones E+1..=2E. A closing `SUMMARY` line per
//! coordinator compares them (the paper's central claim): target following's number of
//! iterations and Null Q, the target in view, and the episodes with the target in view at least
//! half the window and meeting the mission's goals, each with its 95 % Wilson interval;
//! `--quiet` prints only those lines.
//!
//! Per learner and episode it prints:
//! - the table: states ever observed (whatever the learner's control level), states with an
//!   updated entry, entries never updated, entries updated but still exactly 0, entries at 0;
//! - the activity: iterations with activation > 0, with control level > 0 (an update of its
//!   table follows each), with the highest control level of its plane, and the mean control
//!   level, in % of the episode;
//! - the reward: over the active iterations of the last W, over all iterations of the last W,
//!   and the controller's average of the last 500 active rewards at the end (Figures 10–11);
//! - for target following, in the last W iterations: iterations with the target in view, with
//!   obstacle avoidance fully active (activation 1) while it is, and with TF's control level > 0.

use fmu_controller::{Controller, Preset};
use fmu_vehicle::{Scenario, Vehicle, VehicleConfig};

const NAMES: [&str; 4] = ["oa_h", "oa_v", "tf_h", "tf_v"];

#[derive(Default, Clone)]
struct Learner {
    observed: Vec<bool>,
    visits: Vec<u64>,
    /// Active rewarded iterations of the window whose reward is the loss of the target.
    win_lost: u64,
    act: u64,
    cl: u64,
    top: u64,
    cl_sum: f64,
    win_active_reward: (f64, u64),
    win_all_reward: (f64, u64),
    final_avg: f64,
    states_updated: usize,
    never: usize,
    zero_written: usize,
    zero: usize,
    entries: usize,
}

struct Episode {
    seed: i32,
    coordination: i32,
    learners: Vec<Learner>,
    visible_win: u64,
    visible_oa_full_win: u64,
    tf_cl_win: u64,
    visible_all: u64,
    collisions_win: u64,
}

fn episode(preset: &Preset, seed: i32, coordination: i32, n: u64, window: u64) -> Episode {
    let mut config = preset.config().expect("preset");
    config.seed = i64::from(seed) as u64;
    fmu_controller::params::set(&mut config, "coordination", f64::from(coordination))
        .expect("coordination");
    let defs = config.defs;
    let mut c = Controller::new(config).expect("controller");
    let vc = VehicleConfig {
        seed,
        ..VehicleConfig::default()
    };
    let mut v = Vehicle::new(vc, Scenario::default_shared(), 0.0).expect("vehicle");
    let mut ls: Vec<Learner> = defs
        .iter()
        .map(|d| Learner {
            observed: vec![false; d.n_states()],
            visits: vec![0; d.n_states()],
            ..Learner::default()
        })
        .collect();
    let (mut visible_win, mut visible_oa_full_win, mut tf_cl_win, mut visible_all) = (0, 0, 0, 0);
    let start = n.saturating_sub(window);
    let mut prev_cl = [0.0; 4];
    let mut collisions_win = 0u64;
    for k in 0..n {
        let s = uris_study::wiring::controller_sensors(v.sensors());
        let mut lost = [false; 4];
        for (i, d) in defs.iter().enumerate() {
            let obs = d.observe(&s);
            lost[i] = obs.lost;
            if !obs.lost {
                ls[i].observed[obs.state] = true;
                ls[i].visits[obs.state] += 1;
            }
        }
        let o = c.step(&s);
        let planes = [
            (o.cl_h, o.guard_cl[0]),
            (o.cl_v, o.guard_cl[1]),
            (o.cl_h, o.guard_cl[0]),
            (o.cl_v, o.guard_cl[1]),
        ];
        let act = [o.act_h[0], o.act_v[0], o.act_h[1], o.act_v[1]];
        for i in 0..4 {
            let (cl, guard) = planes[i];
            let b = if i < 2 { 0 } else { 1 };
            let mine = cl[b];
            let l = &mut ls[i];
            l.act += u64::from(act[i] > 0.0);
            l.cl += u64::from(mine > 0.0);
            let others = cl
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != b)
                .map(|(_, c)| *c)
                .fold(guard, f64::max);
            l.top += u64::from(mine > 0.0 && mine >= others);
            l.cl_sum += mine;
            if k >= start {
                let r = o.learners[i].reward;
                l.win_all_reward.0 += r;
                l.win_all_reward.1 += 1;
                if prev_cl[i] > 0.0 {
                    l.win_active_reward.0 += r;
                    l.win_active_reward.1 += 1;
                    l.win_lost += u64::from(lost[i]);
                }
            }
            prev_cl[i] = mine;
        }
        visible_all += u64::from(s.target_visible);
        if k >= start && s.target_visible {
            visible_win += 1;
            visible_oa_full_win += u64::from(o.act_h[0] >= 1.0);
            tf_cl_win += u64::from(o.cl_h[1] > 0.0);
        }
        v.set_setpoints(uris_study::wiring::vehicle_setpoints(&o));
        let before = v.collisions();
        v.step(k as f64, 1.0).expect("vehicle step");
        if k >= start {
            collisions_win += u64::from(v.collisions() - before);
        }
    }
    let tables = c.tables();
    for (i, l) in ls.iter_mut().enumerate() {
        let t = tables[i];
        l.entries = t.q.len();
        l.never = t.updated.iter().filter(|u| !**u).count();
        l.zero = t.q.iter().filter(|q| **q == 0.0).count();
        l.zero_written =
            t.q.iter()
                .zip(&t.updated)
                .filter(|(q, u)| **u && **q == 0.0)
                .count();
        l.states_updated = (0..t.n_states)
            .filter(|x| {
                t.updated[x * t.n_actions..(x + 1) * t.n_actions]
                    .iter()
                    .any(|u| *u)
            })
            .count();
        l.final_avg = o_avg(&c, i);
    }
    Episode {
        seed,
        coordination,
        learners: ls,
        visible_win,
        visible_oa_full_win,
        tf_cl_win,
        visible_all,
        collisions_win,
    }
}

fn o_avg(c: &Controller, i: usize) -> f64 {
    c.learners()[i].stats.average_reward()
}

fn main() {
    let mut preset = "paper".to_string();
    let mut quiet = false;
    let (mut n, mut window, mut episodes) = (100_000u64, 10_000u64, 4i32);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--quiet" {
            quiet = true;
            continue;
        }
        let v = it.next().expect("a value");
        match a.as_str() {
            "--preset" => preset = v,
            "--iterations" => n = v.parse().expect("N"),
            "--window" => window = v.parse().expect("W"),
            "--episodes" => episodes = v.parse().expect("E"),
            _ => panic!("unknown argument {a}"),
        }
    }
    let preset = Preset::named(&preset).expect("preset");
    let jobs: Vec<(i32, i32)> = (0..2)
        .flat_map(|c| (0..episodes).map(move |e| (1 + c * episodes + e, c)))
        .collect();
    let results = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..std::thread::available_parallelism().map_or(2, |n| n.get()) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&(seed, c)) = jobs.get(k) else { break };
                let e = episode(preset, seed, c, n, window);
                results.lock().unwrap().push(e);
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|e| e.seed);
    let pct = |a: u64| 100.0 * a as f64 / n as f64;
    for e in results.iter().filter(|_| !quiet) {
        println!(
            "== seed {} {} | target in view {:.1} % of the episode; last {window}: in view {}, \
             OA-h fully active while in view {}, TF cl > 0 {}",
            e.seed,
            ["hybrid", "competitive"][e.coordination as usize],
            pct(e.visible_all),
            e.visible_win,
            e.visible_oa_full_win,
            e.tf_cl_win
        );
        for (i, l) in e.learners.iter().enumerate() {
            let mean = |(s, c): (f64, u64)| if c == 0 { f64::NAN } else { s / c as f64 };
            println!(
                "  {}: states observed {}/{} updated {} | entries {} never {} ({:.1} %) \
                 written-zero {} zero {} ({:.1} %) | act>0 {:.1} % cl>0 {:.1} % top {:.1} % \
                 mean cl {:.1} % | reward active-window {:.3} (n {}, {} of them the loss) \
                 all-window {:.3} final500 {:.3}",
                NAMES[i],
                l.observed.iter().filter(|o| **o).count(),
                l.observed.len(),
                l.states_updated,
                l.entries,
                l.never,
                100.0 * l.never as f64 / l.entries as f64,
                l.zero_written,
                l.zero,
                100.0 * l.zero as f64 / l.entries as f64,
                pct(l.act),
                pct(l.cl),
                pct(l.top),
                100.0 * l.cl_sum / n as f64,
                mean(l.win_active_reward),
                l.win_active_reward.1,
                l.win_lost,
                mean(l.win_all_reward),
                l.final_avg,
            );
            if l.visits.len() <= 13 && !quiet {
                println!("    visits per state: {:?}", l.visits);
            }
        }
    }
    // The paper's central claim, hybrid against competitive, over the episodes of each.
    for c in 0..2 {
        let of_c: Vec<&Episode> = results.iter().filter(|e| e.coordination == c).collect();
        let n_c = of_c.len();
        let ms = |f: &dyn Fn(&Episode) -> f64| {
            let v: Vec<f64> = of_c.iter().map(|e| f(e)).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>()
                / (v.len().max(2) - 1) as f64)
                .sqrt();
            format!("{m:.1} ± {sd:.1}")
        };
        let rate = |k: usize| {
            let (lo, hi) = uris_study::worlds::wilson(k, n_c);
            format!(
                "{k} of {n_c} (95 % Wilson {:.1}–{:.1} %)",
                100.0 * lo,
                100.0 * hi
            )
        };
        let goals = of_c
            .iter()
            .filter(|e| 10 * e.visible_win >= 9 * window && e.collisions_win == 0)
            .count();
        let half = of_c.iter().filter(|e| 2 * e.visible_win >= window).count();
        println!(
            "SUMMARY {}: n = {n_c}; TF-h number of iter. {} %, TF-v {} %; TF-h null Q {} %, \
             TF-v {} %; OA-h number of iter. {} %; target in view (window) {} %; \
             in view >= 50 % of the window: {}; both goals (>= 90 %, no collision): {}",
            ["hybrid", "competitive"][c as usize],
            ms(&|e| pct(e.learners[2].cl)),
            ms(&|e| pct(e.learners[3].cl)),
            ms(&|e| 100.0 * e.learners[2].never as f64 / e.learners[2].entries as f64),
            ms(&|e| 100.0 * e.learners[3].never as f64 / e.learners[3].entries as f64),
            ms(&|e| pct(e.learners[0].cl)),
            ms(&|e| 100.0 * e.visible_win as f64 / window as f64),
            rate(half),
            rate(goals),
        );
    }
}
