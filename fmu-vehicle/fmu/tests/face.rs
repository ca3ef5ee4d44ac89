//! The `Model` implementation as the glue drives it: scenario resolution, parameters, FMU state.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use fmi2::state::{Reader, Writer};
use fmi2::{Environment, LogLevel, Logger, Model};
use uris_vehicle::{vr, VehicleFmu};

#[derive(Default)]
struct Log(RefCell<Vec<String>>);

impl Logger for Log {
    fn log(&self, _level: LogLevel, category: &str, message: &str) {
        self.0.borrow_mut().push(format!("[{category}] {message}"));
    }
}

fn instance(resource_dir: Option<&Path>) -> VehicleFmu {
    let env = Environment {
        instance_name: "test".into(),
        resource_dir: resource_dir.map(Path::to_path_buf),
        model_exchange: false,
    };
    VehicleFmu::new(&env, &Log::default()).unwrap()
}

fn init(m: &mut VehicleFmu) -> Result<Vec<String>, String> {
    let log = Log::default();
    m.enter_initialization(0.0, &log)?;
    m.exit_initialization(&log)?;
    Ok(log.0.into_inner())
}

const SMALL_POOL: &str = r#"{
    "pool": {"min": [0, 0, 0], "max": [10, 11, 5]},
    "target": {"waypoints": [[2, 2, 2], [8, 2, 2], [5, 8, 3]], "max_speed": 0.2, "speed_period": 100},
    "vehicle": {"position": [6, 5, 2], "heading": 0}
}"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Distance from the start position to the north wall, read by the forward sonar with noise
/// off: identifies which scenario was loaded.
fn forward_range(m: &mut VehicleFmu) -> f64 {
    m.set_real(153, 0.0).unwrap(); // sonar_noise_sd
    init(m).unwrap();
    m.get_real(vr::SONAR_0)
}

#[test]
fn scenario_is_resolved_as_documented() {
    let dir = tempfile::tempdir().unwrap();
    // No resources at all: the built-in default pool (the vehicle faces the target: no echo).
    assert_eq!(forward_range(&mut instance(None)), 6.0);
    // resources/scenario.json is used when present.
    write(dir.path(), "scenario.json", SMALL_POOL);
    assert!((forward_range(&mut instance(Some(dir.path()))) - 4.0).abs() < 1e-12);
    // The parameter, relative to the resource directory.
    let other = SMALL_POOL.replace("\"max\": [10, 11, 5]", "\"max\": [9, 11, 5]");
    write(dir.path(), "other.json", &other);
    let mut m = instance(Some(dir.path()));
    m.set_string(vr::SCENARIO, "other.json").unwrap();
    assert!((forward_range(&mut m) - 3.0).abs() < 1e-12);
    // The parameter, absolute.
    let abs = write(
        dir.path(),
        "abs.json",
        &SMALL_POOL.replace("\"max\": [10, 11, 5]", "\"max\": [11, 11, 5]"),
    );
    let mut m = instance(Some(dir.path()));
    m.set_string(vr::SCENARIO, abs.to_str().unwrap()).unwrap();
    assert!((forward_range(&mut m) - 5.0).abs() < 1e-12);
}

#[test]
fn default_resource_file_is_preferred_to_the_built_in_scenario() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "scenario.json",
        &SMALL_POOL.replace("\"max\": [10, 11, 5]", "\"max\": [8.5, 11, 5]"),
    );
    assert!((forward_range(&mut instance(Some(dir.path()))) - 2.5).abs() < 1e-12);
}

#[test]
fn a_bad_scenario_is_an_error_naming_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "broken.json", "{ not json");
    write(
        dir.path(),
        "invalid.json",
        &SMALL_POOL.replace("[6, 5, 2]", "[60, 5, 2]"),
    );
    // (scenario parameter, expected parts of the message)
    let cases = [
        ("broken.json", vec!["broken.json", "invalid JSON"]),
        ("invalid.json", vec!["invalid.json", "vehicle.position"]),
        ("missing.json", vec!["missing.json", "cannot read"]),
    ];
    for (file, parts) in cases {
        let mut m = instance(Some(dir.path()));
        m.set_string(vr::SCENARIO, file).unwrap();
        let e = init(&mut m).unwrap_err();
        for p in parts {
            assert!(e.contains(p), "{file}: {e:?} does not mention {p:?}");
        }
    }
}

#[test]
fn invalid_parameters_are_an_error_when_set_or_at_initialization() {
    let mut m = instance(None);
    let e = m.set_real(vr::INTERNAL_STEP, -0.01).unwrap_err().message;
    assert!(
        e.contains("internal_step must be at least 0.000001 s"),
        "{e}"
    );
    m.set_real(150, -1.0).unwrap(); // radius: checked with the others at initialization
    let e = init(&mut m).unwrap_err();
    assert!(e.contains("radius"), "{e}");
}

fn outputs(m: &VehicleFmu) -> Vec<u64> {
    let mut v: Vec<u64> = (vr::SONAR_0..=vr::THRUST + 3)
        .map(|r| m.get_real(r).to_bits())
        .collect();
    v.push(u64::from(m.get_boolean(vr::TARGET_VISIBLE)));
    v.push(m.get_integer(vr::COLLISIONS) as u64);
    v
}

fn run(m: &mut VehicleFmu, from: u32, to: u32) -> Vec<Vec<u64>> {
    let log = Log::default();
    (from..to)
        .map(|n| {
            let t = f64::from(n);
            m.set_real(vr::U_SETPOINT, (t * 0.05).sin()).unwrap();
            m.set_real(vr::R_SETPOINT, (t * 0.03).cos()).unwrap();
            m.do_step(t, 1.0, &log).unwrap();
            outputs(m)
        })
        .collect()
}

#[test]
fn serialized_state_continues_bit_identically_in_another_instance() {
    let mut a = instance(None);
    a.set_integer(vr::SEED, 17).unwrap();
    init(&mut a).unwrap();
    run(&mut a, 0, 100);
    let mut w = Writer::default();
    a.serialize(&mut w);
    let after_a = run(&mut a, 100, 300);

    // A fresh instance with other parameters takes everything from the state.
    let mut b = instance(None);
    b.set_integer(vr::SEED, 99).unwrap();
    b.set_real(vr::INTERNAL_STEP, 0.02).unwrap();
    init(&mut b).unwrap();
    let mut r = Reader::new(&w.bytes);
    b.deserialize(&mut r).unwrap();
    assert_eq!(r.remaining(), 0);
    assert_eq!(b.get_integer(vr::SEED), 17);
    assert_eq!(run(&mut b, 100, 300), after_a);
}

#[test]
fn truncated_or_corrupt_state_is_an_error_and_leaves_the_instance_unchanged() {
    let mut a = instance(None);
    init(&mut a).unwrap();
    run(&mut a, 0, 10);
    let mut w = Writer::default();
    a.serialize(&mut w);
    let before = outputs(&a);
    for cut in [0, 3, w.bytes.len() / 2, w.bytes.len() - 1] {
        let e = a
            .deserialize(&mut Reader::new(&w.bytes[..cut]))
            .unwrap_err()
            .message;
        assert!(
            e.contains("truncated") || e.contains("version"),
            "cut at {cut}: {e}"
        );
        assert_eq!(outputs(&a), before, "cut at {cut}");
    }
    let mut bad = w.bytes.clone();
    bad[0] ^= 0xff;
    assert!(a
        .deserialize(&mut Reader::new(&bad))
        .unwrap_err()
        .message
        .contains("version"));
}

#[test]
fn two_instances_same_seed_identical_different_seed_differ() {
    let trace = |seed| {
        let mut m = instance(None);
        m.set_integer(vr::SEED, seed).unwrap();
        init(&mut m).unwrap();
        run(&mut m, 0, 120)
    };
    assert_eq!(trace(5), trace(5));
    assert_ne!(trace(5), trace(6));
}

#[test]
fn outputs_before_initialization_show_the_initial_pose() {
    let mut m = instance(None);
    m.enter_initialization(0.0, &Log::default()).unwrap();
    // Default scenario: vehicle starts at (3, 10, 3).
    assert_eq!(
        (m.get_real(vr::X), m.get_real(vr::Y), m.get_real(vr::Z)),
        (3.0, 10.0, 3.0)
    );
    let log = init(&mut m).unwrap();
    assert!(
        log.iter()
            .any(|l| l.contains("scenario loaded from the built-in default")),
        "{log:?}"
    );
}

#[test]
fn collisions_are_logged_as_events() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "scenario.json", SMALL_POOL);
    let mut m = instance(Some(dir.path()));
    init(&mut m).unwrap();
    m.set_real(vr::U_SETPOINT, 1.0).unwrap();
    let log = Log::default();
    for n in 0..30 {
        m.do_step(f64::from(n), 1.0, &log).unwrap();
    }
    assert_eq!(m.get_integer(vr::COLLISIONS), 1);
    let lines = log.0.into_inner();
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.starts_with("[logEvents] collision"))
            .count(),
        1,
        "{lines:?}"
    );
}
