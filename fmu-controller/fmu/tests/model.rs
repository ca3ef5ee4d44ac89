//! The `fmi2::Model` implementation called directly: what the error messages say and that the
//! loaded tables are exactly the saved ones.

use std::cell::RefCell;

use fmi2::{Environment, LogLevel, Logger, Model};
use uris_controller::{vr, ControllerFmu};

#[derive(Default)]
struct Recorder(RefCell<Vec<(LogLevel, String, String)>>);

impl Logger for Recorder {
    fn log(&self, level: LogLevel, category: &str, message: &str) {
        self.0
            .borrow_mut()
            .push((level, category.to_string(), message.to_string()));
    }
}

fn env() -> Environment {
    Environment {
        instance_name: "test".into(),
        resource_dir: None,
        model_exchange: false,
    }
}

/// A fresh directory, removed when the returned guard drops.
fn scratch_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

fn trained(steps: usize, save: &str) -> ControllerFmu {
    let log = Recorder::default();
    let mut m = ControllerFmu::new(&env(), &log).unwrap();
    m.set_string(vr::Q_SAVE_FILE, save).unwrap();
    m.exit_initialization(&log).unwrap();
    for k in 0..steps {
        let t = k as f64;
        for i in 0..6 {
            m.set_real(
                vr::SONAR_H + i,
                (4.0 + 4.0 * (0.013 * t + 0.3 * f64::from(i)).sin()).min(6.0),
            )
            .unwrap();
        }
        m.set_real(vr::SONAR_DOWN, (3.5 + 3.5 * (0.007 * t).cos()).min(6.0))
            .unwrap();
        m.set_boolean(vr::TARGET_VISIBLE, k % 3 != 0).unwrap();
        m.set_real(vr::TARGET_X, 5.0 + (0.01 * t).sin()).unwrap();
        m.set_real(vr::TARGET_X + 1, (0.02 * t).cos()).unwrap();
        m.do_step(t, 1.0, &log).unwrap();
    }
    m
}

#[test]
fn load_reproduces_the_saved_tables_exactly() {
    let dir = scratch_dir();
    let scratch = |name: &str| dir.path().join(name);
    let path = scratch("exact.qtables");
    let path = path.to_str().unwrap();
    let log = Recorder::default();
    let mut a = trained(2000, path);
    a.terminate(&log).unwrap();
    assert!(log
        .0
        .borrow()
        .iter()
        .any(|(_, c, m)| c == "logTables" && m.contains("saved Q tables") && m.contains(path)));

    let mut b = ControllerFmu::new(&env(), &log).unwrap();
    b.set_string(vr::Q_LOAD_FILE, path).unwrap();
    b.exit_initialization(&log).unwrap();
    assert_eq!(a.controller().tables(), b.controller().tables());
    // The never-updated shares of the loaded tables are outputs from the start.
    assert_eq!(b.get_real(vr::STATS + 2), a.get_real(vr::STATS + 2));
}

#[test]
fn load_errors_name_the_file_and_the_problem() {
    let dir = scratch_dir();
    let scratch = |name: &str| dir.path().join(name);
    let log = Recorder::default();
    let check = |path: &std::path::Path, want: &str| {
        let mut m = ControllerFmu::new(&env(), &log).unwrap();
        m.set_string(vr::Q_LOAD_FILE, path.to_str().unwrap())
            .unwrap();
        let e = m.exit_initialization(&log).unwrap_err().message;
        assert!(
            e.contains(path.to_str().unwrap()) && e.contains(want),
            "'{e}' lacks the path or '{want}'"
        );
    };
    check(&scratch("missing.qtables"), "no such file");
    let p = scratch("garbage.qtables");
    std::fs::write(&p, "garbage\n").unwrap();
    check(&p, "not a URIS Q-table file");
    let p = scratch("dims.qtables");
    std::fs::write(&p, "URIS-QTABLES 1\ntable oa_h 143 26\n").unwrap();
    check(&p, "mismatching");
    let p = scratch("version.qtables");
    std::fs::write(&p, "URIS-QTABLES 9\n").unwrap();
    check(&p, "version 9");
}

#[test]
fn invalid_parameters_are_rejected_with_their_name() {
    let log = Recorder::default();
    let mut m = ControllerFmu::new(&env(), &log).unwrap();
    let real = |n: &str| vr::real(n).unwrap();
    let e = m.set_real(real("oa_v_gamma"), 2.0).unwrap_err().message;
    assert!(e.contains("oa_v_gamma"), "{e}");
    assert!(m.set_integer(vr::COORDINATION, 3).is_err());
    assert!(m.set_integer(vr::int("oa_h_coding").unwrap(), 2).is_err());
    assert!(m
        .set_integer(vr::int("epsilon_iterations").unwrap(), -1)
        .is_err());
    assert!(m.set_real(real("trace_cutoff"), 1.0).is_err());
    assert!(m.set_real(real("dominance_k"), -1.0).is_err());
    assert!(m.set_real(real("oa_h_act_span"), 0.0).is_err());
    // Each value alone is in its domain, together they are not: refused at initialization.
    m.set_real(real("tf_h_critic_near"), 7.0).unwrap();
    let e = m.exit_initialization(&log).unwrap_err().message;
    assert!(e.contains("tf_h critic thresholds"), "{e}");
}

#[test]
fn parameters_read_back_and_reach_the_controller() {
    let log = Recorder::default();
    let mut m = ControllerFmu::new(&env(), &log).unwrap();
    let real = |n: &str| vr::real(n).unwrap();
    assert_eq!(m.get_real(real("oa_h_lambda")), 0.8);
    assert_eq!(m.get_real(real("tf_h_alpha")), 0.1);
    m.set_real(real("tf_h_lambda"), 0.5).unwrap();
    m.set_integer(vr::SEED, -3).unwrap();
    m.set_integer(vr::COORDINATION, 2).unwrap();
    m.set_real(real("dominance_k"), 3.0).unwrap();
    m.set_real(real("oa_h_critic_near"), 1.25).unwrap();
    m.set_real(real("guard_range"), 1.2).unwrap();
    m.set_real(real("epsilon_end"), 0.05).unwrap();
    m.set_integer(vr::int("epsilon_iterations").unwrap(), 1000)
        .unwrap();
    m.set_integer(vr::int("oa_h_coding").unwrap(), 1).unwrap();
    m.exit_initialization(&log).unwrap();
    let c = m.controller().config();
    assert_eq!(
        (c.learners[2].lambda, c.coordination.code(), c.dominance_k),
        (0.5, 2, 3.0)
    );
    assert_eq!(c.defs[0].critic.steps()[1].0, 1.25);
    assert_eq!(
        (c.guard.range, c.epsilon_end, c.epsilon_iterations),
        (1.2, 0.05, 1000)
    );
    assert_eq!(m.get_integer(vr::int("oa_h_coding").unwrap()), 1);
    assert_eq!(m.get_real(real("oa_h_critic_near")), 1.25);
    assert_eq!(m.get_integer(vr::SEED), -3);
    // learning is tunable: it reaches the running controller.
    m.set_boolean(vr::LEARNING, false).unwrap();
    assert!(!m.controller().config().learning);
}

#[test]
fn every_declared_variable_reads_as_its_own_value() {
    use fmi2::{Causality, Start, VarType};
    let log = Recorder::default();
    let mut m = ControllerFmu::new(&env(), &log).unwrap();
    // Each declared variable has a getter arm (an unmapped one panics): the parameters read
    // back their start values, so no arm answers for a neighbour.
    for v in uris_controller::VARIABLES.iter() {
        let read = match v.ty {
            VarType::Real => Start::Real(m.get_real(v.vr)),
            VarType::Integer => Start::Integer(m.get_integer(v.vr)),
            VarType::Boolean => Start::Boolean(m.get_boolean(v.vr)),
            VarType::String => Start::String(Box::leak(m.get_string(v.vr).into_boxed_str())),
        };
        if v.causality == Causality::Parameter {
            assert_eq!(read, v.start, "{}", v.name);
        }
    }
    // A value reference no variable has is a panic (fmi2Fatal through the glue), not a value.
    let unknown = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| m.get_boolean(999)));
    assert!(unknown.is_err());
    m.set_boolean(vr::LEARNING, false).unwrap();
    assert!(!m.get_boolean(vr::LEARNING));
}
