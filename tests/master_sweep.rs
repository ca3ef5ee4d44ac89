//! `uris sweep` through the binary and the packed FMUs (`cargo run --release -- pack` writes them
//! to `target/fmu/`; the project's test command packs before it runs the tests).

mod master_support;
mod uris_fmus;

use std::path::{Path, PathBuf};

use master_support::{check_fails, scratch, uris};

fn fmu_dir() -> PathBuf {
    uris_fmus::dir().to_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The CSV as rows of fields (no field of these tables is quoted but the error).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            // the error column is last and may be quoted with commas inside
            let (before, err) = match l.find(",\"") {
                Some(i) => (&l[..i], l[i + 1..].to_string()),
                None => {
                    let i = l.rfind(',').unwrap();
                    (&l[..i], l[i + 1..].to_string())
                }
            };
            let mut f: Vec<String> = before.split(',').map(String::from).collect();
            f.push(err);
            f
        })
        .collect();
    (head, rows)
}

fn field<'a>(head: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = head
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

#[test]
fn bad_sweeps_are_one_line_and_exit_1() {
    let dir = scratch("sweep-bad");
    let fmus = fmu_dir();
    let out = dir.path().join("out");
    let cases: &[(&str, &[&str])] = &[
        ("iterations = 10\nseeds = [1]\nitertions = 3\n", &["line 3", "unknown field `itertions`"]),
        (
            "iterations = 10\nseeds = [1]\n[[zip]]\n\"controller.tf_h_gamma\" = [0.3, 0.7]\n\"controller.tf_h_lambda\" = [0.4]\n",
            &["zip group 1", "has 2 values but controller.tf_h_lambda has 1"],
        ),
        // checked against the FMUs before anything runs
        (
            "iterations = 10\nseeds = [1]\n[grid]\n\"controller.tf_h_gama\" = [0.3]\n",
            &["no variable named \"tf_h_gama\""],
        ),
        (
            "iterations = 10\nseeds = [1]\nparams = [\"controller.epsilon_iterations=fast\"]\n",
            &["\"fast\" is not an Integer"],
        ),
        ("iterations = 10\nseeds = [1]\n[grid]\n\"sonar.range\" = [1]\n", &["unknown component \"sonar\""]),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&f, text).unwrap();
        let e = check_fails(
            &["sweep", s(&f), "--output", s(&out), "--fmu-dir", s(&fmus)],
            needles,
        );
        assert!(e.contains(s(&f)), "names the file: {e}");
        assert!(!out.join("results.csv").exists(), "nothing ran");
    }
    let good = dir.path().join("good.toml");
    std::fs::write(&good, "iterations = 10\nseeds = [1]\n").unwrap();
    check_fails(
        &["sweep", "no/such/sweep.toml", "--no-pack"],
        &["no/such/sweep.toml"],
    );
    check_fails(
        &[
            "sweep",
            s(&good),
            "--no-pack",
            "--address",
            "127.0.0.1:6379",
        ],
        &["--address needs --backend ray"],
    );
    check_fails(
        &["sweep", s(&good), "--no-pack", "--jobs", "0"],
        &["--jobs must be at least 1"],
    );
    check_fails(
        &[
            "sweep",
            s(&good),
            "--fmu-dir",
            s(&fmus),
            "--output",
            s(&out),
            "--backend",
            "ray",
            "--python",
            "no/such/python",
        ],
        &["cannot run no/such/python for the Ray backend"],
    );
    let not_python = dir.path().join("python");
    std::fs::write(
        &not_python,
        "#!/bin/sh\necho 'ModuleNotFoundError: No module named ray' >&2\nexit 1\n",
    )
    .unwrap();
    let mut perm = std::fs::metadata(&not_python).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o755);
    std::fs::set_permissions(&not_python, perm).unwrap();
    check_fails(
        &[
            "sweep",
            s(&good),
            "--fmu-dir",
            s(&fmus),
            "--output",
            s(&out),
            "--backend",
            "ray",
            "--python",
            s(&not_python),
        ],
        &["cannot import ray (ModuleNotFoundError: No module named ray)"],
    );
}

/// A small sweep: 2 values × 2 seeds that run, 2 episodes that fail on a missing scenario file.
/// Every row is in the table; the failed ones say why; a second run does only those again.
#[test]
fn a_local_sweep_writes_the_table_summary_and_figures_and_resumes() {
    let dir = scratch("sweep-local");
    let fmus = fmu_dir();
    let out = dir.path().join("out");
    let file = dir.path().join("study.toml");
    std::fs::write(
        &file,
        r#"
preset = "mission"
iterations = 400
window = 200
seeds = [3, 4]
[grid]
"controller.tf_h_gamma" = [0.3, 0.7]
[[zip]]
"vehicle.scenario" = ["", "no/such/pool.json"]
"#,
    )
    .unwrap();
    let args = [
        "sweep",
        s(&file),
        "--output",
        s(&out),
        "--fmu-dir",
        s(&fmus),
        "--jobs",
        "2",
        "--retries",
        "1",
    ];
    let o = uris(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}{stderr}");
    assert!(
        stdout.contains("sweep: 8 episodes (0 already done, 8 run"),
        "{stdout}"
    );
    assert!(stdout.contains(": 4 ok, 4 failed, 0 not run"), "{stdout}");
    let last = stderr.lines().last().unwrap();
    assert!(
        last.starts_with("uris: error: 4 of 8 episodes have no result"),
        "{stderr}"
    );

    let (head, rows) = csv(&out.join("results.csv"));
    assert_eq!(rows.len(), 8);
    assert_eq!(
        head[..10].join(","),
        "episode,id,preset,coordinator,seed,iterations,controller.tf_h_gamma,vehicle.scenario,status,oa_h_avg_reward"
    );
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(field(&head, r, "episode"), i.to_string());
        assert_eq!(field(&head, r, "seed"), ["3", "4"][i % 2]);
        let failing = field(&head, r, "vehicle.scenario") == "no/such/pool.json";
        if failing {
            assert_eq!(field(&head, r, "status"), "failed");
            let e = field(&head, r, "error");
            assert!(
                e.contains("failed after 2 attempts") && e.contains("pool.json"),
                "{e}"
            );
        } else {
            assert_eq!(field(&head, r, "status"), "ok");
            let view: f64 = field(&head, r, "target_in_view_pct").parse().unwrap();
            assert!((0.0..=100.0).contains(&view));
            let null_q: f64 = field(&head, r, "tf_h_null_q_pct").parse().unwrap();
            assert!(
                null_q > 50.0 && null_q < 100.0,
                "400 iterations leave most entries: {null_q}"
            );
            let wall: f64 = field(&head, r, "wall_time_s").parse().unwrap();
            assert!(wall > 0.0);
        }
    }
    // every episode has its own seed: seeds 3 and 4 of a point differ
    assert_ne!(rows[0][10..27], rows[1][10..27]);
    let (shead, srows) = csv(&out.join("summary.csv"));
    assert_eq!(srows.len(), 4, "one row per parameter point");
    assert_eq!(field(&shead, &srows[0], "episodes"), "2");
    assert_eq!(field(&shead, &srows[1], "failed"), "2");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("8 episodes: 4 parameter points × 2 seeds (seeds 3–4), 400 iterations"));
    for f in [
        "fig_controller_tf_h_gamma.png",
        "fig_vehicle_scenario.png",
        "sweep.toml",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(
        (summary["ok"].as_u64(), summary["failed"].as_u64()),
        (Some(4), Some(4))
    );

    // Again: the 4 done episodes are not run (their files are untouched), the failed ones are.
    let ok_file = out
        .join("episodes")
        .join(format!("{}.json", field(&head, &rows[0], "id")));
    let before = std::fs::read(&ok_file).unwrap();
    let o = uris(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("sweep: 8 episodes, 4 already in"),
        "{stderr}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("(4 already done, 4 run in"));
    assert_eq!(std::fs::read(&ok_file).unwrap(), before);

    // `uris sweep-episode` (what a Ray worker runs) gives the local thread's row, bit for bit.
    let list = uris(&["sweep", s(&file), "--list-episodes"]);
    assert!(list.status.success());
    let episodes: serde_json::Value = serde_json::from_slice(&list.stdout).unwrap();
    assert_eq!(episodes.as_array().unwrap().len(), 8);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_uris"))
        .args(["sweep-episode", "--fmu-dir", s(&fmus)])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write as _;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(episodes[5].to_string().as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    let mut a: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut b: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            out.join("episodes")
                .join(format!("{}.json", episodes[5]["id"].as_str().unwrap())),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(a["status"], "ok");
    a["wall_time_s"] = "".into();
    b["wall_time_s"] = "".into();
    assert_eq!(a, b);
}

/// A sweep's episode is an episode of `uris experiment`: the same seed gives the same indexes.
#[test]
fn a_sweep_episode_is_the_experiments_episode() {
    let dir = scratch("sweep-vs-experiment");
    let fmus = fmu_dir();
    let file = dir.path().join("one.toml");
    std::fs::write(
        &file,
        "preset = \"paper\"\ncoordinator = \"competitive\"\niterations = 300\nwindow = 100\nseeds = [7]\n",
    )
    .unwrap();
    let o = uris(&[
        "sweep",
        s(&file),
        "--output",
        s(&dir.path().join("sweep")),
        "--fmu-dir",
        s(&fmus),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = uris(&[
        "experiment",
        "--output",
        s(&dir.path().join("exp")),
        "--fmu-dir",
        s(&fmus),
        "--episodes",
        "1",
        "--iterations",
        "300",
        "--window",
        "100",
        "--seed",
        "7",
        "--coordinators",
        "competitive",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exp: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("exp/summary.json")).unwrap(),
    )
    .unwrap();
    let m = &exp["episodes"][0];
    let (head, rows) = csv(&dir.path().join("sweep/results.csv"));
    let r = &rows[0];
    let num = |name: &str| -> f64 { field(&head, r, name).parse().unwrap() };
    // summary.json is read back through serde_json, whose default float parsing may be off by
    // an ulp: equal to 1e-14 relative
    let same = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-14 * a.abs().max(1.0),
            "{what}: {a} vs {b}"
        );
    };
    for (j, l) in ["oa_h", "oa_v", "tf_h", "tf_v"].iter().enumerate() {
        let li = &m["learners"][j];
        assert_eq!(li["learner"], *l);
        same(
            num(&format!("{l}_null_q_pct")),
            li["null_q_pct"].as_f64().unwrap(),
            l,
        );
        same(
            num(&format!("{l}_iterations_pct")),
            li["iterations_pct"].as_f64().unwrap(),
            l,
        );
        match li["avg_reward"].as_f64() {
            Some(v) => same(num(&format!("{l}_avg_reward")), v, l),
            None => assert_eq!(field(&head, r, &format!("{l}_avg_reward")), ""),
        }
    }
    assert_eq!(num("collisions"), m["total_collisions"].as_f64().unwrap());
    same(
        num("target_in_view_pct"),
        100.0 * m["last_window"]["visible_share"].as_f64().unwrap(),
        "target in view",
    );
}
