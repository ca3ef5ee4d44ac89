//! `uris`: the command-line face of the master (`uris` library: run, info, fuzz, the
//! `--isolate` worker) and of the URIS study (`uris_study`: pack, mission, experiment, sweep,
//! bench). Flags are parsed into a validated config; every error becomes one line on stderr and
//! a non-zero exit code.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand, ValueEnum};
use uris::algorithm::{Algorithm, InterfaceChoice, RunConfig, SystemSource};
use uris::import::{Fmu, Verbosity};
use uris::integrator::Method;
use uris::system::ParamOverride;
use uris_study::experiment::{preset, Coordinator};
use uris_study::{fmus, CoordinationParam};

/// Writes to stdout; a closed pipe (`uris … | head`) is an error `main` turns into a quiet,
/// successful exit (after the destructors ran, so temporary directories are removed).
fn say_text(text: &str) -> uris::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| uris::Error::io(std::path::Path::new("standard output"), e))
}

macro_rules! say {
    ($($t:tt)*) => {
        say_text(&format!($($t)*))?
    };
}

macro_rules! sayln {
    ($($t:tt)*) => {
        say_text(&format!("{}\n", format!($($t)*)))?
    };
}

/// Set in the `--isolate` worker, whose master reports an FMU's `exit()` itself.
static IN_WORKER: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Set when `uris` itself ends the process; an `exit()` called by an FMU finds it unset.
static FINISHING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Runs at `exit()`: if it was not `uris` that exited, an FMU called `exit()` (which would
/// otherwise end the master silently with the FMU's status): say so and fail.
extern "C" fn exit_guard() {
    if !FINISHING.load(std::sync::atomic::Ordering::SeqCst)
        && !IN_WORKER.load(std::sync::atomic::Ordering::SeqCst)
    {
        eprintln!(
            "uris: error: an FMU ended the process by calling exit() (run with --isolate to keep \
             the master and the other episodes running)"
        );
        // SAFETY: ends the process at once, as the FMU asked, but with a failing status.
        unsafe { libc::_exit(1) };
    }
}

/// SIGINT/SIGTERM: ask the run to stop at its next step (it writes what was done and exits
/// 130); a second signal ends the process at once.
extern "C" fn on_interrupt(sig: libc::c_int) {
    uris::interrupt::request();
    // SAFETY: signal() is async-signal-safe; the next signal gets the default action.
    unsafe { libc::signal(sig, libc::SIG_DFL) };
}

fn finish(code: ExitCode) -> ExitCode {
    FINISHING.store(true, std::sync::atomic::Ordering::SeqCst);
    code
}

fn is_broken_pipe(e: &uris::Error) -> bool {
    matches!(e, uris::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe)
}

#[derive(Parser)]
#[command(
    name = "uris",
    version,
    about = "FMI 2.0 co-simulation master and the URIS AUV mission"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

/// A study [`Coordinator`] as the command line spells it (`--coordination`, `--coordinators`).
#[derive(Clone, Copy, ValueEnum)]
enum CoordinatorArg {
    Hybrid,
    Competitive,
    Cooperative,
}

impl From<CoordinatorArg> for Coordinator {
    fn from(c: CoordinatorArg) -> Self {
        match c {
            CoordinatorArg::Hybrid => Coordinator::Hybrid,
            CoordinatorArg::Competitive => Coordinator::Competitive,
            CoordinatorArg::Cooperative => Coordinator::Cooperative,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum AlgorithmArg {
    GaussSeidel,
    Jacobi,
}

#[derive(Clone, Copy, ValueEnum)]
enum VerbosityArg {
    Quiet,
    Error,
    Warning,
    Info,
}

#[derive(clap::Args)]
struct RunArgs {
    /// System: a .ssd file, a directory with SystemStructure.ssd, an .ssp archive, or a bare
    /// .fmu (one component named by its modelIdentifier) (default: the built-in URIS system)
    system: Option<PathBuf>,
    /// CSV of input signals: `time` then one column per input (`variable` for a bare .fmu,
    /// else `component.variable`); the value at t is the last row with time <= t
    #[arg(long)]
    input: Option<PathBuf>,
    /// Stop time in s (default: the system's, else the first FMU's DefaultExperiment)
    #[arg(long)]
    stop_time: Option<f64>,
    /// Communication step size in s (default: the system's baseStepSize, else the FMU's)
    #[arg(long)]
    step: Option<f64>,
    /// Start time in s (default: the system's, else 0)
    #[arg(long)]
    start_time: Option<f64>,
    /// Base seed: episode k sets `seed` = base + k on every component that has one
    #[arg(long)]
    seed: Option<i32>,
    /// Number of episodes (run in parallel threads)
    #[arg(long, default_value_t = 1)]
    episodes: usize,
    /// Worker threads (default: min(episodes, cores))
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory for episode_<k>.csv and summary.json
    #[arg(long, short, default_value = "results/run")]
    output: PathBuf,
    /// Sets every Integer parameter `coordination`
    #[arg(long, value_enum)]
    coordination: Option<CoordinatorArg>,
    /// Fixed-step algorithm: Gauss-Seidel in the order derived from the connections, or Jacobi
    #[arg(long, value_enum, default_value = "gauss-seidel")]
    algorithm: AlgorithmArg,
    /// Gauss-Seidel order, comma separated component names (default: derived from the
    /// connections, cycles broken at the component declared first)
    #[arg(long, value_delimiter = ',')]
    order: Option<Vec<String>>,
    /// Where component FMUs are looked up after the system's own directory (repeatable;
    /// default: the FMUs built into this program for the built-in system, else target/fmu)
    #[arg(long)]
    fmu_dir: Vec<PathBuf>,
    /// Variables to record, comma separated `component.variable` (default: all outputs)
    #[arg(long, value_delimiter = ',')]
    variables: Option<Vec<String>>,
    /// Record every N-th communication point
    #[arg(long, default_value_t = 1)]
    decimate: u64,
    /// Run even if the run would write more than 4 GB of CSV or make more than 1e11 FMU steps
    #[arg(long)]
    force: bool,
    /// Python interpreter whose runtime hosts pythonfmu FMUs (default: python3 on PATH)
    #[arg(long, value_name = "PYTHON")]
    python: Option<PathBuf>,
    /// Run each FMU instance in a worker process of its own: a crash, exit() or hang of an FMU
    /// fails that episode only, the other episodes and the results so far are kept
    #[arg(long)]
    isolate: bool,
    /// With --isolate: an FMU call not answered within SECONDS is a hang (the worker is killed)
    #[arg(long, value_name = "SECONDS", requires = "isolate")]
    fmu_timeout: Option<f64>,
    /// Log every FMI call to <output>/fmi_calls_<episode>.log
    #[arg(long)]
    log_fmi_calls: bool,
    /// Start value `component.variable=value` (repeatable; wins over the system's and the
    /// preset's)
    #[arg(long = "param", value_name = "COMP.VAR=VALUE")]
    params: Vec<ParamOverride>,
    /// Controller preset (`paper`, `mission`) as start values of the component `controller`
    #[arg(long)]
    preset: Option<String>,
    /// Also summarize the last N steps of each episode (Boolean outputs: share true; Integer
    /// outputs: change)
    #[arg(long, value_name = "N")]
    window: Option<u64>,
    /// Which FMU log messages are shown (info also switches FMU debug logging on)
    #[arg(long, value_enum, default_value = "warning")]
    verbosity: VerbosityArg,
    /// FMI interface: `cs` or `me` for every component (`me`: each one whose FMU has Model
    /// Exchange), or `COMPONENT=cs|me` for one (repeatable, wins). Default: Co-Simulation
    /// when the FMU has it, else Model Exchange
    #[arg(long, value_name = "cs|me|COMP=cs|me")]
    interface: Vec<String>,
    /// Integrator of Model Exchange components: euler, rk4 (fixed step) or dopri5 (adaptive
    /// Dormand-Prince 5(4) with error control) [default: dopri5]
    #[arg(long)]
    solver: Option<String>,
    /// Step of euler and rk4 in s (default: min(communication step, (stop - start)/1000))
    #[arg(long)]
    solver_step: Option<f64>,
    /// Relative tolerance of dopri5 [default: 1e-6]
    #[arg(long)]
    rtol: Option<f64>,
    /// Absolute tolerance of dopri5 (default: rtol x each state's nominal value)
    #[arg(long)]
    atol: Option<f64>,
}

#[derive(clap::Args)]
struct ExperimentArgs {
    /// Output directory: table3.md, table3.json, the figures, summary.json, q_tables/
    #[arg(long, short, default_value = "results/experiment")]
    output: PathBuf,
    /// Episodes per coordinator
    #[arg(long, default_value_t = 4)]
    episodes: usize,
    /// Iterations (communication steps) per episode
    #[arg(long, default_value_t = 100_000)]
    iterations: usize,
    /// Communication step in s
    #[arg(long, default_value_t = 1.0)]
    step: f64,
    /// Seed of the first episode; every episode of the run gets its own (seed, seed + 1, ...)
    #[arg(long, default_value_t = 1)]
    seed: i32,
    /// Coordinators to compare, comma separated
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "hybrid,competitive"
    )]
    coordinators: Vec<CoordinatorArg>,
    /// Convergence window and block length of the mission indexes, in iterations
    #[arg(long, default_value_t = 10_000)]
    window: usize,
    /// Scenario file for the vehicle (default: the FMU's resources/scenario.json)
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Directory holding uris_vehicle.fmu and uris_controller.fmu (then nothing is packed)
    #[arg(long)]
    fmu_dir: Option<PathBuf>,
    /// Skip packing (use the FMUs already in target/fmu)
    #[arg(long)]
    no_pack: bool,
    /// Start value `component.variable=value` for every episode (repeatable; after the preset's)
    #[arg(long = "param", value_name = "COMP.VAR=VALUE")]
    params: Vec<ParamOverride>,
    /// Controller preset: `paper` (Tables 1-3, the reproduction) or `mission`
    #[arg(long, default_value = "paper")]
    preset: String,
    /// Then also measure the `mission` preset without each of its steps (leave-one-out) and its steps
    /// cumulatively (hybrid coordinator): ablation_<N>k.md and .json in the output directory
    #[arg(long)]
    ablation: bool,
    /// Episodes per variant of the ablation (seeds --seed, --seed + 1, ...)
    #[arg(long, default_value_t = 40)]
    ablation_episodes: usize,
    /// Iterations per episode of the ablation (default: --iterations)
    #[arg(long)]
    ablation_iterations: Option<usize>,
    /// Run even if the experiment (or its ablation) would hold more than 4 GB of recorded
    /// series in memory or make more than 1e11 FMU steps
    #[arg(long)]
    force: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    Local,
    Ray,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// The sweep file: TOML (JSON when it ends in .json); see systems/sweep_example.toml
    file: PathBuf,
    /// Output directory: episodes/<id>.json, results.csv, summary.csv, summary.md, the figures,
    /// sweep.json. Episodes whose rows are already there are not run again
    #[arg(long, short, default_value = "results/sweep")]
    output: PathBuf,
    /// Where the episodes run: threads of this process, or one Ray task per episode
    #[arg(long, value_enum, default_value = "local")]
    backend: BackendArg,
    /// Address of a running Ray cluster (default: the driver starts a local Ray instance)
    #[arg(long)]
    address: Option<String>,
    /// Worker threads (local) or CPUs of the local Ray instance (default: every core)
    #[arg(long)]
    jobs: Option<usize>,
    /// Times a failed episode is run again before its row records the failure
    #[arg(long, default_value_t = 2)]
    retries: usize,
    /// Python with ray for the Ray driver (default: $URIS_PYTHON, ./.venv/bin/python, python3)
    #[arg(long)]
    python: Option<PathBuf>,
    /// Directory holding uris_vehicle.fmu and uris_controller.fmu (then nothing is packed)
    #[arg(long)]
    fmu_dir: Option<PathBuf>,
    /// Skip packing (use the FMUs already in target/fmu)
    #[arg(long)]
    no_pack: bool,
    /// Print the episodes of the sweep as JSON and run nothing
    #[arg(long)]
    list_episodes: bool,
    /// Run even if the sweep would hold more than 4 GB of recorded series in memory at once or
    /// make more than 1e11 FMU steps
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct WorldArgs {
    /// The world's seed (a non-negative integer)
    #[arg(long)]
    seed: u64,
    /// Write the JSON here (default: standard output)
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// The default pool's target path scaled to the pool, instead of a random closed loop
    #[arg(long)]
    scaled_path: bool,
    /// A uniform start heading instead of facing the target's start
    #[arg(long)]
    random_heading: bool,
}

fn world(a: WorldArgs) -> uris::Result<()> {
    use uris_study::worlds::worldgen;
    let rules = worldgen::WorldRules {
        random_path: !a.scaled_path,
        random_heading: a.random_heading,
        ..worldgen::WorldRules::default()
    };
    let text =
        worldgen::generate(a.seed, &rules).map_err(|e| uris::Error::Config(e.to_string()))?;
    match a.output {
        Some(p) => {
            std::fs::write(&p, text).map_err(|e| uris::Error::io(&p, e))?;
            sayln!("wrote {}", p.display());
        }
        None => say!("{text}"),
    }
    Ok(())
}

#[derive(clap::Args)]
struct EvaluateArgs {
    /// Worlds, comma separated: `default` (the default pool), a generated world's seed N, or a
    /// range A-B of them
    #[arg(long, default_value = "default")]
    worlds: String,
    /// Episode seeds, comma separated N or A-B (each world runs every seed)
    #[arg(long, default_value = "1-8")]
    seeds: String,
    /// Controller preset of the learned system
    #[arg(long, default_value = "mission")]
    preset: String,
    /// A controller parameter `name=value` on top of the preset (repeatable)
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Iterations (1 s steps) per episode
    #[arg(long, default_value_t = 100_000)]
    iterations: u64,
    /// The goal's final window, and the block length of the learning speed, in iterations
    #[arg(long, default_value_t = 10_000)]
    window: u64,
    /// Leave the fixed pilot out
    #[arg(long)]
    no_pilot: bool,
    /// Worker threads (default: every core)
    #[arg(long)]
    jobs: Option<usize>,
    /// Write evaluation.md and evaluation.json here
    #[arg(long, short)]
    output: Option<PathBuf>,
}

fn evaluate(a: EvaluateArgs) -> uris::Result<()> {
    use uris_study::worlds::{self, EvaluationConfig, Pilot};
    let config = |m: String| uris::Error::Config(m);
    let worlds_list = worlds::parse_worlds(&a.worlds).map_err(config)?;
    let seeds = worlds::parse_seeds(&a.seeds).map_err(config)?;
    let preset = preset::named(&a.preset).map_err(|e| config(format!("--preset: {e}")))?;
    let mut changes = Vec::new();
    for p in &a.params {
        let (k, v) = p
            .split_once('=')
            .ok_or_else(|| config(format!("--param '{p}' is not name=value")))?;
        let v: f64 = match v {
            "true" => 1.0,
            "false" => 0.0,
            v => v
                .parse()
                .map_err(|_| config(format!("--param {k}: '{v}' is not a number")))?,
        };
        changes.push((k.trim().to_string(), v));
    }
    if a.iterations == 0 || a.window == 0 || a.window > a.iterations {
        return Err(config(format!(
            "--window must be between 1 and --iterations ({}), got {}",
            a.iterations, a.window
        )));
    }
    if a.jobs == Some(0) {
        return Err(config("--jobs must be at least 1".into()));
    }
    let learned = Pilot::Learned { preset, changes };
    // the parameters checked before anything runs (`worlds::run` makes every world first)
    learned
        .controller(seeds[0])
        .map_err(|e| config(format!("--param: {e}")))?;
    let cfg = EvaluationConfig {
        iterations: a.iterations,
        window: a.window,
        block: a.window,
        jobs: a.jobs.unwrap_or_else(uris_study::pool::cores),
    };
    let started = std::time::Instant::now();
    let mut systems = vec![(
        learned.label(),
        worlds::run(&learned, &worlds_list, &seeds, &cfg).map_err(uris::Error::Other)?,
    )];
    if !a.no_pilot {
        systems.push((
            Pilot::Fixed.label(),
            worlds::run(&Pilot::Fixed, &worlds_list, &seeds, &cfg).map_err(uris::Error::Other)?,
        ));
    }
    let md = worlds::report_markdown(&systems, &cfg, &seeds);
    say!("{md}");
    sayln!(
        "{} episodes in {:.1} s wall",
        systems
            .iter()
            .map(|s| s.1.iter().map(|w| w.1.len()).sum::<usize>())
            .sum::<usize>(),
        started.elapsed().as_secs_f64()
    );
    if let Some(dir) = a.output {
        std::fs::create_dir_all(&dir).map_err(|e| uris::Error::io(&dir, e))?;
        let md_path = dir.join("evaluation.md");
        std::fs::write(&md_path, &md).map_err(|e| uris::Error::io(&md_path, e))?;
        let json_path = dir.join("evaluation.json");
        let json = worlds::report_json(&systems, &cfg, &seeds);
        std::fs::write(
            &json_path,
            serde_json::to_string_pretty(&json).unwrap_or_default(),
        )
        .map_err(|e| uris::Error::io(&json_path, e))?;
        sayln!("wrote {} and {}", md_path.display(), json_path.display());
    }
    Ok(())
}

fn sweep(a: SweepArgs) -> uris::Result<()> {
    use uris_study::sweep::{self, Backend, SweepConfig};
    let config = |m: String| uris::Error::Config(m);
    if a.list_episodes {
        let s = sweep::Sweep::from_file(&a.file).map_err(|e| config(format!("sweep {e}")))?;
        let text =
            serde_json::to_string_pretty(&s.episodes()).map_err(|e| config(e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    let backend = match a.backend {
        BackendArg::Local => Backend::Local,
        BackendArg::Ray => Backend::Ray,
    };
    if a.address.is_some() && backend == Backend::Local {
        return Err(config("--address needs --backend ray".into()));
    }
    if a.jobs == Some(0) {
        return Err(config("--jobs must be at least 1".into()));
    }
    if a.retries > 100 {
        return Err(config(format!("--retries {} is more than 100", a.retries)));
    }
    // the file first: a bad one is reported before anything is unpacked
    let file = sweep::Sweep::from_file(&a.file).map_err(|e| config(format!("sweep {e}")))?;
    sweep::size(&file, file.episodes().len(), a.jobs)
        .check(a.force)
        .map_err(|e| config(format!("sweep {}: {e}", a.file.display())))?;
    let (fmu_dir, _unpacked) = fmus::study_dir(a.fmu_dir, a.no_pack)?;
    let cfg = SweepConfig {
        file: a.file,
        output: a.output,
        backend,
        jobs: a.jobs,
        retries: a.retries,
        fmu_dir,
        ray: sweep::ray::RayOptions {
            address: a.address,
            python: a.python,
        },
        verbose: true,
        force: a.force,
    };
    let o = sweep::run(&cfg).map_err(|e| uris::Error::Other(e.to_string()))?;
    println!(
        "sweep: {} episodes ({} already done, {} run in {:.1} s wall): {} ok, {} failed, {} not run",
        o.episodes, o.resumed, o.run, o.wall_time_s, o.ok, o.failed, o.missing
    );
    println!("results in {}", cfg.output.display());
    if o.failed + o.missing > 0 {
        return Err(uris::Error::Other(format!(
            "{} of {} episodes have no result; their rows in {} say why (run the sweep again to retry them)",
            o.failed + o.missing,
            o.episodes,
            cfg.output.join("results.csv").display()
        )));
    }
    Ok(())
}

fn experiment(a: ExperimentArgs) -> uris::Result<()> {
    use uris_study::experiment::{self, ExperimentConfig};
    let mut cfg = ExperimentConfig::new(a.output);
    cfg.episodes = a.episodes;
    cfg.iterations = a.iterations;
    cfg.step = a.step;
    cfg.seed = a.seed;
    cfg.scenario = a.scenario;
    cfg.params = a.params;
    cfg.preset = a.preset;
    cfg.coordinators = a.coordinators.iter().map(|&c| c.into()).collect();
    cfg.coordinators.dedup();
    cfg.report.metrics.window = a.window;
    cfg.report.metrics.block = a.window;
    cfg.force = a.force;
    cfg.validate()
        .map_err(|e| uris::Error::Config(e.to_string()))?;
    let ablation = if a.ablation {
        let ab = experiment::ablation::AblationConfig {
            preset: preset::named("mission").map_err(uris::Error::Other)?,
            episodes: a.ablation_episodes.max(1),
            iterations: a.ablation_iterations.unwrap_or(cfg.iterations).max(1),
            step: cfg.step,
            seed: cfg.seed,
            fmu_dir: cfg.fmu_dir.clone(),
            scenario: cfg.scenario.clone(),
            params: cfg.params.clone(),
            metrics: cfg.report.metrics,
            verbose: true,
        };
        ab.size()
            .check(a.force)
            .map_err(|e| uris::Error::Config(e.to_string()))?;
        Some(ab)
    } else {
        None
    };
    let (fmu_dir, unpacked) = fmus::study_dir(a.fmu_dir, a.no_pack)?;
    cfg.fmus_built_in = unpacked.is_some();
    cfg.fmu_dir = fmu_dir;
    // the scenario and the start values against the FMUs, before anything is written
    experiment::check_inputs(&cfg).map_err(|e| uris::Error::Config(e.to_string()))?;
    let started = std::time::Instant::now();
    let summary = experiment::run(&cfg).map_err(|e| uris::Error::Other(e.to_string()))?;
    say!(
        "{}",
        experiment::summary_text(&summary, started.elapsed().as_secs_f64())
    );
    if let Some(mut ab) = ablation {
        use uris_study::experiment::ablation;
        ab.fmu_dir = cfg.fmu_dir.clone();
        let t = std::time::Instant::now();
        let results = ablation::run(&ab).map_err(|e| uris::Error::Other(e.to_string()))?;
        let pilot = ablation::pilot_reference(&ab).map_err(uris::Error::Other)?;
        for p in ablation::write(&cfg.output, &ab, &results, Some(&pilot))
            .map_err(|e| uris::Error::Other(e.to_string()))?
        {
            sayln!("wrote {}", p.display());
        }
        sayln!("ablation: {:.1} s wall", t.elapsed().as_secs_f64());
        for r in &results {
            sayln!(
                "  {:<40} target in view {:>5.1} % (min {:>5.1} %), late collisions in {} of {} episodes",
                r.variant.label,
                r.visible_pct.map_or(f64::NAN, |m| m.mean),
                r.visible_pct_min.unwrap_or(f64::NAN),
                r.episodes_with_late_collisions,
                r.episodes.len()
            );
        }
        let a = uris_study::worlds::aggregate(&pilot);
        sayln!(
            "  {:<40} target in view {:>5.1} % (min {:>5.1} %), late collisions in {} of {} episodes",
            "fixed pilot (reference)",
            100.0 * a.mean_in_view,
            100.0 * a.min_in_view,
            a.window_collision_episodes,
            a.episodes
        );
    }
    sayln!("results in {}", cfg.output.display());
    Ok(())
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a system of FMUs
    #[command(allow_negative_numbers = true)]
    Run(Box<RunArgs>),
    /// Show what an FMU declares: identity, capabilities, variables
    Info {
        fmu: PathBuf,
        /// Also load the binary and ask it for its FMI version and platform
        #[arg(long)]
        check_binary: bool,
    },
    /// Write the .fmu archives of uris_vehicle and uris_controller, built from the sources this
    /// program was compiled with
    Pack {
        /// Output directory (default: target/fmu)
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Pack, then run the URIS mission through the packed FMUs: one episode of 100,000 s (the
    /// paper's) with the `mission` preset, learning from empty tables; the summary shows the
    /// last 10,000 s
    #[command(allow_negative_numbers = true)]
    Mission {
        #[arg(long, short, default_value = "results/mission")]
        output: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: i32,
        /// Episode length in s (one iteration per second), the paper's 100,000; the `mission`
        /// preset's learning-rate schedule ends at 80,000 (for a longer episode set
        /// `--param controller.alpha_iterations` to about 0.8 of it)
        #[arg(long, default_value_t = 100_000.0)]
        stop_time: f64,
        /// Length of the summary's final window in s
        #[arg(long, default_value_t = 10_000)]
        window: u64,
        #[arg(long, value_enum, default_value = "hybrid")]
        coordination: CoordinatorArg,
        /// Skip packing (use the FMUs already in target/fmu)
        #[arg(long)]
        no_pack: bool,
        /// Controller preset: `mission` (the configuration that carries out the mission) or
        /// `paper` (Tables 1-3)
        #[arg(long, default_value = "mission")]
        preset: String,
        /// Start value `component.variable=value` (repeatable; after the preset's)
        #[arg(long = "param", value_name = "COMP.VAR=VALUE")]
        params: Vec<ParamOverride>,
    },
    /// The paper's experiment: episodes of every coordinator in parallel, Table 3 and the figures
    #[command(allow_negative_numbers = true)]
    Experiment(ExperimentArgs),
    /// (internal) the worker process of `run --isolate`: serves one FMU instance over stdin/stdout
    #[command(name = "__worker", hide = true)]
    Worker { binary: PathBuf },
    /// A study: the episodes of a sweep file (presets, coordinators, seeds, parameter grids) on
    /// local threads or on a Ray cluster, one results table, a summary per parameter point
    #[command(allow_negative_numbers = true)]
    Sweep(SweepArgs),
    /// Write a generated world (pool, pillars, blocks, target path, start) as scenario JSON;
    /// the vehicle FMU's `scenario` parameter also takes it as world:SEED
    #[command(allow_negative_numbers = true)]
    World(WorldArgs),
    /// The mission on many worlds and seeds, the fixed pilot beside the learned system: goals
    /// met (with Wilson intervals), time in view, collisions, each behavior's share of control
    #[command(allow_negative_numbers = true)]
    Evaluate(EvaluateArgs),
    /// One episode of a sweep (its JSON on stdin, as `sweep --list-episodes` prints them): prints
    /// its row as one line of JSON. What the Ray backend runs on the workers
    #[command(hide = true)]
    SweepEpisode {
        /// Directory holding uris_vehicle.fmu and uris_controller.fmu
        #[arg(long)]
        fmu_dir: PathBuf,
    },
    /// Drive an FMU with random FMI 2.0 call sequences and check every answer against the
    /// standard's state machines; exits 1 when something is found
    #[command(allow_negative_numbers = true)]
    Fuzz {
        fmu: PathBuf,
        /// Number of FMI calls
        #[arg(long, default_value_t = 20_000)]
        calls: u64,
        /// Seed of the call sequence
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A call taking longer (s) is a finding; three times this ends the run as a hang
        #[arg(long, default_value_t = 10.0)]
        call_timeout: f64,
        /// Also pass NULL, freed and stray pointers (undefined behaviour the standard does not
        /// ask an FMU to survive: a crash is then reported as a finding)
        #[arg(long)]
        hostile_pointers: bool,
        /// The default since hostile pointers are opt-in (kept for older scripts)
        #[arg(long, hide = true)]
        no_hostile_pointers: bool,
        /// Run the sequences in this process (faster; a crash or a hang ends the run)
        #[arg(long)]
        in_process: bool,
    },
    /// (internal) a worker of `fuzz`: runs sequences and reports each call on stdout
    #[command(name = "__fuzz-worker", hide = true)]
    FuzzWorker {
        fmu: PathBuf,
        #[arg(long)]
        seed: u64,
        #[arg(long)]
        call_timeout: f64,
        #[arg(long)]
        hostile_pointers: bool,
        #[arg(long, default_value_t = 0)]
        first: u64,
        #[arg(long, default_value_t = 0)]
        calls: u64,
        #[arg(long)]
        bad_instantiations: bool,
        /// Replay only these calls of sequence --first
        #[arg(long, value_delimiter = ',')]
        keep: Option<Vec<u64>>,
    },
    /// Time the URIS system through the .fmu archives and in-process against the Rust libraries
    #[command(allow_negative_numbers = true)]
    Bench {
        /// Steps per episode
        #[arg(long, default_value_t = 100_000)]
        steps: u64,
        /// Parallel episodes for the parallel measurement
        #[arg(long, default_value_t = 4)]
        episodes: usize,
        /// Directory holding uris_vehicle.fmu and uris_controller.fmu (default: the FMUs built
        /// into this program)
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
        /// Alternate the single-episode runs this many times and report the fastest
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
}

/// `uris run`: the master's configuration of the arguments, and the FMUs built into the program
/// when the built-in system may need them (kept until the run ends).
fn run_config(a: RunArgs) -> uris::Result<(RunConfig, Option<fmus::Unpacked>)> {
    if let Some(python) = &a.python {
        uris::import::python::set_interpreter(python);
    }
    let params =
        preset::with_preset(a.preset.as_deref(), &a.params).map_err(uris::Error::Config)?;
    let system = a.system.map_or(
        SystemSource::Builtin(&uris_study::URIS_SYSTEM),
        SystemSource::Path,
    );
    let (fmu_dirs, unpacked) = if !a.fmu_dir.is_empty() {
        (a.fmu_dir, None)
    } else if matches!(system, SystemSource::Builtin(_)) {
        // the FMUs this program was built with: made from the same sources as it
        let unpacked = fmus::Unpacked::new()?;
        (vec![unpacked.dir().to_owned()], Some(unpacked))
    } else {
        (vec![fmus::default_out_dir()], None)
    };
    let mut interface = InterfaceChoice::default();
    for i in &a.interface {
        interface.add(i)?;
    }
    let solver = match a.solver.as_deref() {
        None => None,
        Some("euler") => Some(Method::Euler),
        Some("rk4") => Some(Method::Rk4),
        Some("dopri5") => Some(Method::Dopri5),
        Some(other) => {
            return Err(uris::Error::Config(format!(
                "--solver {other:?}: expected euler, rk4 or dopri5"
            )))
        }
    };
    let cfg = RunConfig {
        interface,
        solver,
        solver_step: a.solver_step,
        rtol: a.rtol,
        atol: a.atol,
        system,
        fmu_dirs,
        start_time: a.start_time,
        stop_time: a.stop_time,
        step: a.step,
        seed: a.seed,
        episodes: a.episodes,
        jobs: a.jobs,
        algorithm: match a.algorithm {
            AlgorithmArg::GaussSeidel => Algorithm::GaussSeidel,
            AlgorithmArg::Jacobi => Algorithm::Jacobi,
        },
        start_values: a
            .coordination
            .map(|c| Arc::new(CoordinationParam(Coordinator::from(c).into())) as _)
            .into_iter()
            .collect(),
        sections: vec![Arc::new(uris_study::Learners)],
        params,
        variables: a.variables,
        decimate: a.decimate,
        force: a.force,
        isolate: a.isolate,
        fmu_timeout: a.fmu_timeout,
        output: Some(a.output),
        keep_series: false,
        log_fmi_calls: a.log_fmi_calls,
        verbosity: match a.verbosity {
            VerbosityArg::Quiet => Verbosity::Quiet,
            VerbosityArg::Error => Verbosity::Error,
            VerbosityArg::Warning => Verbosity::Warning,
            VerbosityArg::Info => Verbosity::Info,
        },
        diagnostics: uris_study::stderr_diagnostics(),
        fmu_log: None,
        progress: true,
        summary_window: a.window,
        progress_bar: None,
        order: a.order,
        input: a.input,
    };
    Ok((cfg, unpacked))
}

fn run(cfg: &RunConfig) -> uris::Result<()> {
    let result = uris::run_system(cfg)?;
    say!("{}", result.summary_text());
    if let Some(dir) = &cfg.output {
        sayln!("results in {}", dir.display());
    }
    Ok(())
}

fn info(path: &std::path::Path, check_binary: bool) -> uris::Result<()> {
    let text = if check_binary {
        let fmu = Fmu::open(path)?;
        uris::info::describe(fmu.model_description(), Some(&fmu))
    } else {
        let (_dir, md) = Fmu::read_description(path)?;
        uris::info::describe(&md, None)
    };
    say!("{text}");
    Ok(())
}

fn main_inner(cli: Cli) -> uris::Result<()> {
    match cli.command {
        Cmd::Run(a) => {
            let (cfg, _unpacked) = run_config(*a)?;
            cfg.validate()?;
            run(&cfg)
        }
        Cmd::Info { fmu, check_binary } => info(&fmu, check_binary),
        Cmd::Pack { out } => {
            let out = out.unwrap_or_else(fmus::default_out_dir);
            for p in fmus::write(&out)? {
                sayln!("wrote {}", p.display());
            }
            Ok(())
        }
        Cmd::Mission {
            output,
            seed,
            stop_time,
            coordination,
            no_pack,
            preset,
            params,
            window,
        } => {
            let fmu_dir = fmus::prepare_dir(None, no_pack, &mut |p| {
                sayln!("wrote {}", p.display());
                Ok(())
            })?;
            let mission = uris_study::mission::MissionConfig {
                output,
                seed,
                stop_time,
                window,
                coordinator: coordination.into(),
                preset,
                params,
                fmu_dir,
            };
            let cfg = mission.run_config().map_err(uris::Error::Config)?;
            cfg.validate()?;
            run(&cfg)?;
            sayln!("Q tables saved to {}", mission.q_tables().display());
            Ok(())
        }
        Cmd::Experiment(a) => experiment(a),
        Cmd::Worker { binary } => {
            // In the worker an FMU's exit() is reported by the master, which sees the process end.
            IN_WORKER.store(true, std::sync::atomic::Ordering::SeqCst);
            // Ctrl-C reaches the whole process group: the master decides how its workers end.
            // SAFETY: sets the disposition of two signals to "ignore"; no handler runs.
            unsafe {
                libc::signal(libc::SIGINT, libc::SIG_IGN);
                libc::signal(libc::SIGTERM, libc::SIG_IGN);
            }
            let code = uris::import::remote::serve(&binary);
            FINISHING.store(true, std::sync::atomic::Ordering::SeqCst);
            std::process::exit(code)
        }
        Cmd::Sweep(a) => sweep(a),
        Cmd::World(a) => world(a),
        Cmd::Evaluate(a) => evaluate(a),
        Cmd::SweepEpisode { fmu_dir } => {
            let mut text = String::new();
            std::io::Read::read_to_string(&mut std::io::stdin(), &mut text)
                .map_err(|e| uris::Error::Other(format!("reading the episode from stdin: {e}")))?;
            let row =
                uris_study::sweep::episode_row(&text, &fmu_dir).map_err(uris::Error::Other)?;
            println!("{row}");
            Ok(())
        }
        Cmd::Fuzz {
            fmu,
            calls,
            seed,
            call_timeout,
            hostile_pointers,
            no_hostile_pointers,
            in_process,
        } => {
            if !(call_timeout > 0.0 && call_timeout.is_finite()) {
                return Err(uris::Error::Config(format!(
                    "--call-timeout must be positive, got {call_timeout}"
                )));
            }
            let fmu = Fmu::open(&fmu)?;
            let options = uris::fuzz::FuzzOptions {
                calls,
                seed,
                call_timeout: std::time::Duration::try_from_secs_f64(call_timeout)
                    .unwrap_or(std::time::Duration::MAX),
                hostile_pointers: hostile_pointers && !no_hostile_pointers,
                isolate: !in_process,
            };
            let report = uris::fuzz::fuzz(&fmu, &options).map_err(uris::Error::Other)?;
            say!("{}", report.text());
            if report.findings.is_empty() {
                Ok(())
            } else {
                Err(uris::Error::Other(format!(
                    "{} findings in {}",
                    report.findings.len(),
                    fmu.path().display()
                )))
            }
        }
        Cmd::FuzzWorker {
            fmu,
            seed,
            call_timeout,
            hostile_pointers,
            first,
            calls,
            bad_instantiations,
            keep,
        } => {
            // An FMU's exit() is reported by the campaign, which sees the worker end.
            IN_WORKER.store(true, std::sync::atomic::Ordering::SeqCst);
            let options = uris::fuzz::FuzzOptions {
                calls,
                seed,
                call_timeout: std::time::Duration::try_from_secs_f64(call_timeout.max(1e-3))
                    .unwrap_or(std::time::Duration::MAX),
                hostile_pointers,
                isolate: false,
            };
            let part = match keep {
                Some(keep) => uris::fuzz::WorkerPart::Replay {
                    sequence: first,
                    keep,
                },
                None => uris::fuzz::WorkerPart::From {
                    first,
                    bad: bad_instantiations,
                },
            };
            let code = uris::fuzz::worker(&fmu, &options, part);
            FINISHING.store(true, std::sync::atomic::Ordering::SeqCst);
            std::process::exit(code)
        }
        Cmd::Bench {
            steps,
            episodes,
            fmu_dir,
            repeat,
        } => {
            let unpacked;
            let dir = match fmu_dir {
                Some(d) => d,
                None => {
                    unpacked = fmus::Unpacked::new()?;
                    unpacked.dir().to_owned()
                }
            };
            say!("{}", uris_study::bench::run(&dir, steps, episodes, repeat)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    // clap exits by itself for --help, --version and usage errors: the guard comes after.
    let cli = Cli::parse();
    // SAFETY: registers a plain function without arguments.
    unsafe { libc::atexit(exit_guard) };
    // SAFETY: installs a handler that only stores to an atomic and resets the disposition.
    unsafe {
        let handler = on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
    // A panic of the master itself ends the process through exit() as well: not an FMU's.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        FINISHING.store(true, std::sync::atomic::Ordering::SeqCst);
        default_hook(info);
    }));
    finish(match main_inner(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        // Whatever a command returns after Ctrl-C or SIGTERM (its own account of what was done,
        // or the error an interrupted step became) is reported as the interruption.
        Err(e) if uris::interrupt::requested() => {
            let text = uris::error::cut_long_words(&e.to_string().replace('\n', " "));
            match text.find("interrupted: ") {
                Some(i) => eprintln!("uris: {}", &text[i..]),
                None => eprintln!("uris: interrupted: {text}"),
            }
            ExitCode::from(uris::interrupt::EXIT_STATUS)
        }
        Err(e) => {
            let line = uris::error::cut_long_words(&e.to_string().replace('\n', " "));
            eprintln!("uris: error: {line}");
            ExitCode::FAILURE
        }
    })
}
