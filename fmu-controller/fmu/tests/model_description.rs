//! The committed `modelDescription/uris_controller.xml` is the one generated from the variable
//! list. Run with `UPDATE_MODEL_DESCRIPTION=1` to rewrite it.

use fmi2::Model;
use uris_controller::ControllerFmu;

#[test]
fn committed_model_description_is_current() {
    let info = ControllerFmu::info();
    fmi2::xml::validate(info).expect("the variable list is legal FMI 2.0");
    let generated = fmi2::xml::model_description(info);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../modelDescription/uris_controller.xml");
    if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some() {
        std::fs::write(&path, &generated).expect("write modelDescription/uris_controller.xml");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "modelDescription/uris_controller.xml is stale; regenerate it with UPDATE_MODEL_DESCRIPTION=1 cargo test -p uris_controller"
    );
}

#[test]
fn agreed_interface_names_are_declared() {
    let names: Vec<&str> = ControllerFmu::info()
        .variables
        .iter()
        .map(|v| v.name)
        .collect();
    let mut want = vec![
        "sonar_0",
        "sonar_40",
        "sonar_m40",
        "sonar_90",
        "sonar_m90",
        "sonar_180",
        "sonar_down",
        "target_visible",
        "target_x",
        "target_y",
        "target_z",
        "u_setpoint",
        "w_setpoint",
        "r_setpoint",
        "seed",
        "coordination",
        "dominance_k",
        "learning",
        "epsilon",
        "trace_cutoff",
        "q_load_file",
        "q_save_file",
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    for b in ["oa", "tf", "tr", "guard"] {
        for p in ["h", "v"] {
            want.push(format!("act_{b}_{p}"));
            want.push(format!("cl_{b}_{p}"));
        }
    }
    for l in ["oa_h", "oa_v", "tf_h", "tf_v"] {
        for s in [
            "reward",
            "avg_reward",
            "null_q",
            "active_share",
            "lambda",
            "gamma",
            "alpha",
        ] {
            want.push(format!("{l}_{s}"));
        }
    }
    for w in &want {
        assert!(names.contains(&w.as_str()), "{w} is not declared");
    }
}

/// The parameter table of `documentation/index.html` is the one generated from the variable
/// list (rewritten with `UPDATE_MODEL_DESCRIPTION=1`).
#[test]
fn documented_parameters_are_current() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../documentation/index.html");
    let page = std::fs::read_to_string(&path).expect("documentation/index.html");
    let (begin, end) = ("<!-- parameters:begin -->\n", "<!-- parameters:end -->");
    let a = page.find(begin).expect("begin marker") + begin.len();
    let b = page.find(end).expect("end marker");
    let generated = uris_controller::parameter_table_html();
    if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some() {
        let new = format!("{}{generated}{}", &page[..a], &page[b..]);
        std::fs::write(&path, new).expect("write documentation/index.html");
        return;
    }
    assert!(
        page[a..b] == generated,
        "the parameter table of fmu-controller/documentation/index.html is stale; regenerate it with UPDATE_MODEL_DESCRIPTION=1 cargo test -p uris_controller"
    );
}
