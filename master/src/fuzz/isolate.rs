//! The campaign in worker processes: each worker (`uris __fuzz-worker`) runs sequences and
//! reports each call before it makes it; a worker that dies (a signal, the FMU's `exit`) or
//! goes silent for three times the per-call bound (it is then killed) is a finding with the
//! calls that led to it, minimized by replaying subsets of the sequence in new workers, and
//! the campaign goes on with the next sequence in a new worker.

use std::io::{BufRead, BufReader, Read};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::{interfaces, Finding, FindingKind, FuzzOptions, FuzzReport};
use crate::import::Fmu;

/// How a worker ended.
enum End {
    /// It ran its part and said so.
    Done,
    /// It died inside call `index` (`function`) of `sequence`.
    Died {
        hang: bool,
        how: String,
        sequence: u64,
        index: u64,
        function: String,
        /// The answered calls of the sequence, oldest first, and the one it died in.
        calls: Vec<String>,
        /// Calls the sequence made (counted in no report).
        made: u64,
    },
}

struct Outcome {
    report: FuzzReport,
    end: End,
}

/// What a worker runs: sequences from `first` on, or a replay of `keep` of one sequence.
enum Job<'a> {
    From { first: u64, calls: u64, bad: bool },
    Replay { sequence: u64, keep: &'a [u64] },
}

fn signal_name(sig: i32) -> String {
    let name = match sig {
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        _ => return format!("signal {sig}"),
    };
    format!("signal {sig} ({name})")
}

/// Runs one worker on `path` to its end.
fn run_worker(
    exe: &Path,
    path: &Path,
    options: &FuzzOptions,
    job: &Job<'_>,
) -> Result<Outcome, String> {
    let mut cmd = Command::new(exe);
    cmd.arg("__fuzz-worker")
        .arg(path)
        .arg("--seed")
        .arg(options.seed.to_string())
        .arg("--call-timeout")
        .arg(options.call_timeout.as_secs_f64().to_string());
    if options.hostile_pointers {
        cmd.arg("--hostile-pointers");
    }
    match job {
        Job::From { first, calls, bad } => {
            cmd.args(["--first", &first.to_string(), "--calls", &calls.to_string()]);
            if *bad {
                cmd.arg("--bad-instantiations");
            }
        }
        Job::Replay { sequence, keep } => {
            let list: Vec<String> = keep.iter().map(u64::to_string).collect();
            cmd.args(["--first", &sequence.to_string(), "--keep", &list.join(",")]);
        }
    }
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start the fuzz worker {}: {e}", exe.display()))?;
    let stdout = child.stdout.take().ok_or("the fuzz worker has no stdout")?;
    let mut stderr = child.stderr.take().ok_or("the fuzz worker has no stderr")?;
    // The FMU may write to stderr: keep the last of it for a worker that cannot start.
    let err_reader = std::thread::spawn(move || {
        let mut all = Vec::new();
        let _ = stderr.read_to_end(&mut all);
        let text = String::from_utf8_lossy(&all).into_owned();
        text.lines().last().unwrap_or_default().to_owned()
    });
    let (tx, rx) = mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let silence = options
        .call_timeout
        .saturating_mul(3)
        .saturating_add(Duration::from_millis(500));
    let mut report = FuzzReport::default();
    let (mut sequence, mut index, mut function) = (None::<u64>, 0u64, String::new());
    let mut calls: Vec<String> = Vec::new();
    let mut made = 0u64;
    let mut done = false;
    let mut hang = false;
    loop {
        match rx.recv_timeout(silence) {
            Ok(line) => {
                let (tag, rest) = line.split_once(' ').unwrap_or((line.as_str(), ""));
                match tag {
                    "Q" => {
                        sequence = rest.parse().ok();
                        calls.clear();
                        made = 0;
                    }
                    "B" => {
                        let (i, f) = rest.split_once(' ').unwrap_or(("0", rest));
                        index = i.parse().unwrap_or(0);
                        f.clone_into(&mut function);
                        made += 1;
                    }
                    "R" => {
                        calls.push(rest.to_owned());
                        if calls.len() > 40 {
                            calls.remove(0);
                        }
                    }
                    "S" => {
                        let part: FuzzReport = serde_json::from_str(rest)
                            .map_err(|e| format!("the fuzz worker's report is garbled: {e}"))?;
                        report.merge(part);
                        sequence = None;
                    }
                    "D" => done = true,
                    _ => {}
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                hang = true;
                let _ = child.kill();
                break;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let status = child
        .wait()
        .map_err(|e| format!("waiting for the fuzz worker: {e}"))?;
    let _ = reader.join();
    let last_err = err_reader.join().unwrap_or_default();
    if done && !hang {
        return Ok(Outcome {
            report,
            end: End::Done,
        });
    }
    let Some(sequence) = sequence else {
        return Err(format!(
            "the fuzz worker ended outside a sequence ({status}){}",
            if last_err.is_empty() {
                String::new()
            } else {
                format!(": {last_err}")
            }
        ));
    };
    let how = if hang {
        format!(
            "did not return within {:.0} s (three times --call-timeout); the worker was killed",
            silence.as_secs_f64()
        )
    } else if let Some(sig) = status.signal() {
        format!(
            "the process was killed by {} inside this call",
            signal_name(sig)
        )
    } else {
        format!(
            "the FMU ended the process inside this call (exit status {})",
            status.code().unwrap_or(-1)
        )
    };
    Ok(Outcome {
        report,
        end: End::Died {
            hang,
            how,
            sequence,
            index,
            function,
            calls,
            made,
        },
    })
}

/// Replays subsets of calls `0..=index` of `sequence` and returns the smallest found that still
/// dies in `function` (the same way), with its calls; `None` if none does in the budget.
fn minimize(
    exe: &Path,
    path: &Path,
    options: &FuzzOptions,
    sequence: u64,
    index: u64,
    function: &str,
    hang: bool,
) -> Option<(Vec<u64>, Vec<String>)> {
    let started = Instant::now();
    // A hang costs three bounds per try: minimize only if that is cheap, and for less long.
    let budget = Duration::from_secs(if hang { 10 } else { 30 });
    if hang && options.call_timeout.saturating_mul(3) > Duration::from_secs(5) {
        return None;
    }
    let mut keep: Vec<u64> = (0..=index).collect();
    let mut best = None;
    let mut tries = 0;
    let dies = |keep: &[u64]| -> Option<Vec<String>> {
        let out = run_worker(exe, path, options, &Job::Replay { sequence, keep }).ok()?;
        match out.end {
            End::Died {
                hang: h,
                function: f,
                calls,
                ..
            } if h == hang && f == function => Some(calls),
            _ => None,
        }
    };
    let mut chunk = keep.len().div_ceil(2).max(1);
    loop {
        let mut i = 0;
        while i + 1 < keep.len() && tries < 48 && started.elapsed() < budget {
            let end = (i + chunk).min(keep.len() - 1);
            let candidate: Vec<u64> = keep[..i].iter().chain(&keep[end..]).copied().collect();
            tries += 1;
            if let Some(calls) = dies(&candidate) {
                keep = candidate;
                best = Some(calls);
            } else {
                i = end;
            }
        }
        if chunk == 1 || tries >= 48 || started.elapsed() >= budget {
            break;
        }
        chunk = chunk.div_ceil(2);
    }
    if best.is_none() {
        // Nothing removed: check that the whole prefix dies the same way.
        best = dies(&keep);
    }
    best.map(|calls| (keep, calls))
}

/// The whole campaign, in workers.
pub(super) fn campaign(fmu: &Fmu, options: &FuzzOptions) -> Result<FuzzReport, String> {
    let exe = crate::import::remote::worker_exe()?;
    let started = Instant::now();
    let path = fmu.path();
    let mut report = FuzzReport {
        interfaces: interfaces(fmu).1,
        ..FuzzReport::default()
    };
    let mut first = 0;
    let mut bad = true;
    let mut deaths = 0;
    while report.calls < options.calls || bad {
        let job = Job::From {
            first,
            calls: options.calls.saturating_sub(report.calls),
            bad,
        };
        let out = run_worker(&exe, path, options, &job)?;
        bad = false;
        report.merge(out.report);
        match out.end {
            End::Done => break,
            End::Died {
                hang,
                how,
                sequence,
                index,
                function,
                calls,
                made,
            } => {
                report.calls += made;
                report.instances += 1;
                deaths += 1;
                let mut recent = calls;
                let mut detail = how;
                // Minimize the first few; later deaths keep their last calls.
                if deaths <= 5 {
                    if let Some((keep, calls)) =
                        minimize(&exe, path, options, sequence, index, &function, hang)
                    {
                        detail.push_str(&format!(
                            "; minimized to {} of its {} calls (replay: sequence {sequence}, \
                             calls {})",
                            keep.len(),
                            index + 1,
                            keep.iter()
                                .map(u64::to_string)
                                .collect::<Vec<_>>()
                                .join(",")
                        ));
                        recent = calls;
                    }
                } else if recent.len() > 12 {
                    recent.drain(..recent.len() - 12);
                }
                recent.push(format!("{function} -> no answer"));
                report.findings.push(Finding {
                    kind: if hang {
                        FindingKind::Hang
                    } else {
                        FindingKind::Crash
                    },
                    function,
                    state: String::new(),
                    detail,
                    clause: String::new(),
                    call: report.calls,
                    sequence,
                    recent,
                });
                first = sequence + 1;
            }
        }
    }
    report.wall = started.elapsed();
    Ok(report)
}
