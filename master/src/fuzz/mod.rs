//! `uris fuzz`: a call-sequence fuzzer for FMI 2.0 FMUs.
//!
//! It drives an FMU's C functions directly with seeded random sequences of calls — legal ones
//! with sane arguments, legal ones with bad arguments, and calls the current state forbids —
//! and checks every answer against an oracle: its own reading of the FMI 2.0 state machines
//! (§2.1, §3.2.3 Model Exchange, §4.2.4 Co-Simulation), kept apart from the FMU's. It flags
//!
//! - an illegal call (or a call with bad arguments) that does not return `fmi2Error`,
//! - a legal call with sane arguments that fails on an instance in a known, sane state,
//! - a status outside the standard's values, and any `fmi2Fatal` (for a Rust FMU: a panic),
//! - a write past the length given to a getter or to `fmi2SerializeFMUstate`,
//! - a call that takes longer than the per-call bound,
//! - a crash (a signal, or the FMU ending the process) or a call that never returns.
//!
//! Each finding names the clause of FMI 2.0.5 it breaks. The caller's errors for which the
//! standard does not require `fmi2Error` (a blank instance name, a stop time before the start,
//! a NaN step, …) are not findings: an FMU that accepts one is noted under "the standard leaves
//! this open", the oracle follows the FMU and the instance is *tainted*.
//!
//! "Wild" arguments (large but affordable values, corrupted serialized states an FMU without a
//! checksum may take for real) may be accepted or refused; once one is accepted the instance is
//! tainted too: failures of later legal calls are no longer judged, until `fmi2Reset` or a
//! restored FMU state. After `fmi2Error` the oracle puts the instance in the Error state of the
//! standard. A call the standard forbids that the FMU took and that changes the state makes
//! the oracle *lost*: nothing more is judged on that instance until it is reset or restored.
//!
//! The campaign is a run of *sequences*, each one instance from `fmi2Instantiate` to
//! `fmi2FreeInstance`, seeded by the run's seed and its number (each call by the sequence's
//! seed and its index, so that a subset of a sequence's calls can be replayed). With
//! `isolate` (the command line's default) the sequences run in a worker process
//! (`isolate.rs`, `uris __fuzz-worker`): a crash or a hang is a finding with the calls that led
//! to it, minimized by replaying subsets, and the campaign goes on in a new worker.
//!
//! Hostile pointers (NULL, freed FMU states, stray addresses) are opt-in: passing them is
//! undefined behaviour the standard does not ask an FMU to survive.

mod calls;
mod generator;
mod isolate;
mod oracle;
mod subject;
mod values;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::import::Fmu;

use generator::{Facts, Rng};
use subject::{Fuzzer, Watch};

/// What to run.
#[derive(Clone, Debug)]
pub struct FuzzOptions {
    /// Number of FMI calls in all.
    pub calls: u64,
    /// Seed of the call generator: the same seed gives the same sequence of calls.
    pub seed: u64,
    /// A call taking longer is a finding; one that takes three times as long is a hang.
    pub call_timeout: Duration,
    /// Also pass NULL, freed and stray pointers (undefined behaviour: opt-in).
    pub hostile_pointers: bool,
    /// Run the sequences in worker processes (`uris __fuzz-worker`), so that a crash or a hang
    /// is a finding and the campaign goes on; in-process a hang ends the process.
    pub isolate: bool,
}

impl Default for FuzzOptions {
    fn default() -> Self {
        Self {
            calls: 20_000,
            seed: 1,
            call_timeout: Duration::from_secs(10),
            hostile_pointers: false,
            isolate: false,
        }
    }
}

/// What kind of defect a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum FindingKind {
    /// A forbidden call, or arguments the standard says the FMU refuses, not answered with
    /// `fmi2Error`.
    IllegalAccepted,
    /// A legal call with sane arguments failed on a sane instance.
    LegalRefused,
    /// A status that is not one of the standard's.
    BadStatus,
    /// `fmi2Fatal` (for a Rust FMU: a caught panic).
    Fatal,
    /// The FMU wrote past the length it was given.
    WritePastEnd,
    /// A call took longer than the per-call bound.
    Slow,
    /// `fmi2Instantiate` with sane arguments returned no instance.
    Instantiate,
    /// The process died inside a call (a signal, or the FMU called `exit`).
    Crash,
    /// A call did not return within three times the per-call bound.
    Hang,
}

/// One defect, with the calls that led to it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Finding {
    pub kind: FindingKind,
    pub function: String,
    /// The oracle's state of the instance before the call.
    pub state: String,
    pub detail: String,
    /// The clause of FMI 2.0.5 the answer breaks (empty for crashes, hangs and slow calls).
    pub clause: String,
    /// Index of the call in the whole run.
    pub call: u64,
    /// The sequence (instance) it happened in.
    pub sequence: u64,
    /// The last calls on this instance, oldest first (for a crash or a hang: the minimized
    /// sequence that still ends that way).
    pub recent: Vec<String>,
}

/// A caller's error the FMU accepted, for which the standard does not require `fmi2Error`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OpenNote {
    pub function: String,
    pub what: String,
    pub count: u64,
    pub first_call: u64,
}

/// Calls and answers of one function.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct FunctionStats {
    /// Calls made.
    pub calls: u64,
    /// Answers per status (`fmi2Instantiate`: an instance counts as OK, NULL as Error;
    /// `fmi2FreeInstance` returns nothing and has calls only).
    pub ok: u64,
    pub warning: u64,
    pub discard: u64,
    pub error: u64,
    pub fatal: u64,
    /// A value that is not an `fmi2Status`.
    pub invalid: u64,
    pub slowest: Duration,
}

/// The outcome of a run.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct FuzzReport {
    pub calls: u64,
    pub instances: u64,
    pub interfaces: Vec<String>,
    pub per_function: BTreeMap<String, FunctionStats>,
    pub findings: Vec<Finding>,
    /// Caller's errors the FMU accepted: not findings.
    pub open: Vec<OpenNote>,
    pub wall: Duration,
}

impl FuzzReport {
    /// Adds the counts, findings and notes of `other` (a later part of the same run).
    pub(crate) fn merge(&mut self, other: FuzzReport) {
        self.calls += other.calls;
        self.instances += other.instances;
        for (name, o) in other.per_function {
            let e = self.per_function.entry(name).or_default();
            e.calls += o.calls;
            e.ok += o.ok;
            e.warning += o.warning;
            e.discard += o.discard;
            e.error += o.error;
            e.fatal += o.fatal;
            e.invalid += o.invalid;
            e.slowest = e.slowest.max(o.slowest);
        }
        for f in other.findings {
            if self.findings.len() < 1000 {
                self.findings.push(f);
            }
        }
        for n in other.open {
            match self
                .open
                .iter_mut()
                .find(|m| m.function == n.function && m.what == n.what)
            {
                Some(m) => m.count += n.count,
                None => self.open.push(n),
            }
        }
    }

    /// A short text: totals, the calls per function and status, each finding with its clause
    /// and recent calls, and what the standard leaves open.
    #[must_use]
    pub fn text(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let slowest = self
            .per_function
            .iter()
            .max_by_key(|(_, st)| st.slowest)
            .map(|(f, st)| format!("{f} {:.1} ms", st.slowest.as_secs_f64() * 1e3))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{} calls on {} instances ({}) in {:.1} s; {} functions called; slowest call: {slowest}",
            self.calls,
            self.instances,
            self.interfaces.join(", "),
            self.wall.as_secs_f64(),
            self.per_function.len(),
        );
        let _ = writeln!(
            s,
            "calls per function and the status each answered (fmi2Instantiate: OK = an \
             instance, Error = NULL; fmi2FreeInstance returns nothing; invalid: not an \
             fmi2Status):"
        );
        let _ = writeln!(
            s,
            "{:<36} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
            "function", "calls", "OK", "Warning", "Discard", "Error", "Fatal", "invalid"
        );
        for (name, f) in &self.per_function {
            let _ = writeln!(
                s,
                "{name:<36} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
                f.calls, f.ok, f.warning, f.discard, f.error, f.fatal, f.invalid
            );
        }
        if self.findings.is_empty() {
            let _ = writeln!(s, "no findings");
        } else {
            let _ = writeln!(s, "{} findings:", self.findings.len());
            for f in self.findings.iter().take(20) {
                let state = if f.state.is_empty() {
                    String::new()
                } else {
                    format!(" (state {})", f.state)
                };
                let _ = writeln!(
                    s,
                    "  call {} (sequence {}): {:?} in {}{state}: {}",
                    f.call, f.sequence, f.kind, f.function, f.detail
                );
                if !f.clause.is_empty() {
                    let _ = writeln!(s, "      breaks {}", f.clause);
                }
                for r in &f.recent {
                    let _ = writeln!(s, "      {r}");
                }
            }
        }
        if !self.open.is_empty() {
            let _ = writeln!(
                s,
                "accepted, and the standard leaves this open (the caller's errors, for which \
                 FMI 2.0.5 does not require fmi2Error; not findings):"
            );
            for n in &self.open {
                let _ = writeln!(
                    s,
                    "  {}: {} ({} times, first at call {})",
                    n.function, n.what, n.count, n.first_call
                );
            }
        }
        s
    }
}

/// Runs the fuzzer on `fmu` (Co-Simulation, and Model Exchange when the FMU has it).
pub fn fuzz(fmu: &Fmu, options: &FuzzOptions) -> Result<FuzzReport, String> {
    if fmu.model_description().co_simulation.is_none() || fmu.library().cs_functions.is_none() {
        return Err(format!(
            "{}: the fuzzer drives the Co-Simulation interface, which this FMU does not have",
            fmu.path().display()
        ));
    }
    if options.isolate {
        return isolate::campaign(fmu, options);
    }
    run(fmu, options, &Part::Whole)
}

/// What part of a run a process runs.
pub(crate) enum Part {
    /// Everything, in this process, with the watchdog.
    Whole,
    /// In a worker: sequences from `first` on until `calls` calls, reported on stdout
    /// (`bad` runs the bad instantiations first).
    From { first: u64, bad: bool },
    /// In a worker: the calls `keep` of sequence `sequence` only.
    Replay { sequence: u64, keep: Vec<u64> },
}

/// The interfaces the fuzzer drives on `fmu`.
fn interfaces(fmu: &Fmu) -> (bool, Vec<String>) {
    let me_ok =
        fmu.model_description().model_exchange.is_some() && fmu.library().me_functions.is_some();
    let mut v = vec!["Co-Simulation".to_owned()];
    if me_ok {
        v.push("Model Exchange".to_owned());
    }
    (me_ok, v)
}

/// SplitMix64's mixing of `a` and `b`: the seed of a sequence, of a call.
fn mix(a: u64, b: u64) -> u64 {
    Rng(a ^ b.wrapping_mul(0x9e37_79b9_7f4a_7c15)).next()
}

fn run(fmu: &Fmu, options: &FuzzOptions, part: &Part) -> Result<FuzzReport, String> {
    let facts = Facts::of(fmu)?;
    let (me_ok, interfaces) = interfaces(fmu);
    let watch = Arc::new(Watch {
        deadline_ms: AtomicU64::new(0),
        call: Mutex::new(String::new()),
        done: AtomicBool::new(false),
    });
    let started = Instant::now();
    // In a worker the campaign's process watches the time; here a hung call cannot be unwound.
    let dog = matches!(part, Part::Whole).then(|| {
        let watch = Arc::clone(&watch);
        std::thread::spawn(move || {
            while !watch.done.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(50));
                let deadline = watch.deadline_ms.load(Ordering::SeqCst);
                if deadline != 0 && started.elapsed().as_millis() as u64 > deadline {
                    let call = watch.call.lock().map(|g| g.clone()).unwrap_or_default();
                    eprintln!(
                        "uris fuzz: {call} has not returned; the FMU hangs (finding: Hang; \
                         without --in-process the campaign would go on)"
                    );
                    // The hung call cannot be unwound: end the process at once, status 3.
                    // SAFETY: `_exit` ends the process without running anything else.
                    unsafe { libc::_exit(3) };
                }
            }
        })
    });
    let out: Option<Box<dyn std::io::Write>> = match part {
        Part::Whole => None,
        _ => Some(Box::new(std::io::stdout())),
    };
    let mut fz = Fuzzer {
        fmu,
        facts,
        rng: Rng(options.seed ^ 0x5eed_f00d),
        options: options.clone(),
        report: FuzzReport {
            interfaces,
            ..FuzzReport::default()
        },
        started,
        watch: Arc::clone(&watch),
        clean: true,
        last_name: "",
        sequence: 0,
        index: 0,
        out,
        reported_calls: 0,
        me_ok,
    };
    match part {
        Part::Whole | Part::From { .. } => {
            let (mut k, bad) = match part {
                Part::From { first, bad } => (*first, *bad),
                _ => (0, true),
            };
            if bad {
                fz.bad_instantiations();
                fz.flush_part();
            }
            while fz.total_calls() < options.calls {
                fz.sequence(k, None);
                fz.flush_part();
                k += 1;
            }
        }
        Part::Replay { sequence, keep } => {
            fz.sequence(*sequence, Some(keep));
            fz.flush_part();
        }
    }
    fz.emit("D");
    watch.done.store(true, Ordering::SeqCst);
    if let Some(dog) = dog {
        let _ = dog.join();
    }
    fz.report.wall = started.elapsed();
    Ok(fz.report)
}

/// `uris __fuzz-worker`: runs `part` of the run on `path` and reports on stdout (lines the
/// campaign reads: `Q` a sequence begins, `B` a call begins, `R` a call's answer, `S` a
/// sequence's report as JSON, `D` done). Returns the exit status.
pub fn worker(path: &std::path::Path, options: &FuzzOptions, part_args: WorkerPart) -> i32 {
    let part = match part_args {
        WorkerPart::From { first, bad } => Part::From { first, bad },
        WorkerPart::Replay { sequence, keep } => Part::Replay { sequence, keep },
    };
    let fmu = match Fmu::open(path) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{e}");
            return 2;
        }
    };
    match run(&fmu, options, &part) {
        Ok(_) => 0,
        Err(e) => {
            eprintln!("{e}");
            2
        }
    }
}

/// The part a worker runs (the command line's form of [`Part`]).
pub enum WorkerPart {
    From { first: u64, bad: bool },
    Replay { sequence: u64, keep: Vec<u64> },
}
