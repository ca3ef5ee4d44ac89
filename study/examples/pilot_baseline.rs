//! Feasibility baseline for the URIS mission: does the vehicle, with its sensors, in the default
//! scenario, allow the target to be kept in view at all?
//!
//! A hand-coded target-following pilot replaces the two learned target-following behaviors:
//!
//! ```text
//! yaw rate  r = clamp(K_R · atan2(Y, X), −1, 1)      (rad → normalized set-point)
//! surge     u = clamp(K_U · (X − 4), −1, 1)          (m)
//! heave     w = clamp(K_W · Z, −1, 1)                (m, + is down)
//! ```
//!
//! on the camera's body-frame target position (X, Y, Z), active (activation 1) while the target
//! is visible. Everything else is the controller's: target recovery
//! ([`fmu_controller::recovery::Recovery`], default configuration) with activation 1 − a_TF, and
//! the hybrid coordinator node(OA, node(pilot, recovery)) in each plane. Three set-ups, each one
//! episode of 100,000 iterations of 1 s on the default scenario (seed 1 by default), in-process
//! against the pure libraries (controller on the sensors at t, then the vehicle over
//! [t, t + 1]):
//!
//! - `pilot + recovery`: no obstacle avoidance at all;
//! - `pilot + recovery + learned OA`: the two obstacle-avoidance Q(λ) learners exactly as in the
//!   controller (Table 3's parameters, ε = 0, learning rate α·c_t, traces cleared at c = 0);
//! - `learned controller`: the complete [`fmu_controller::Controller`] for comparison.
//!
//! For each it prints the share of iterations with the target in view (whole episode and last
//! 10,000) and the collisions (whole episode and last 10,000).
//!
//! `cargo run --release --example pilot_baseline [iterations] [seed]` (defaults 100000 and 1;
//! the experiment gives its hybrid episode k seed k).

use std::sync::Arc;

use fmu_controller::coordination::{coordinate, Coordination, Response};
use fmu_controller::learners::LEARNERS;
use fmu_controller::qlambda::QLambda;
use fmu_controller::recovery::Recovery;
use fmu_controller::rng::{self, Rng};
use fmu_controller::{Config, Controller, Sensors};
use fmu_vehicle::{Scenario, Setpoints, Vehicle, VehicleConfig};

/// Normalized yaw rate per radian of bearing: full rate (0.5 rad/s) at 0.5 rad off the prow.
const K_R: f64 = 2.0;
/// Normalized surge per metre of range error.
const K_U: f64 = 0.5;
/// Normalized heave per metre of vertical offset.
const K_W: f64 = 0.5;
/// The final window (iterations) of the mission goal.
const WINDOW: usize = 10_000;

/// The pilot's set-points `(u, r)` and `w` for a visible target at body-frame `t`.
fn pilot(t: [f64; 3]) -> ([f64; 2], f64) {
    let [x, y, z] = t;
    let r = (K_R * y.atan2(x)).clamp(-1.0, 1.0);
    let u = (K_U * (x - 4.0)).clamp(-1.0, 1.0);
    let w = (K_W * z).clamp(-1.0, 1.0);
    ([u, r], w)
}

/// One obstacle-avoidance learner driven as the controller drives it.
struct OaLearner {
    def: usize,
    q: QLambda,
    /// (state, action, control level) of the action being applied.
    pending: Option<(usize, usize, f64)>,
}

impl OaLearner {
    fn new(def: usize, cfg: &Config) -> Self {
        let d = LEARNERS[def];
        Self {
            def,
            q: QLambda::new(
                d.n_states(),
                d.n_actions(),
                cfg.learners[def],
                cfg.trace_cutoff,
            ),
            pending: None,
        }
    }

    /// Learn from the sensors at the start of the step; return (action index, activation,
    /// state) for the coming step.
    fn decide(&mut self, s: &Sensors, rng: &mut Rng) -> (usize, f64, usize) {
        let obs = LEARNERS[self.def].observe(s);
        if let Some((x0, a0, c)) = self.pending.take() {
            if c > 0.0 {
                self.q.update(x0, a0, obs.reward, obs.state, c);
            } else {
                self.q.clear_traces();
            }
        }
        let a = self.q.table.choose(obs.state, 0.0, rng);
        (a, obs.activation, obs.state)
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Setup {
    PilotRecovery,
    PilotRecoveryOa,
    Learned,
}

impl Setup {
    fn name(self) -> &'static str {
        match self {
            Self::PilotRecovery => "pilot + recovery",
            Self::PilotRecoveryOa => "pilot + recovery + learned OA",
            Self::Learned => "learned controller",
        }
    }
}

struct Figures {
    visible: usize,
    visible_window: usize,
    collisions: u32,
    collisions_window: u32,
}

fn to_sensors(v: &Vehicle) -> Sensors {
    uris_study::wiring::controller_sensors(v.sensors())
}

fn run(setup: Setup, steps: usize, seed: i32) -> Result<Figures, String> {
    let mut vehicle = Vehicle::new(
        VehicleConfig {
            seed,
            ..VehicleConfig::default()
        },
        Arc::clone(&Scenario::default_shared()),
        0.0,
    )
    .map_err(|e| e.to_string())?;
    let cfg = Config {
        seed: u64::try_from(seed).map_err(|_| format!("seed must be ≥ 0, not {seed}"))?,
        ..Config::default()
    };
    let mut controller = Controller::new(cfg).map_err(|e| e.to_string())?;
    let mut recovery = Recovery::new(
        cfg.recovery_r,
        cfg.recovery_w,
        cfg.recovery_w_distance,
        Recovery::turn_iterations(cfg.recovery_r, cfg.recovery_r_angle),
        cfg.recovery_u,
    );
    let mut oa = [OaLearner::new(0, &cfg), OaLearner::new(1, &cfg)];
    let mut rng = rng::seeded(cfg.seed);
    let mut f = Figures {
        visible: 0,
        visible_window: 0,
        collisions: 0,
        collisions_window: 0,
    };
    let window_start = steps.saturating_sub(WINDOW);
    let mut collisions_at_window = 0;
    for k in 0..steps {
        let s = to_sensors(&vehicle);
        let sp = if setup == Setup::Learned {
            let o = controller.step(&s);
            uris_study::wiring::vehicle_setpoints(&o)
        } else {
            let visible = f64::from(u8::from(s.target_visible));
            let (ph, pv) = pilot(s.target);
            recovery.observe(&s);
            let mut h = [
                Response::NONE,
                Response {
                    v: ph,
                    activation: visible,
                },
                Response {
                    v: recovery.horizontal(),
                    activation: 1.0 - visible,
                },
            ];
            let mut v = [
                Response::NONE,
                Response {
                    v: [pv],
                    activation: visible,
                },
                Response {
                    v: [recovery.vertical()],
                    activation: 1.0 - visible,
                },
            ];
            let mut oa_choice = [(0, 0.0, 0); 2];
            if setup == Setup::PilotRecoveryOa {
                for (l, c) in oa.iter_mut().zip(&mut oa_choice) {
                    *c = l.decide(&s, &mut rng);
                }
                let ah = LEARNERS[0].action(oa_choice[0].0);
                let av = LEARNERS[1].action(oa_choice[1].0);
                h[0] = Response {
                    v: [ah.u, ah.r],
                    activation: oa_choice[0].1,
                };
                v[0] = Response {
                    v: [av.w],
                    activation: oa_choice[1].1,
                };
            }
            let (out_h, cl_h) = coordinate(Coordination::Hybrid, &h, cfg.dominance_k);
            let (out_v, cl_v) = coordinate(Coordination::Hybrid, &v, cfg.dominance_k);
            if setup == Setup::PilotRecoveryOa {
                for (l, (c, level)) in oa.iter_mut().zip(oa_choice.iter().zip([cl_h[0], cl_v[0]])) {
                    l.pending = Some((c.2, c.0, level));
                }
            }
            Setpoints {
                u: out_h.v[0].clamp(-1.0, 1.0),
                w: out_v.v[0].clamp(-1.0, 1.0),
                r: out_h.v[1].clamp(-1.0, 1.0),
            }
        };
        if k == window_start {
            collisions_at_window = vehicle.collisions();
        }
        vehicle.set_setpoints(sp);
        vehicle.step(k as f64, 1.0).map_err(|e| e.to_string())?;
        // The sample at the end of the step: was the target in view after this iteration?
        if vehicle.sensors().target_visible {
            f.visible += 1;
            if k >= window_start {
                f.visible_window += 1;
            }
        }
    }
    f.collisions = vehicle.collisions();
    f.collisions_window = f.collisions - collisions_at_window;
    Ok(f)
}

fn main() -> Result<(), String> {
    let steps: usize = match std::env::args().nth(1) {
        Some(a) => a
            .parse()
            .map_err(|e| format!("iterations must be a whole number: {e}"))?,
        None => 100_000,
    };
    let seed: i32 = match std::env::args().nth(2) {
        Some(a) => a
            .parse()
            .map_err(|e| format!("seed must be an integer: {e}"))?,
        None => 1,
    };
    let window = WINDOW.min(steps);
    println!(
        "default scenario, seed {seed}, {steps} iterations of 1 s; pilot gains K_R = {K_R}/rad, \
         K_U = {K_U}/m, K_W = {K_W}/m"
    );
    println!(
        "{:<32} {:>14} {:>22} {:>11} {:>20}",
        "set-up",
        "in view (all)",
        format!("in view (last {window})"),
        "collisions",
        format!("collisions (last {window})")
    );
    for setup in [Setup::PilotRecovery, Setup::PilotRecoveryOa, Setup::Learned] {
        let f = run(setup, steps, seed)?;
        println!(
            "{:<32} {:>13.1}% {:>21.1}% {:>11} {:>20}",
            setup.name(),
            100.0 * f.visible as f64 / steps.max(1) as f64,
            100.0 * f.visible_window as f64 / window.max(1) as f64,
            f.collisions,
            f.collisions_window
        );
    }
    Ok(())
}
