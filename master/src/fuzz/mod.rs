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
//! - a call that takes longer than the per-call bound (a watchdog ends the process when a call
//!   never returns, naming it).
//!
//! "Wild" arguments (huge or odd values the model may reject later, corrupted serialized states
//! an FMU without a checksum may take for real) may be accepted or refused; once one is
//! accepted the instance is *tainted* and failures of later legal calls are no longer judged,
//! until `fmi2Reset` or a restored FMU state. After `fmi2Error` the oracle puts the instance in
//! the Error state of the standard (only getters, FMU-state functions, `fmi2Reset`,
//! `fmi2FreeInstance` and `fmi2SetDebugLogging` allowed).
//!
//! The fuzzer passes freed FMU states, other instances' states and stray pointers: an FMU that
//! reads them instead of refusing them may crash the process, which is itself a finding.

mod calls;
mod generator;
mod oracle;
mod subject;
mod values;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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
    /// A call taking longer is a finding; one that never returns ends the process.
    pub call_timeout: Duration,
    /// Also pass NULL, freed and stray pointers (an FMU that reads them may crash the process).
    pub hostile_pointers: bool,
}

impl Default for FuzzOptions {
    fn default() -> Self {
        Self {
            calls: 20_000,
            seed: 1,
            call_timeout: Duration::from_secs(10),
            hostile_pointers: true,
        }
    }
}

/// What kind of defect a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum FindingKind {
    /// A forbidden call, or bad arguments, answered with something other than `fmi2Error`.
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
    /// `fmi2Instantiate` with bad arguments returned an instance, or with good ones none.
    Instantiate,
}

/// One defect, with the calls that led to it.
#[derive(Clone, Debug)]
pub struct Finding {
    pub kind: FindingKind,
    pub function: &'static str,
    /// The oracle's state of the instance before the call.
    pub state: String,
    pub detail: String,
    /// Index of the call in the whole run.
    pub call: u64,
    /// The last calls on this instance, oldest first.
    pub recent: Vec<String>,
}

/// Calls and answers of one function.
#[derive(Clone, Copy, Debug, Default)]
pub struct FunctionStats {
    pub calls: u64,
    pub ok: u64,
    pub error: u64,
    pub other: u64,
    pub slowest: Duration,
}

/// The outcome of a run.
#[derive(Clone, Debug, Default)]
pub struct FuzzReport {
    pub calls: u64,
    pub instances: u64,
    pub interfaces: Vec<&'static str>,
    pub per_function: BTreeMap<&'static str, FunctionStats>,
    pub findings: Vec<Finding>,
    pub wall: Duration,
}

impl FuzzReport {
    /// A short text: totals, the slowest call, and each finding with its recent calls.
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
            "{:<36} {:>8} {:>8} {:>8} {:>8}",
            "function", "calls", "OK", "Error", "other"
        );
        for (name, f) in &self.per_function {
            let _ = writeln!(
                s,
                "{name:<36} {:>8} {:>8} {:>8} {:>8}",
                f.calls, f.ok, f.error, f.other
            );
        }
        if self.findings.is_empty() {
            let _ = writeln!(s, "no findings");
        } else {
            let _ = writeln!(s, "{} findings:", self.findings.len());
            for f in self.findings.iter().take(20) {
                let _ = writeln!(
                    s,
                    "  call {}: {:?} in {} (state {}): {}",
                    f.call, f.kind, f.function, f.state, f.detail
                );
                for r in &f.recent {
                    let _ = writeln!(s, "      {r}");
                }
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
    let facts = Facts::of(fmu)?;
    let me_ok =
        fmu.model_description().model_exchange.is_some() && fmu.library().me_functions.is_some();
    let watch = Arc::new(Watch {
        deadline_ms: AtomicU64::new(0),
        call: Mutex::new(String::new()),
        done: AtomicBool::new(false),
    });
    let started = Instant::now();
    let dog = {
        let watch = Arc::clone(&watch);
        std::thread::spawn(move || {
            while !watch.done.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(50));
                let deadline = watch.deadline_ms.load(Ordering::SeqCst);
                if deadline != 0 && started.elapsed().as_millis() as u64 > deadline {
                    let call = watch.call.lock().map(|g| g.clone()).unwrap_or_default();
                    eprintln!("uris fuzz: {call} has not returned; the FMU hangs (finding: Hang)");
                    // The hung call cannot be unwound: end the process at once, status 3.
                    // SAFETY: `_exit` ends the process without running anything else.
                    unsafe { libc::_exit(3) };
                }
            }
        })
    };
    let mut fz = Fuzzer {
        fmu,
        facts,
        rng: Rng(options.seed ^ 0x5eed_f00d),
        options: options.clone(),
        report: FuzzReport {
            interfaces: if me_ok {
                vec!["Co-Simulation", "Model Exchange"]
            } else {
                vec!["Co-Simulation"]
            },
            ..FuzzReport::default()
        },
        started,
        watch: Arc::clone(&watch),
        clean: true,
    };
    fz.bad_instantiations();
    let mut k = 0u64;
    while fz.report.calls < options.calls {
        let me = me_ok && k % 2 == 1;
        k += 1;
        let name = format!("fuzz{k}");
        let Some(mut s) = fz.instantiate(me, &name, None) else {
            return Err(format!("fmi2Instantiate of {name} returned NULL"));
        };
        let budget = 50 + fz.rng.below(400) as u64;
        let mut alive = true;
        for _ in 0..budget {
            if fz.report.calls >= options.calls {
                break;
            }
            if !fz.one_call(&mut s) {
                alive = false;
                break;
            }
            if fz
                .report
                .findings
                .last()
                .is_some_and(|f| f.kind == FindingKind::Fatal)
            {
                break;
            }
        }
        if alive {
            let (free, c) = (s.f.free_instance, s.c);
            // SAFETY: a live instance, freed once (its FMU states die with it).
            fz.timed("fmi2FreeInstance", || unsafe { free(c) });
        }
    }
    watch.done.store(true, Ordering::SeqCst);
    let _ = dog.join();
    fz.report.wall = started.elapsed();
    Ok(fz.report)
}
