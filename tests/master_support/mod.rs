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
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/demo_fmu.c");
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
        Binaries {
            _dir: dir,
            full,
            no_do_step,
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
