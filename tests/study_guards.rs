//! The study commands' guards through the binary: `uris experiment` and `uris sweep` refuse a
//! bad input or a job too big in one line before they write anything (a file of its own: a test
//! here runs the binary while `master_uris` copies it, which `exec` refuses as a busy file).

/// `uris experiment` and `uris sweep` find a bad input or a job too big before they write
/// anything: one line, exit 1, and nothing in the current directory (the built-in FMUs are
/// unpacked into a private directory, not into `target/fmu`).
#[test]
fn experiment_and_sweep_check_everything_before_writing_anything() {
    let work = tempfile::tempdir().unwrap();
    let sweep_file = work.path().join("s.toml");
    std::fs::write(
        &sweep_file,
        "iterations = 10\nseeds = [1]\n[grid]\n\"controller.tf_h_gama\" = [0.3]\n",
    )
    .unwrap();
    let big_sweep = work.path().join("big.toml");
    std::fs::write(
        &big_sweep,
        "iterations = 1000000000\nseeds = { first = 1, count = 100 }\n",
    )
    .unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &[
                "experiment",
                "--episodes",
                "1000000",
                "--iterations",
                "100000",
            ],
            &["this experiment makes 4.00e11 FMU steps", "--force"],
        ),
        (
            &[
                "experiment",
                "--episodes",
                "20000",
                "--iterations",
                "100000",
            ],
            &[
                "this experiment would hold about",
                "GB of recorded series in memory",
                "--force",
            ],
        ),
        (
            &["experiment", "--ablation", "--ablation-episodes", "100000"],
            &["this ablation makes", "--ablation-episodes", "--force"],
        ),
        (
            &["experiment", "--scenario", "missing.json"],
            &["missing.json"],
        ),
        (
            &["experiment", "--param", "controller.epsilo=0.1"],
            &["no variable named \"epsilo\""],
        ),
        (&["sweep", "s.toml"], &["no variable named \"tf_h_gama\""]),
        (
            &["sweep", "big.toml"],
            &["this sweep makes 2.00e11 FMU steps", "--force"],
        ),
    ];
    for (args, needles) in cases {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_uris"))
            .args(*args)
            .current_dir(work.path())
            .env_remove("CARGO_TARGET_DIR")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "uris {args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "uris {args:?}: {stderr}");
        for n in *needles {
            assert!(stderr.contains(n), "uris {args:?}: {n:?} not in {stderr}");
        }
        assert!(
            out.stdout.is_empty(),
            "uris {args:?} printed {:?}",
            String::from_utf8_lossy(&out.stdout)
        );
        let mut left: Vec<String> = std::fs::read_dir(work.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            ["big.toml", "s.toml"],
            "uris {args:?} wrote something"
        );
    }
}
