//! Bad input at every layer gives one clear line on stderr, exit code 1, and no panic.

mod master_support;

use master_support::*;

fn p(path: &std::path::Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn not_a_zip() {
    let d = scratch("bad");
    let f = d.path().join("x.fmu");
    std::fs::write(&f, "this is not an archive").unwrap();
    check_fails(&["info", p(&f)], &["x.fmu", "not a zip archive"]);
}

#[test]
fn missing_file() {
    let d = scratch("bad");
    check_fails(
        &["info", p(&d.path().join("nope.fmu"))],
        &["nope.fmu", "No such file"],
    );
}

#[test]
fn zip_without_model_description() {
    let d = scratch("bad");
    let f = d.path().join("empty.fmu");
    write_zip(&f, &[Entry::File("resources/a.txt", b"a".to_vec())]);
    check_fails(&["info", p(&f)], &["empty.fmu", "no modelDescription.xml"]);
}

#[test]
fn malformed_model_description() {
    let d = scratch("bad");
    let f = d.path().join("bad_xml.fmu");
    let mut md = model_description(None);
    md.truncate(md.len() / 2);
    write_zip(&f, &[Entry::File("modelDescription.xml", md.into_bytes())]);
    check_fails(
        &["info", p(&f)],
        &["bad_xml.fmu", "modelDescription.xml:", "malformed XML"],
    );
    let f2 = d.path().join("mismatch.fmu");
    write_zip(&f2, &[Entry::File("modelDescription.xml", b"<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><ModelVariables></fmiModelDescription>".to_vec())]);
    check_fails(&["info", p(&f2)], &["mismatch.fmu", "malformed XML"]);
}

#[test]
fn missing_binary() {
    let d = scratch("bad");
    let f = d.path().join("nobin.fmu");
    write_zip(
        &f,
        &[Entry::File(
            "modelDescription.xml",
            model_description(None).into_bytes(),
        )],
    );
    check_fails(
        &["info", "--check-binary", p(&f)],
        &["nobin.fmu", "missing binary binaries/linux64/demo.so"],
    );
    // Without --check-binary, `uris info` reads the description only.
    let r = uris(&["info", p(&f)]);
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        out.contains("binary not loaded; --check-binary loads it"),
        "{out}"
    );
}

#[test]
fn model_identifier_must_be_a_file_name() {
    let d = scratch("bad");
    let f = d.path().join("escape.fmu");
    let md = model_description(None)
        .replace("modelIdentifier=\"demo\"", "modelIdentifier=\"../../demo\"");
    write_zip(&f, &[Entry::File("modelDescription.xml", md.into_bytes())]);
    check_fails(
        &["info", "--check-binary", p(&f)],
        &[
            "escape.fmu",
            "modelIdentifier \"../../demo\" is not a plain file name",
        ],
    );
}

#[test]
fn binary_that_is_not_a_library() {
    let d = scratch("bad");
    let f = d.path().join("junk.fmu");
    write_zip(
        &f,
        &[
            Entry::File("modelDescription.xml", model_description(None).into_bytes()),
            Entry::File("binaries/linux64/demo.so", b"not an ELF file".to_vec()),
        ],
    );
    check_fails(
        &["info", "--check-binary", p(&f)],
        &["junk.fmu", "cannot load binaries/linux64/demo.so"],
    );
}

#[test]
fn missing_symbol() {
    let d = scratch("bad");
    let f = d.path().join("nostep.fmu");
    write_zip(
        &f,
        &[
            Entry::File("modelDescription.xml", model_description(None).into_bytes()),
            Entry::File(
                "binaries/linux64/demo.so",
                std::fs::read(&binaries().no_do_step).unwrap(),
            ),
        ],
    );
    check_fails(
        &["info", "--check-binary", p(&f)],
        &[
            "nostep.fmu",
            "does not export the required function fmi2DoStep",
        ],
    );
}

#[test]
fn unsafe_archive_entries() {
    let d = scratch("bad");
    let md = model_description(None).into_bytes();
    let f = d.path().join("traversal.fmu");
    write_zip(
        &f,
        &[
            Entry::File("modelDescription.xml", md.clone()),
            Entry::File("../../evil.txt", b"x".to_vec()),
        ],
    );
    check_fails(&["info", p(&f)], &["traversal.fmu", "leaves the archive"]);
    let f = d.path().join("absolute.fmu");
    write_zip(
        &f,
        &[
            Entry::File("/tmp/evil.txt", b"x".to_vec()),
            Entry::File("modelDescription.xml", md.clone()),
        ],
    );
    check_fails(&["info", p(&f)], &["absolute.fmu", "absolute path"]);
    let f = d.path().join("link.fmu");
    write_zip(
        &f,
        &[
            Entry::File("modelDescription.xml", md),
            Entry::Symlink("resources/passwd", "/etc/passwd"),
        ],
    );
    check_fails(&["info", p(&f)], &["link.fmu", "symbolic link"]);
    assert!(
        !d.path().join("evil.txt").exists()
            && !std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
                .join("evil.txt")
                .exists()
    );
}

fn failing_system(dir: &std::path::Path, status: i32) -> std::path::PathBuf {
    let status = status.to_string();
    demo_pair(
        dir,
        "fail.ssd",
        "failing",
        &[
            ("fail_time", "Real", "1.2"),
            ("fail_status", "Integer", &status),
        ],
    )
}

#[test]
fn do_step_error_names_instance_call_and_time() {
    let d = scratch("bad");
    let sys = failing_system(d.path(), 3);
    let out = d.path().join("out");
    check_fails(
        &[
            "run",
            p(&sys),
            "--step",
            "0.5",
            "--stop-time",
            "3",
            "--verbosity",
            "quiet",
            "-o",
            p(&out),
        ],
        &[
            "failing: fmi2DoStep returned fmi2Error at t = 1",
            "(deliberate failure in the step from t = 1 (step 3))",
        ],
    );
    // With the default verbosity the FMU's own message is shown first, formatted by the shim.
    let r = uris(&[
        "run",
        p(&sys),
        "--step",
        "0.5",
        "--stop-time",
        "3",
        "-o",
        p(&out),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success());
    assert!(
        stderr.contains(
            "[failing] error logError: deliberate failure in the step from t = 1 (step 3)"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// Runs the failing system with the call log and returns it.
fn failing_calls(status: i32, needle: &str) -> String {
    let d = scratch("bad");
    let sys = failing_system(d.path(), status);
    let out = d.path().join("out");
    check_fails(
        &[
            "run",
            p(&sys),
            "--step",
            "0.5",
            "--stop-time",
            "3",
            "--verbosity",
            "quiet",
            "--log-fmi-calls",
            "-o",
            p(&out),
        ],
        &[needle],
    );
    std::fs::read_to_string(out.join("fmi_calls_1.log")).unwrap()
}

#[test]
fn after_fmi2_error_the_instance_is_only_freed() {
    let calls = failing_calls(3, "failing: fmi2DoStep returned fmi2Error at t = 1");
    assert!(
        calls.contains(
            "[failing] fmi2DoStep(currentCommunicationPoint=1, communicationStepSize=0.5) -> Error"
        ),
        "{calls}"
    );
    assert!(!calls.contains("[failing] fmi2Terminate"), "{calls}");
    assert!(calls.contains("[failing] fmi2FreeInstance()"), "{calls}");
    assert!(
        calls.contains("[src] fmi2Terminate() -> OK") && calls.contains("[src] fmi2FreeInstance()"),
        "{calls}"
    );
}

#[test]
fn after_fmi2_discard_the_instance_is_terminated_and_freed() {
    let calls = failing_calls(2, "failing: fmi2DoStep returned fmi2Discard at t = 1");
    assert!(
        calls.contains("[failing] fmi2Terminate() -> OK")
            && calls.contains("[failing] fmi2FreeInstance()"),
        "{calls}"
    );
    assert!(calls.contains("[src] fmi2Terminate() -> OK"), "{calls}");
}

#[test]
fn after_fmi2_fatal_the_instance_is_not_called_again() {
    let calls = failing_calls(4, "failing: fmi2DoStep returned fmi2Fatal at t = 1");
    let after: Vec<&str> = calls
        .lines()
        .skip_while(|l| !l.contains("-> Fatal"))
        .skip(1)
        .collect();
    assert!(
        !after.is_empty() && after.iter().all(|l| !l.starts_with("[failing]")),
        "{calls}"
    );
    assert!(
        calls.contains("[src] fmi2Terminate() -> OK") && calls.contains("[src] fmi2FreeInstance()"),
        "{calls}"
    );
}

#[test]
fn long_log_messages_are_formatted_whole() {
    let d = scratch("bad");
    demo_fmu(d.path(), "demo");
    let sys = d.path().join("long.ssd");
    std::fs::write(
        &sys,
        ssd(
            &[("chatty", "demo.fmu", &[("seed", "Integer", "4242")])],
            &[],
        ),
    )
    .unwrap();
    let r = uris(&[
        "run",
        p(&sys),
        "--stop-time",
        "1",
        "-o",
        p(&d.path().join("out")),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    let want = format!(
        "[chatty] warning logAll: long <{}> end 42",
        "x".repeat(3000)
    );
    assert!(stderr.lines().any(|l| l == want), "{stderr}");
}

fn run_ssd(dir: &std::path::Path, text: &str, needles: &[&str]) {
    demo_fmu(dir, "demo");
    let path = dir.join("sys.ssd");
    std::fs::write(&path, text).unwrap();
    check_fails(
        &[
            "run",
            p(&path),
            "--stop-time",
            "1",
            "-o",
            p(&dir.join("out")),
        ],
        needles,
    );
}

#[test]
fn ssd_errors() {
    let d = scratch("bad");
    let two = |conn: &[(&str, &str, &str, &str)]| {
        ssd(&[("a", "demo.fmu", &[]), ("b", "demo.fmu", &[])], conn)
    };
    run_ssd(
        d.path(),
        &two(&[("a", "nope", "b", "u")]),
        &[
            "component \"a\"",
            "no variable named \"nope\"",
            "connection a.nope -> b.u",
        ],
    );
    run_ssd(
        d.path(),
        &two(&[("a", "y", "c", "u")]),
        &["unknown component \"c\"", "connection a.y -> c.u"],
    );
    run_ssd(
        d.path(),
        &two(&[("a", "count", "b", "u")]),
        &["type mismatch", "a.count is Integer but b.u is Real"],
    );
    run_ssd(
        d.path(),
        &two(&[("a", "y", "b", "y")]),
        &["b.y is not an input"],
    );
    run_ssd(
        d.path(),
        &two(&[("a", "u", "b", "u")]),
        &["a.u is not an output"],
    );
    run_ssd(
        d.path(),
        &two(&[("a", "y", "b", "u"), ("a", "z", "b", "u")]),
        &["b.u is already connected to a.y"],
    );
    run_ssd(
        d.path(),
        &ssd(&[("a", "demo.fmu", &[("ofset", "Real", "1")])], &[]),
        &["no variable named \"ofset\"", "parameter a.ofset"],
    );
    run_ssd(
        d.path(),
        &ssd(&[("a", "demo.fmu", &[("offset", "Integer", "1")])], &[]),
        &[
            "parameter a.offset",
            "is Integer but the FMU variable is Real",
        ],
    );
    run_ssd(
        d.path(),
        &ssd(&[("a", "missing.fmu", &[])], &[]),
        &["component \"a\": cannot find \"missing.fmu\""],
    );
    run_ssd(
        d.path(),
        "<ssd:SystemStructureDescription",
        &["sys.ssd", "malformed XML"],
    );
}

#[test]
fn algebraic_loop_is_an_error_for_gauss_seidel() {
    let d = scratch("bad");
    demo_fmu_with(d.path(), "ft", &model_description(Some("1")));
    let path = d.path().join("loop.ssd");
    std::fs::write(
        &path,
        ssd(
            &[("a", "ft.fmu", &[]), ("b", "ft.fmu", &[])],
            &[("a", "z", "b", "u"), ("b", "z", "a", "u")],
        ),
    )
    .unwrap();
    let out = d.path().join("out");
    check_fails(
        &["run", p(&path), "--stop-time", "1", "-o", p(&out)],
        &["algebraic loop", "a.u -> a.z -> b.u -> b.z -> a.u"],
    );
    // Jacobi delays every connection by one step, so the same system runs.
    let r = uris(&[
        "run",
        p(&path),
        "--stop-time",
        "1",
        "--algorithm",
        "jacobi",
        "-o",
        p(&out),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn invalid_command_line_values() {
    let d = scratch("bad");
    let out = d.path().join("out");
    check_fails(
        &["run", "--episodes", "0", "-o", p(&out)],
        &["--episodes must be at least 1"],
    );
    check_fails(
        &["run", "--step=-1", "-o", p(&out)],
        &["--step -1 must be positive"],
    );
    check_fails(
        &["run", "--decimate", "0", "-o", p(&out)],
        &["--decimate must be at least 1"],
    );
    check_fails(
        &["run", "--variables", "novar", "-o", p(&out)],
        &["\"novar\" is not component.variable"],
    );
    check_fails(
        &["run", p(&d.path().join("none.ssd")), "-o", p(&out)],
        &["none.ssd", "No such file"],
    );
    demo_fmu(d.path(), "demo");
    let sys = d.path().join("one.ssd");
    std::fs::write(&sys, ssd(&[("a", "demo.fmu", &[])], &[])).unwrap();
    check_fails(
        &[
            "run",
            p(&sys),
            "--param",
            "a.offset=abc",
            "--verbosity",
            "error",
            "-o",
            p(&out),
        ],
        &["--param a.offset", "\"abc\" is not a finite Real"],
    );
    check_fails(
        &[
            "run",
            p(&sys),
            "--param",
            "a.y=1",
            "--verbosity",
            "error",
            "-o",
            p(&out),
        ],
        &["y has causality Output", "cannot be set"],
    );
    check_fails(
        &[
            "run",
            p(&sys),
            "--variables",
            "a.nope",
            "--verbosity",
            "error",
            "-o",
            p(&out),
        ],
        &["no variable named \"nope\"", "--variables"],
    );
    check_fails(
        &[
            "run",
            p(&sys),
            "--coordination",
            "hybrid",
            "--verbosity",
            "error",
            "-o",
            p(&out),
        ],
        &["no component has an Integer parameter `coordination`"],
    );
    check_fails(
        &[
            "run",
            p(&sys),
            "--stop-time",
            "0",
            "--verbosity",
            "error",
            "-o",
            p(&out),
        ],
        &["stop time 0 must be after the start time 0"],
    );
}

#[test]
fn a_call_log_that_cannot_be_written_is_an_error() {
    let d = scratch("calllog");
    let sys = demo_pair(d.path(), "sys.ssd", "b", &[]);
    let out = d.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // The episode's call log lands on a full disk.
    std::os::unix::fs::symlink("/dev/full", out.join("fmi_calls_1.log")).unwrap();
    let r = uris(&[
        "run",
        p(&sys),
        "--log-fmi-calls",
        "--stop-time",
        "1",
        "--step",
        "0.5",
        "-o",
        p(&out),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("uris: error"))
        .collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].contains("fmi_calls_1.log") && errors[0].contains("No space left"),
        "{stderr}"
    );
}

/// `uris run ARGS -o OUT` on the built-in URIS system: the one error line, and whether OUT exists.
fn uris_error(args: &[&str]) -> (String, bool) {
    let d = scratch("param");
    let out = d.path().join("out");
    let mut all = vec!["run", "-o", p(&out)];
    if !args.contains(&"--stop-time") {
        all.extend(["--stop-time", "2"]);
    }
    all.extend_from_slice(args);
    let r = uris(&all);
    let stderr = String::from_utf8_lossy(&r.stderr).into_owned();
    assert_eq!(r.status.code(), Some(1), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    (stderr, out.exists())
}

#[test]
fn params_are_checked_before_anything_is_written() {
    for (param, needle) in [
        ("controller.epsilon=5", "above the maximum 1"),
        ("controller.epsilon=-1", "below the minimum 0"),
        ("controller.epsilon=1e400", "not a finite Real"),
        ("controller.epsilon=nan", "not a finite Real"),
        ("vehicle.sonar_noise_sd=inf", "not a finite Real"),
        ("controller.nosuch=1", "no variable named \"nosuch\""),
    ] {
        let (line, wrote) = uris_error(&["--param", param]);
        assert!(
            line.contains("--param controller") || line.contains("--param vehicle"),
            "{line}"
        );
        assert!(line.contains(needle), "{param}: {line}");
        // In the user's terms: no temporary path of the master's.
        assert!(
            !line.contains("/tmp") && !line.contains("uris-fmus-"),
            "{line}"
        );
        assert!(!wrote, "{param}: the output directory was made");
    }
}

#[test]
fn numbers_of_any_size_are_short_in_messages() {
    for args in [&["--step", "1e-300"][..], &["--stop-time", "1e300"][..]] {
        let (line, _) = uris_error(args);
        assert!(line.len() < 200, "{args:?}: {line}");
        assert!(
            line.contains("e300") || line.contains("e-300") || line.contains("e3"),
            "{line}"
        );
    }
    // A long path is cut, not echoed whole.
    let long = format!("/{}/x.fmu", "d".repeat(5000));
    let r = uris(&["info", &long]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.len() < 400, "{stderr}");
}

#[test]
fn a_huge_fmu_timeout_is_no_timeout() {
    let d = scratch("timeout");
    let sys = demo_pair(d.path(), "sys.ssd", "b", &[]);
    let r = uris(&[
        "run",
        p(&sys),
        "--isolate",
        "--fmu-timeout",
        "1e300",
        "--stop-time",
        "1",
        "--step",
        "0.5",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn a_binary_of_another_version_or_platform_is_refused() {
    let d = scratch("version");
    let fmu = d.path().join("old.fmu");
    write_zip(
        &fmu,
        &[
            Entry::File("modelDescription.xml", model_description(None).into_bytes()),
            Entry::File(
                "binaries/linux64/demo.so",
                std::fs::read(&binaries().bad_version).unwrap(),
            ),
        ],
    );
    for args in [
        vec!["run", p(&fmu), "--stop-time", "1", "--step", "0.5"],
        vec!["info", "--check-binary", p(&fmu)],
    ] {
        let r = uris(&args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains("\"1.0\"") && stderr.contains("\"bogus\""),
            "{stderr}"
        );
    }
    // Without --check-binary, info reads the description only and succeeds.
    assert!(uris(&["info", p(&fmu)]).status.success());
}

#[test]
fn first_hour_errors_are_one_line_in_the_users_terms() {
    let d = scratch("first-hour");
    let file = d.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let w = d.path().join("w");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["run", "--episodes", "-1"],
            "invalid value '-1' for '--episodes",
        ),
        (vec!["run", "--stop-time", "2", "-o", p(&file)], "--output"),
        (
            vec!["experiment", "--iterations", "100", "--output", p(&file)],
            "exists and is not a directory",
        ),
        (
            vec![
                "experiment",
                "--window",
                "0",
                "--iterations",
                "100",
                "--output",
                p(&w),
            ],
            "--window must be at least 1",
        ),
        (
            vec!["info", p(d.path())],
            "is a directory; an FMU is a .fmu file",
        ),
    ];
    for (args, needle) in cases {
        let r = uris(&args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{args:?}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("os error"), "{args:?}: {stderr}");
    }
    // The file named as --output is untouched, and nothing was made for the bad window.
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    assert!(!w.exists());
}
