//! The Model Exchange view of the vehicle against Co-Simulation: the same derivative function
//! integrated by a small event-locating solver written here, as an ODE importer would.

use std::sync::Arc;

use fmu_vehicle::control::control;
use fmu_vehicle::exchange::{BAND_INDICATORS, N_EVENT_INDICATORS};
use fmu_vehicle::thrusters::Band;
use fmu_vehicle::{
    derivatives, Coefficients, Drive, Scenario, Setpoints, State, Vehicle, VehicleConfig, N_STATES,
};

/// A minimal importer: RK4 at a fixed step `h`, state events located by bisection on the
/// indicators' signs to `1e-10` s, time events from `event_update`.
struct MeDriver {
    v: Vehicle,
    h: f64,
    next_time_event: f64,
    /// State events other than thruster band switches (contacts).
    events: Vec<f64>,
    /// State events at which a thruster's dead-zone band switched.
    band_events: Vec<f64>,
}

fn rk4(v: &mut Vehicle, t: f64, h: f64, x0: &State) -> State {
    let f = |v: &mut Vehicle, t: f64, x: &State| {
        v.set_time(t);
        v.set_state(*x);
        v.me_derivatives().to_array()
    };
    let a = x0.to_array();
    let comb = |k: &[f64; N_STATES], c: f64| {
        let mut o = a;
        for i in 0..N_STATES {
            o[i] += c * k[i];
        }
        State::from_array(&o)
    };
    let k1 = f(v, t, x0);
    let k2 = f(v, t + h / 2.0, &comb(&k1, h / 2.0));
    let k3 = f(v, t + h / 2.0, &comb(&k2, h / 2.0));
    let k4 = f(v, t + h, &comb(&k3, h));
    let mut o = a;
    for i in 0..N_STATES {
        o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    State::from_array(&o)
}

impl MeDriver {
    fn new(v: Vehicle, h: f64) -> Self {
        let mut d = Self {
            v,
            h,
            next_time_event: 0.0,
            events: Vec::new(),
            band_events: Vec::new(),
        };
        let (_, next) = d.v.event_update();
        d.next_time_event = next;
        d
    }

    /// New set-points at a communication point: an input event, as FMI importers handle it.
    fn set_setpoints(&mut self, sp: Setpoints) {
        self.v.set_setpoints(sp);
        let (_, next) = self.v.event_update();
        self.next_time_event = next;
    }

    fn indicators(&mut self) -> [f64; N_EVENT_INDICATORS] {
        let mut z = [0.0; N_EVENT_INDICATORS];
        self.v.event_indicators(&mut z);
        z
    }

    /// Integrates from `t` to `end` (a communication point).
    fn advance(&mut self, mut t: f64, end: f64) {
        while t < end - 1e-12 {
            let stop = end.min(self.next_time_event);
            let h = self.h.min(stop - t);
            let x0 = *self.v.state();
            let z0 = self.indicators();
            let x1 = rk4(&mut self.v, t, h, &x0);
            self.v.set_time(t + h);
            self.v.set_state(x1);
            let z1 = self.indicators();
            let crossed_in = |z: &[f64; N_EVENT_INDICATORS], range: std::ops::Range<usize>| {
                range.into_iter().any(|i| (z0[i] > 0.0) != (z[i] > 0.0))
            };
            let crossed = |z: &[f64; N_EVENT_INDICATORS]| crossed_in(z, 0..N_EVENT_INDICATORS);
            if crossed(&z1) {
                // Bisection on the step length for the first crossing.
                let (mut lo, mut hi) = (0.0, h);
                while hi - lo > 1e-10 {
                    let mid = 0.5 * (lo + hi);
                    let xm = rk4(&mut self.v, t, mid, &x0);
                    self.v.set_time(t + mid);
                    self.v.set_state(xm);
                    if crossed(&self.indicators()) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                let xe = rk4(&mut self.v, t, hi, &x0);
                t += hi;
                self.v.set_time(t);
                self.v.set_state(xe);
                assert!(
                    self.events.len() + self.band_events.len() < 100_000,
                    "event storm near t = {t}: {:?}",
                    &self.band_events[self.band_events.len().saturating_sub(10)..]
                );
                // contacts (indicators before the thruster bands) or band switches only
                if crossed_in(&self.indicators(), 0..BAND_INDICATORS) {
                    self.events.push(t);
                } else {
                    self.band_events.push(t);
                }
                let (_, next) = self.v.event_update();
                self.next_time_event = next;
                continue;
            }
            t += h;
            if (t - self.next_time_event).abs() < 1e-9 {
                t = self.next_time_event;
                self.v.set_time(t);
                let (_, next) = self.v.event_update();
                self.next_time_event = next;
            }
        }
    }
}

fn open_water() -> Arc<Scenario> {
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [1000, 1000, 100]},
        "target": {"waypoints": [[10, 10, 5], [20, 10, 5], [15, 20, 5]], "max_speed": 0.2, "speed_period": 100},
        "vehicle": {"position": [500, 500, 50], "heading": 0}
    }"#;
    Arc::new(Scenario::from_json(json, "open water").unwrap())
}

fn distance(a: &State, b: &State) -> f64 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt()
}

/// Set-points as a function of time.
type Profile = fn(f64) -> Setpoints;

/// Largest ME-vs-CS position difference over 200 s of set-points `f(t)` (held over each 1 s
/// communication step); ME is integrated at 1 ms, CS at its internal 10 ms.
fn me_vs_cs(f: Profile) -> f64 {
    let config = VehicleConfig {
        seed: 3,
        ..VehicleConfig::default()
    };
    let mut cs = Vehicle::new(config, open_water(), 0.0).unwrap();
    let mut me = MeDriver::new(Vehicle::new(config, open_water(), 0.0).unwrap(), 0.001);
    let mut worst: f64 = 0.0;
    for n in 0..200 {
        let t = f64::from(n);
        cs.set_setpoints(f(t));
        me.set_setpoints(f(t));
        cs.step(t, 1.0).unwrap();
        me.advance(t, t + 1.0);
        worst = worst.max(distance(cs.state(), me.v.state()));
    }
    assert!(me.events.is_empty(), "no contact expected: {:?}", me.events);
    // Same seed, same sample instants: the same noise on (nearly) the same geometry.
    let (a, b) = (cs.sensors(), me.v.sensors());
    assert_eq!(a.target_visible, b.target_visible);
    for i in 0..7 {
        assert!(
            (a.sonar[i] - b.sonar[i]).abs() < 1e-3,
            "sonar {i}: {} vs {}",
            a.sonar[i],
            b.sonar[i]
        );
    }
    worst
}

#[test]
fn exchange_and_co_simulation_agree_on_smooth_profiles() {
    let profiles: [(&str, Profile); 4] = [
        ("straight", |_| Setpoints {
            u: 1.0,
            w: 0.0,
            r: 0.0,
        }),
        ("turn", |_| Setpoints {
            u: 0.6,
            w: 0.0,
            r: 0.5,
        }),
        ("dive", |_| Setpoints {
            u: 0.3,
            w: 0.5,
            r: 0.0,
        }),
        ("spiral", |_| Setpoints {
            u: 0.5,
            w: 0.2,
            r: 0.3,
        }),
    ];
    for (name, f) in profiles {
        let worst = me_vs_cs(f);
        assert!(
            worst < 1e-5,
            "{name}: ME vs CS position difference {worst:e} m"
        );
    }
}

#[test]
fn switching_setpoints_agree_to_a_looser_bound() {
    // Set-points that jump every 20 s drive the thrusters into saturation, whose kinks cost
    // RK4 its order (see the physics tests): measured 9.1e-5 m, asserted below 2e-4 m.
    let worst = me_vs_cs(|t| {
        let k = (t / 20.0).floor();
        Setpoints {
            u: (0.9 * k).sin(),
            w: 0.4 * (1.1 * k).cos(),
            r: 0.8 * (0.5 * k).sin(),
        }
    });
    assert!(worst < 2e-4, "ME vs CS position difference {worst:e} m");
}

/// A 10 × 10 × 5 m pool with the vehicle 3 m from the north wall, heading for it.
fn wall_scene() -> Arc<Scenario> {
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [10, 10, 5]},
        "target": {"waypoints": [[2, 2, 2], [3, 2, 2], [2.5, 3, 2]], "max_speed": 0.0, "speed_period": 100},
        "vehicle": {"position": [7, 5, 2.5], "heading": 0.3}
    }"#;
    Arc::new(Scenario::from_json(json, "wall").unwrap())
}

#[test]
fn a_run_into_a_wall_collides_at_the_same_time_and_slides_along_it() {
    let config = VehicleConfig::default();
    let mut cs = Vehicle::new(config, wall_scene(), 0.0).unwrap();
    let mut me = MeDriver::new(Vehicle::new(config, wall_scene(), 0.0).unwrap(), 0.005);
    let sp = Setpoints {
        u: 1.0,
        ..Setpoints::default()
    };
    cs.set_setpoints(sp);
    me.set_setpoints(sp);
    // CS contact time, to one internal step: the first 10 ms sub-interval that ends in contact.
    let mut cs_contact = None;
    let dt = config.internal_step;
    for n in 0..1500 {
        cs.step(f64::from(n) * dt, dt).unwrap();
        if cs_contact.is_none() && cs.collisions() > 0 {
            cs_contact = Some(f64::from(n + 1) * dt);
        }
    }
    me.advance(0.0, 15.0);
    let cs_contact = cs_contact.expect("CS run reached the wall");
    let me_contact = me.events.first().copied().expect("ME run reached the wall");
    assert!(
        me_contact <= cs_contact + 1e-9 && me_contact > cs_contact - dt - 1e-9,
        "contact at {me_contact} s (ME) vs within ({}, {cs_contact}] s (CS)",
        cs_contact - dt
    );
    assert_eq!(me.v.collisions(), 1);
    assert_eq!(cs.collisions(), 1);
    // Both press against the wall, sliding along it at the same place.
    let r = config.params.radius;
    for (name, s) in [("CS", cs.state()), ("ME", me.v.state())] {
        assert!((s.x - (10.0 - r)).abs() < 1e-6, "{name}: x = {}", s.x);
    }
    assert!(
        distance(cs.state(), me.v.state()) < 0.05,
        "CS {:?} vs ME {:?}",
        cs.state(),
        me.v.state()
    );
}

#[test]
fn leaving_a_wall_and_coming_back_counts_again() {
    let config = VehicleConfig::default();
    let mut me = MeDriver::new(Vehicle::new(config, wall_scene(), 0.0).unwrap(), 0.005);
    me.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    me.advance(0.0, 12.0);
    assert_eq!(me.v.collisions(), 1);
    me.set_setpoints(Setpoints {
        u: -1.0,
        ..Setpoints::default()
    });
    me.advance(12.0, 17.0);
    assert!(
        me.v.state().x < 10.0 - 0.25 - 0.1,
        "backed off: x = {}",
        me.v.state().x
    );
    me.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    me.advance(17.0, 30.0);
    assert_eq!(me.v.collisions(), 2);
    assert!(!me.v.penetration_detected());
}

#[test]
fn rising_to_the_surface_rests_there() {
    let mut v = Vehicle::new(VehicleConfig::default(), wall_scene(), 0.0).unwrap();
    v.set_commands([0.0; 4]);
    let mut me = MeDriver::new(v, 0.01);
    me.advance(0.0, 120.0);
    let s = me.v.state();
    assert!((s.z - 0.25).abs() < 1e-9, "resting depth {}", s.z);
    assert!(s.w.abs() < 1e-12, "w = {}", s.w);
    assert_eq!(
        me.v.collisions(),
        0,
        "reaching the surface is a contact, not a collision"
    );
}

#[test]
fn sliding_around_a_pillar_neither_penetrates_nor_sticks() {
    // Aimed slightly off the pillar's centre: the vehicle touches it once, slides around the
    // curved side and goes on, as in Co-Simulation.
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [20, 10, 5]},
        "obstacles": [{"type": "cylinder", "center": [5, 8], "radius": 0.5, "z_min": 0, "z_max": 5}],
        "target": {"waypoints": [[2, 2, 2], [3, 2, 2], [2.5, 3, 2]], "max_speed": 0.0, "speed_period": 100},
        "vehicle": {"position": [1, 7.9, 2.5], "heading": 0}
    }"#;
    let sc = Arc::new(Scenario::from_json(json, "pillar").unwrap());
    let config = VehicleConfig::default();
    let mut cs = Vehicle::new(config, sc.clone(), 0.0).unwrap();
    let mut me = MeDriver::new(Vehicle::new(config, sc, 0.0).unwrap(), 0.002);
    let sp = Setpoints {
        u: 1.0,
        ..Setpoints::default()
    };
    cs.set_setpoints(sp);
    me.set_setpoints(sp);
    let mut closest = f64::INFINITY;
    for n in 0..20 {
        let t = f64::from(n);
        cs.step(t, 1.0).unwrap();
        me.advance(t, t + 1.0);
        let s = me.v.state();
        closest = closest.min((s.x - 5.0).hypot(s.y - 8.0));
    }
    assert!(
        closest > 0.75 - 1e-6,
        "ME centre came within {closest} m of the pillar axis"
    );
    assert_eq!(me.v.collisions(), 1);
    assert_eq!(cs.collisions(), 1);
    assert!(
        me.v.state().x > 8.0,
        "ME got past the pillar: {:?}",
        me.v.state()
    );
    assert!(
        distance(cs.state(), me.v.state()) < 0.05,
        "CS {:?} vs ME {:?}",
        cs.state(),
        me.v.state()
    );
}

/// Held bands equal to the bands of the commands give the Co-Simulation derivative bit for bit:
/// one derivative function, the band taken from the command or held.
#[test]
fn held_bands_of_the_current_commands_give_the_same_derivatives() {
    let config = VehicleConfig::default();
    let c = Coefficients::new(&config.params);
    let mut rng = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = |lo: f64, hi: f64| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        lo + (hi - lo) * (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut bands_seen = [0usize; 3];
    for _ in 0..20_000 {
        let mut a = [0.0; N_STATES];
        for v in &mut a {
            *v = uniform(-0.05, 0.05);
        }
        let s = State::from_array(&a);
        let sp = Setpoints {
            u: uniform(-0.1, 0.1),
            w: uniform(-0.1, 0.1),
            r: uniform(-0.1, 0.1),
        };
        let wanted = control(&c, &sp, s.nu(), s.integ, None).wanted;
        let bands = wanted.map(|f| Band::of_force(&config.params, f));
        for b in bands {
            bands_seen[b as usize] += 1;
        }
        let drive = Drive::Setpoints(sp);
        let free = derivatives(&c, &s, &drive, None).to_array();
        let held = derivatives(&c, &s, &drive, Some(&bands)).to_array();
        assert_eq!(
            free.map(f64::to_bits),
            held.map(f64::to_bits),
            "{s:?} {sp:?}"
        );
    }
    // the sample covers every band
    assert!(bands_seen.iter().all(|&n| n > 100), "{bands_seen:?}");
}

/// Issue 6's formerly failing case without fmpy: surge 0.4, back to exactly 0 at 30 s. The
/// onboard controller's wanted force then hovers at the edge of the dead zone, and the held
/// bands switch at state events: a chattering run of events (the force grazes the edge with
/// ever shorter pulses of thrust) that ends when the vehicle has come to rest.
#[test]
fn a_setpoint_back_to_zero_switches_the_bands_at_events_and_comes_to_rest() {
    let f = |t: f64| Setpoints {
        u: if t < 30.0 { 0.4 } else { 0.0 },
        w: 0.0,
        r: 0.0,
    };
    let config = VehicleConfig {
        seed: 3,
        ..VehicleConfig::default()
    };
    let mut cs = Vehicle::new(config, open_water(), 0.0).unwrap();
    let mut me = MeDriver::new(Vehicle::new(config, open_water(), 0.0).unwrap(), 0.001);
    let mut first_events = 0.0;
    let mut worst: f64 = 0.0;
    for n in 0..200 {
        let t = f64::from(n);
        cs.set_setpoints(f(t));
        me.set_setpoints(f(t));
        cs.step(t, 1.0).unwrap();
        me.advance(t, t + 1.0);
        let d = distance(cs.state(), me.v.state());
        if me.band_events.is_empty() {
            assert!(d < 1e-5, "t = {}: {d:e} m before any band switch", t + 1.0);
        } else if first_events == 0.0 {
            first_events = me.band_events[0];
        }
        worst = worst.max(d);
    }
    assert!(me.events.is_empty(), "no contact expected: {:?}", me.events);
    let e = &me.band_events;
    // measured (RK4 at 1 ms, events to 1e-10 s): 1001 switches between 32.3 s and 47.0 s
    assert!(
        e.len() > 100 && e.len() < 10_000,
        "{} band switches",
        e.len()
    );
    assert!(first_events > 30.0 && *e.last().unwrap() < 60.0, "{e:?}");
    // at rest, thrusters idle, in both; the held bands are those of the commands
    for v in [&cs, &me.v] {
        let s = v.state();
        assert!(s.u.abs() < 1e-6 && s.r.abs() < 1e-9, "{s:?}");
        assert!(
            s.thrust[0].abs() < 1e-9 && s.thrust[1].abs() < 1e-9,
            "{s:?}"
        );
    }
    assert_eq!(me.v.bands()[..2], [Band::Inside; 2]);
    assert!(!me.v.needs_event());
    // The chatter decides how far the vehicle creeps at rest: measured 1.3e-4 m here (1.6e-3 m
    // with RK4 at 0.1 ms: the grazing switches are not resolved the same way by any two
    // integrators); 1e-5 m before the first switch.
    assert!(worst < 5e-3, "ME vs CS position difference {worst:e} m");
}
