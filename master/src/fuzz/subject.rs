//! One instance under test, the watchdog's shared state, and the fuzzer's own state.

use std::io::Write as _;
use std::time::Instant;

use fmi2::types::*;

use super::generator::*;
use super::oracle::*;
use super::*;
use crate::import::logger::LogEnv;
use crate::import::{CsFunctions, Fmu, Functions, MeFunctions};

/// A saved FMU state the fuzzer holds, with the oracle as it was.
pub(super) struct Held {
    pub(super) ptr: fmi2FMUstate,
    pub(super) oracle: Oracle,
}

pub(super) struct Subject<'a> {
    pub(super) f: &'a Functions,
    pub(super) cs_f: &'a CsFunctions,
    pub(super) me_f: Option<&'a MeFunctions>,
    pub(super) c: fmi2Component,
    pub(super) oracle: Oracle,
    pub(super) held: Vec<Held>,
    pub(super) stale: Vec<fmi2FMUstate>,
    pub(super) blobs: Vec<(Vec<u8>, Oracle)>,
    pub(super) last_states: Option<Vec<f64>>,
    pub(super) recent: Vec<String>,
    pub(super) _log: Box<LogEnv>,
    pub(super) _callbacks: Box<fmi2CallbackFunctions>,
}

/// Elements appended to every output buffer; they must come back unchanged.
pub(super) const CANARY: usize = 4;
pub(super) const CANARY_F64: f64 = -7.77e77;

pub(super) fn canary_ok<T: PartialEq + Copy>(buf: &[T], n: usize, mark: T) -> bool {
    buf[n..].iter().all(|&x| x == mark)
}

/// Shared with the watchdog: the call in progress and when it must be over.
pub(super) struct Watch {
    pub(super) deadline_ms: AtomicU64,
    pub(super) call: Mutex<String>,
    pub(super) done: AtomicBool,
}

/// The fuzzer.
pub(super) struct Fuzzer<'a> {
    pub(super) fmu: &'a Fmu,
    pub(super) facts: Facts,
    pub(super) rng: Rng,
    pub(super) options: FuzzOptions,
    pub(super) report: FuzzReport,
    pub(super) started: Instant,
    pub(super) watch: Arc<Watch>,
    /// This call gets sane arguments only.
    pub(super) clean: bool,
    /// The function of the last timed call (its status is counted in its row).
    pub(super) last_name: &'static str,
    /// The sequence running and the index of its call being made.
    pub(super) sequence: u64,
    pub(super) index: u64,
    /// In a worker: where the lines for the campaign go.
    pub(super) out: Option<Box<dyn std::io::Write>>,
    /// Calls already reported (and taken out of `report`) by a worker.
    pub(super) reported_calls: u64,
    pub(super) me_ok: bool,
}

impl Fuzzer<'_> {
    /// Writes a line for the campaign (in a worker), flushed: the process may die next.
    pub(super) fn emit(&mut self, line: &str) {
        if let Some(out) = self.out.as_mut() {
            let line = line.replace('\n', " ");
            let _ = writeln!(out, "{line}").and_then(|()| out.flush());
        }
    }

    /// In a worker: hands the report so far to the campaign and starts a new one.
    pub(super) fn flush_part(&mut self) {
        if self.out.is_none() {
            return;
        }
        let part = FuzzReport {
            interfaces: self.report.interfaces.clone(),
            ..std::mem::take(&mut self.report)
        };
        self.report.interfaces.clone_from(&part.interfaces);
        self.reported_calls += part.calls;
        match serde_json::to_string(&part) {
            Ok(json) => self.emit(&format!("S {json}")),
            Err(e) => self.emit(&format!("X cannot encode the report: {e}")),
        }
    }

    pub(super) fn total_calls(&self) -> u64 {
        self.reported_calls + self.report.calls
    }

    /// Sequence `k`: an instance, its calls (only those of `keep` when given), its release.
    pub(super) fn sequence(&mut self, k: u64, keep: Option<&[u64]>) {
        self.sequence = k;
        self.emit(&format!("Q {k}"));
        let seed = mix(self.options.seed, k);
        self.rng = Rng(seed);
        let me = self.me_ok && k % 2 == 1;
        let budget = 50 + self.rng.below(400) as u64;
        let name = format!("fuzz{}", k + 1);
        let Some(mut s) = self.instantiate(me, &name, None) else {
            if self.report.findings.len() < 1000 {
                self.report.findings.push(Finding {
                    kind: FindingKind::Instantiate,
                    function: "fmi2Instantiate".into(),
                    state: String::new(),
                    detail: format!("returned NULL for {name} with the right GUID"),
                    clause: "FMI 2.0.5 §2.1.5, fmi2Instantiate".into(),
                    call: self.total_calls(),
                    sequence: k,
                    recent: Vec::new(),
                });
            }
            return;
        };
        let last = keep.and_then(|k| k.iter().max().copied());
        let mut alive = true;
        for i in 0..budget {
            match (keep, last) {
                (Some(keep), Some(last)) => {
                    if i > last {
                        break;
                    }
                    if !keep.contains(&i) {
                        continue;
                    }
                }
                (Some(_), None) => break,
                _ if self.total_calls() >= self.options.calls => break,
                _ => {}
            }
            self.index = i;
            self.rng = Rng(mix(seed, i + 1));
            if !self.one_call(&mut s) {
                alive = false;
                break;
            }
            if self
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
            self.timed("fmi2FreeInstance", || unsafe { free(c) });
        }
    }
}
