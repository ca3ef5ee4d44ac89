//! Shared by the `master_*` tests: a tiny C FMU (`tests/data/demo_fmu.c`) compiled with the
//! system C compiler, archives built from parts, `.ssd` files, and running the `uris` binary.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

pub const GUID: &str = "{d3m0-0000-0001}";

/// The demo FMU's modelDescription.xml; `z_dependencies` adds `dependencies` to output z.
pub fn model_description(z_dependencies: Option<&str>) -> String {
    let deps = z_dependencies
        .map(|d| format!(" dependencies=\"{d}\""))
        .unwrap_or_default();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="demo" guid="{GUID}" generationTool="hand">
  <CoSimulation modelIdentifier="demo" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories><Category name="logAll"/><Category name="logError"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.5"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="2" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="offset" valueReference="3" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="4" causality="parameter" variability="fixed"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="seed" valueReference="1" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="seed_out" valueReference="2" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="fail_status" valueReference="3" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="odd" valueReference="0" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <ScalarVariable name="terminate_after" valueReference="4" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/><Unknown index="3"{deps}/><Unknown index="6"/><Unknown index="8"/><Unknown index="10"/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"#
    )
}

/// A scratch directory under cargo's per-target temporary directory, unique per call.
pub fn scratch(tag: &str) -> tempfile::TempDir {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(base).unwrap();
    tempfile::Builder::new()
        .prefix(&format!("{tag}-"))
        .tempdir_in(base)
        .unwrap()
}

fn compile(out: &Path, extra: &[&str]) {
    compile_source("demo_fmu.c", out, extra);
}

/// Compiles `tests/data/<file>` to the shared library `out` with the extra flags.
pub fn compile_source(file: &str, out: &Path, extra: &[&str]) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file);
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let tmp = out.with_extension("so.partial");
    let status = Command::new(&cc)
        .args(["-shared", "-fPIC", "-O1", "-o"])
        .arg(&tmp)
        .arg(&src)
        .args(extra)
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {cc}: {e}"));
    assert!(status.success(), "compiling {} failed", src.display());
    std::fs::rename(&tmp, out).unwrap();
}

pub struct Binaries {
    _dir: tempfile::TempDir,
    /// The complete demo FMU binary.
    pub full: PathBuf,
    /// The same without `fmi2DoStep`.
    pub no_do_step: PathBuf,
    /// `fmi2GetVersion` "1.0", `fmi2GetTypesPlatform` "bogus".
    pub bad_version: PathBuf,
}

/// The demo binaries, compiled once per test process.
pub fn binaries() -> &'static Binaries {
    static B: OnceLock<Binaries> = OnceLock::new();
    B.get_or_init(|| {
        let dir = scratch("demo-so");
        let full = dir.path().join("demo.so");
        let no_do_step = dir.path().join("demo_no_step.so");
        compile(&full, &[]);
        compile(&no_do_step, &["-DOMIT_DO_STEP"]);
        let bad_version = dir.path().join("demo_bad_version.so");
        compile(&bad_version, &["-DBAD_VERSION"]);
        Binaries {
            _dir: dir,
            full,
            no_do_step,
            bad_version,
        }
    })
}

/// An archive entry.
pub enum Entry<'a> {
    File(&'a str, Vec<u8>),
    Symlink(&'a str, &'a str),
}

/// Writes a zip with `entries` to `path`.
pub fn write_zip(path: &Path, entries: &[Entry<'_>]) {
    let f = std::fs::File::create(path).unwrap();
    let mut z = zip::ZipWriter::new(f);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for e in entries {
        match e {
            Entry::File(name, bytes) => {
                z.start_file(*name, opts).unwrap();
                z.write_all(bytes).unwrap();
            }
            Entry::Symlink(name, target) => {
                z.add_symlink(*name, *target, opts).unwrap();
            }
        }
    }
    z.finish().unwrap();
}

/// A complete demo FMU at `dir/<name>.fmu`, with the given modelDescription text.
pub fn demo_fmu_with(dir: &Path, name: &str, md: &str) -> PathBuf {
    let path = dir.join(format!("{name}.fmu"));
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", md.as_bytes().to_vec()),
            Entry::File(
                "binaries/linux64/demo.so",
                std::fs::read(&binaries().full).unwrap(),
            ),
            Entry::File("resources/readme.txt", b"demo".to_vec()),
        ],
    );
    path
}

/// The bouncing ball's modelDescription.xml (Model Exchange only); `extra_interface` is put
/// after `<ModelExchange>` (e.g. a `<CoSimulation>` element naming a missing binary).
pub fn ball_model_description(stop_time: f64) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ball" guid="{{ba11-0000-0001}}" generationTool="hand" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="ball"/>
  <LogCategories><Category name="logError"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="{stop_time}" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous" initial="calculated"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="4" causality="parameter" variability="fixed"><Real start="9.81"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="5" causality="parameter" variability="fixed"><Real start="0.8"/></ScalarVariable>
    <ScalarVariable name="h0" valueReference="6" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="last_bounce_time" valueReference="7" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="tick_period" valueReference="8" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="last_tick_time" valueReference="9" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="bounces" valueReference="0" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="max_bounces" valueReference="1" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="ticks" valueReference="2" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="step_event_every" valueReference="3" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="step_events" valueReference="4" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="completed_steps" valueReference="5" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="level" valueReference="6" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="level_out" valueReference="7" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/><Unknown index="2"/><Unknown index="8"/><Unknown index="10"/><Unknown index="11"/><Unknown index="13"/><Unknown index="15"/><Unknown index="16"/><Unknown index="18"/></Outputs>
    <Derivatives><Unknown index="3"/><Unknown index="4"/></Derivatives>
    <InitialUnknowns><Unknown index="1"/><Unknown index="2"/><Unknown index="3"/><Unknown index="4"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#
    )
}

/// The bouncing ball binary (`tests/data/ball_fmu.c`), compiled once per test process.
pub fn ball_binary() -> &'static Path {
    static B: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &B.get_or_init(|| {
        let dir = scratch("ball-so");
        let so = dir.path().join("ball.so");
        compile_source("ball_fmu.c", &so, &["-lm"]);
        (dir, so)
    })
    .1
}

/// The bouncing ball FMU at `dir/<name>.fmu` with the given modelDescription text.
pub fn ball_fmu_with(dir: &Path, name: &str, md: &str) -> PathBuf {
    let path = dir.join(format!("{name}.fmu"));
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", md.as_bytes().to_vec()),
            Entry::File(
                "binaries/linux64/ball.so",
                std::fs::read(ball_binary()).unwrap(),
            ),
        ],
    );
    path
}

/// The bouncing ball FMU (Model Exchange only, stop time 3 s).
pub fn ball_fmu(dir: &Path) -> PathBuf {
    ball_fmu_with(dir, "ball", &ball_model_description(3.0))
}

/// Bounce times of the ball dropped from rest at `h0`: t_1 = sqrt(2 h0 / g),
/// t_(k+1) = t_k + 2 e^k v_1 / g with v_1 = g t_1; the first `n`.
pub fn bounce_times(h0: f64, g: f64, e: f64, n: usize) -> Vec<f64> {
    let t1 = (2.0 * h0 / g).sqrt();
    let v1 = g * t1;
    let mut out = vec![t1];
    for k in 1..n {
        let last = out[k - 1];
        out.push(last + 2.0 * e.powi(k as i32) * v1 / g);
    }
    out
}

pub fn demo_fmu(dir: &Path, name: &str) -> PathBuf {
    demo_fmu_with(dir, name, &model_description(None))
}

/// A component of [`ssd`]: name, source, parameters `(name, ssv type, value)`.
pub type ComponentSpec<'a> = (&'a str, &'a str, &'a [(&'a str, &'a str, &'a str)]);

/// An `.ssd` with components `(name, source, [(parameter, ssv type, value)])` and connections
/// `(from comp, from var, to comp, to var)`.
pub fn ssd(components: &[ComponentSpec<'_>], connections: &[(&str, &str, &str, &str)]) -> String {
    let mut s = String::from(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="test"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="test">
    <ssd:Elements>
"#,
    );
    for (name, source, params) in components {
        s.push_str(&format!("      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"{source}\">\n"));
        if !params.is_empty() {
            s.push_str("        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"initial\"><ssv:Parameters>\n");
            for (p, ty, v) in *params {
                s.push_str(&format!("          <ssv:Parameter name=\"{p}\"><ssv:{ty} value=\"{v}\"/></ssv:Parameter>\n"));
            }
            s.push_str("        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>\n");
        }
        s.push_str("      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (a, x, b, y) in connections {
        s.push_str(&format!(
            "      <ssd:Connection startElement=\"{a}\" startConnector=\"{x}\" endElement=\"{b}\" endConnector=\"{y}\"/>\n"
        ));
    }
    s.push_str("    </ssd:Connections>\n  </ssd:System>\n</ssd:SystemStructureDescription>\n");
    s
}

/// `dir/<file>`: demo FMU `src` whose `y` feeds input `u` of demo FMU `name`, which has the
/// parameters `params`; the demo FMU is written to `dir` as well.
pub fn demo_pair(dir: &Path, file: &str, name: &str, params: &[(&str, &str, &str)]) -> PathBuf {
    demo_fmu(dir, "demo");
    let path = dir.join(file);
    let text = ssd(
        &[("src", "demo.fmu", &[]), (name, "demo.fmu", params)],
        &[("src", "y", name, "u")],
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs the `uris` binary.
pub fn uris(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uris"))
        .args(args)
        .output()
        .expect("run the uris binary")
}

/// Asserts that `uris args` fails with exactly one stderr line containing every needle.
pub fn check_fails(args: &[&str], needles: &[&str]) -> String {
    let out = uris(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "uris {args:?} should fail; stderr: {stderr}"
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "exit code of uris {args:?}; stderr: {stderr}"
    );
    assert!(
        !stderr.contains("panicked"),
        "uris {args:?} panicked: {stderr}"
    );
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "one line on stderr for uris {args:?}, got: {stderr}"
    );
    assert!(lines[0].starts_with("uris: error: "), "{stderr}");
    for n in needles {
        assert!(
            stderr.contains(n),
            "stderr of uris {args:?} should contain {n:?}: {stderr}"
        );
    }
    stderr
}
