//! modelDescription generation, GUID and declaration validation.

mod common;

use std::collections::HashMap;

use common::INFO;
use fmi2::model_description::FmiModelDescription;
use fmi2::xml::{description_of, guid, model_description, ModelStructure};
use fmi2::{Causality, Initial, ModelInfo, Start, Variability, Variable};
use quick_xml::events::Event;
use quick_xml::Reader;

/// Every element of the document as (path, attributes), in document order.
fn elements(xml: &str) -> Vec<(String, HashMap<String, String>)> {
    let mut reader = Reader::from_str(xml);
    let mut stack: Vec<String> = Vec::new();
    let mut out = Vec::new();
    loop {
        let (e, empty) = match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
        let attrs = e
            .attributes()
            .map(|a| {
                let a = a.expect("well-formed attribute");
                let v = a.unescape_value().expect("valid escapes").into_owned();
                (String::from_utf8(a.key.as_ref().to_vec()).unwrap(), v)
            })
            .collect();
        let path = if stack.is_empty() {
            name.clone()
        } else {
            format!("{}/{name}", stack.join("/"))
        };
        out.push((path, attrs));
        if !empty {
            stack.push(name);
        }
    }
    assert!(stack.is_empty(), "unclosed elements: {stack:?}");
    out
}

fn find<'a>(
    els: &'a [(String, HashMap<String, String>)],
    path: &str,
) -> Vec<&'a HashMap<String, String>> {
    els.iter()
        .filter(|(p, _)| p == path)
        .map(|(_, a)| a)
        .collect()
}

#[test]
fn model_description_is_well_formed_and_complete() {
    let xml = model_description(&INFO);
    let els = elements(&xml);
    let root = find(&els, "fmiModelDescription")[0];
    assert_eq!(root["fmiVersion"], "2.0");
    assert_eq!(root["modelName"], "Dummy");
    assert_eq!(root["guid"], guid(&INFO));
    assert_eq!(root["generationTool"], "uris fmi2");
    assert_eq!(root["variableNamingConvention"], "flat");
    assert_eq!(root["numberOfEventIndicators"], "1");

    let me = find(&els, "fmiModelDescription/ModelExchange");
    assert_eq!(me.len(), 1);
    assert_eq!(me[0]["modelIdentifier"], "dummy");
    assert_eq!(me[0]["completedIntegratorStepNotNeeded"], "false");
    let cs = find(&els, "fmiModelDescription/CoSimulation")[0];
    for (k, v) in [
        ("modelIdentifier", "dummy"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
    ] {
        assert_eq!(cs[k], v, "CoSimulation@{k}");
    }

    let units = find(&els, "fmiModelDescription/UnitDefinitions/Unit");
    assert_eq!(
        units.iter().map(|u| u["name"].as_str()).collect::<Vec<_>>(),
        ["s", "m", "m/s"]
    );
    let base = find(&els, "fmiModelDescription/UnitDefinitions/Unit/BaseUnit");
    assert_eq!(base[2].get("m").map(String::as_str), Some("1"));
    assert_eq!(base[2].get("s").map(String::as_str), Some("-1"));
    assert!(base
        .iter()
        .all(|b| !b.contains_key("factor") && !b.contains_key("offset")));

    let cats: Vec<_> = find(&els, "fmiModelDescription/LogCategories/Category")
        .iter()
        .map(|c| c["name"].clone())
        .collect();
    assert_eq!(
        cats,
        [
            "logModel",
            "logEvents",
            "logStatusWarning",
            "logStatusError"
        ]
    );

    let de = find(&els, "fmiModelDescription/DefaultExperiment")[0];
    assert_eq!(de["startTime"], "0");
    assert_eq!(de["stopTime"], "100000");
    assert_eq!(de["stepSize"], "1");
    assert_eq!(de["tolerance"], "0.0001");
    for v in [&de["stopTime"], &de["tolerance"]] {
        v.parse::<f64>().expect("xs:double");
    }

    let svs = find(&els, "fmiModelDescription/ModelVariables/ScalarVariable");
    assert_eq!(svs.len(), INFO.variables.len());
    for (sv, v) in svs.iter().zip(INFO.variables) {
        assert_eq!(sv["name"], v.name);
        assert_eq!(sv["valueReference"], v.vr.to_string());
    }
    assert_eq!(svs[0]["causality"], "parameter");
    assert_eq!(svs[0]["variability"], "fixed");
    assert!(
        !svs[0].contains_key("initial"),
        "initial written only when declared"
    );
    assert_eq!(svs[4]["initial"], "exact");
    let reals = find(
        &els,
        "fmiModelDescription/ModelVariables/ScalarVariable/Real",
    );
    assert_eq!(reals[0]["start"], "1");
    assert_eq!(reals[0]["unit"], "s");
    assert_eq!(reals[0]["min"], "0.001");
    assert_eq!(reals[4]["nominal"], "2");
    // der(x) (the 6th variable, 6th Real) is the derivative of x, the 5th variable.
    assert_eq!(reals[5]["derivative"], "5");
    let strings = find(
        &els,
        "fmiModelDescription/ModelVariables/ScalarVariable/String",
    );
    assert_eq!(
        strings[0]["start"], "a <b> & \"c\"",
        "escaped and read back"
    );
    let ints = find(
        &els,
        "fmiModelDescription/ModelVariables/ScalarVariable/Integer",
    );
    assert_eq!(
        (ints[0]["min"].as_str(), ints[0]["max"].as_str()),
        ("0", "3")
    );

    let idx = |p: &str| -> Vec<usize> {
        find(
            &els,
            &format!("fmiModelDescription/ModelStructure/{p}/Unknown"),
        )
        .iter()
        .map(|u| u["index"].parse().unwrap())
        .collect()
    };
    assert_eq!(idx("Outputs"), [4, 9]);
    assert_eq!(idx("Derivatives"), [6]);
    // y and above (outputs, calculated), der(x) (derivative, calculated), gain2 (calculated
    // parameter); x is a state with initial exact and so not an initial unknown.
    assert_eq!(idx("InitialUnknowns"), [4, 6, 9, 10]);
    assert_eq!(ModelStructure::of(&INFO).initial_unknowns, [4, 6, 9, 10]);
}

#[test]
fn the_document_reads_back_as_written() {
    for info in [&INFO, &common::CS_ONLY_INFO] {
        let doc = description_of(info);
        let xml = model_description(info);
        assert_eq!(xml, doc.to_xml());
        assert!(
            xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription ")
        );
        assert_eq!(FmiModelDescription::from_xml(&xml).unwrap(), doc);
    }
    // pi's start: every bit of the f64 survives the text
    let doc = FmiModelDescription::from_xml(&model_description(&INFO)).unwrap();
    let pi = &doc.model_variables.variables[10];
    assert_eq!(pi.name, "pi");
    assert_eq!(
        pi.real.as_ref().unwrap().start.unwrap().to_bits(),
        std::f64::consts::PI.to_bits()
    );
}

#[test]
fn cs_only_has_no_model_exchange_element() {
    let xml = model_description(&common::CS_ONLY_INFO);
    let els = elements(&xml);
    assert!(find(&els, "fmiModelDescription/ModelExchange").is_empty());
    assert!(!find(&els, "fmiModelDescription")[0].contains_key("numberOfEventIndicators"));
}

#[test]
fn guid_is_stable_and_follows_the_interface() {
    let g = guid(&INFO);
    assert_eq!(g, guid(&INFO));
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
    let groups: Vec<usize> = g[1..37].split('-').map(str::len).collect();
    assert_eq!(groups, [8, 4, 4, 4, 12]);

    // Each interface change gives another GUID; a description change does not.
    let mut changed = Vec::new();
    let mut with = |f: &dyn Fn(&mut Variable)| {
        let mut v = INFO.variables.to_vec();
        f(&mut v[0]);
        let info = ModelInfo {
            variables: Box::leak(v.into_boxed_slice()),
            ..INFO
        };
        changed.push(guid(&info));
    };
    with(&|v| v.name = "tau2");
    with(&|v| v.vr = 99);
    with(&|v| v.start = Start::Real(1.5));
    with(&|v| v.variability = Variability::Tunable);
    with(&|v| v.initial = Some(Initial::Exact));
    with(&|v| v.description = "another text");
    assert!(changed[..5].iter().all(|c| *c != g), "{changed:?}");
    assert_eq!(changed[5], g);
    assert_ne!(
        guid(&ModelInfo {
            model_exchange: None,
            ..INFO
        }),
        g
    );
    assert_ne!(
        guid(&ModelInfo {
            model_identifier: "other",
            ..INFO
        }),
        g
    );
}

#[test]
fn validate_accepts_the_dummy() {
    fmi2::validate(&INFO).unwrap();
    fmi2::validate(&common::CS_ONLY_INFO).unwrap();
}

/// One mutation of the dummy's variable list and the text the error must contain.
fn check_invalid(what: &str, mutate: impl Fn(&mut Vec<Variable>), expected: &str) {
    let mut vars = INFO.variables.to_vec();
    mutate(&mut vars);
    let info = ModelInfo {
        variables: Box::leak(vars.into_boxed_slice()),
        ..INFO
    };
    match fmi2::validate(&info) {
        Ok(()) => panic!("{what}: accepted"),
        Err(e) => assert!(
            e.contains(expected),
            "{what}: {e:?} does not contain {expected:?}"
        ),
    }
}

#[test]
fn validate_rejects_illegal_declarations() {
    use Causality as C;
    use Variability as V;
    check_invalid("duplicate name", |v| v[1].name = "tau", "duplicate name");
    check_invalid(
        "duplicate (type, vr)",
        |v| v[1].vr = 0,
        "duplicate value reference",
    );
    check_invalid(
        "start kind",
        |v| v[0].start = Start::Integer(1),
        "does not match type",
    );
    check_invalid(
        "constant parameter",
        |v| v[0].variability = V::Constant,
        "is not allowed",
    );
    check_invalid(
        "continuous parameter",
        |v| v[0].variability = V::Continuous,
        "is not allowed",
    );
    check_invalid(
        "fixed input",
        |v| v[2].variability = V::Fixed,
        "is not allowed",
    );
    check_invalid(
        "parameter approx",
        |v| v[0].initial = Some(Initial::Approx),
        "initial=approx is not allowed",
    );
    check_invalid(
        "input with initial",
        |v| v[2].initial = Some(Initial::Exact),
        "initial=exact is not allowed",
    );
    check_invalid(
        "calculated parameter exact",
        |v| v[9].initial = Some(Initial::Exact),
        "is not allowed",
    );
    check_invalid(
        "input without start",
        |v| v[2].start = Start::None,
        "start value is required",
    );
    check_invalid(
        "parameter without start",
        |v| v[0].start = Start::None,
        "start value is required",
    );
    check_invalid(
        "calculated with start",
        |v| v[3].start = Start::Real(0.0),
        "start value is not allowed",
    );
    check_invalid(
        "undeclared unit",
        |v| v[0].unit = Some("kg"),
        "not declared",
    );
    check_invalid("unit on Integer", |v| v[7].unit = Some("s"), "non-Real");
    check_invalid(
        "derivative of nothing",
        |v| v[5].derivative_of = Some(77),
        "not the value reference of a Real",
    );
    check_invalid(
        "derivative of a parameter",
        |v| v[5].derivative_of = Some(0),
        "not a continuous state",
    );
    check_invalid(
        "derivative of itself",
        |v| v[5].derivative_of = Some(5),
        "its own derivative",
    );
    check_invalid(
        "start outside bounds",
        |v| v[0].start = Start::Real(1e-6),
        "outside [min, max]",
    );
    check_invalid("min > max", |v| v[7].min = Some(5.0), "min 5 > max 3");
    check_invalid(
        "non-finite start",
        |v| v[1].start = Start::Real(f64::NAN),
        "not finite",
    );
    check_invalid(
        "independent Integer",
        |v| {
            v[7] = Variable {
                causality: C::Independent,
                variability: V::Continuous,
                start: Start::None,
                min: None,
                max: None,
                ..v[7]
            }
        },
        "independent variable must be a Real",
    );
    check_invalid(
        "two derivatives of one state",
        |v| {
            let mut d = v[5];
            d.name = "der2";
            d.vr = 50;
            v.push(d);
        },
        "two derivatives",
    );
}
