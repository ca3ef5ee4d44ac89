//! The Q-table file: the controller's knowledge, saved and loaded in a versioned text format.
//!
//! ```text
//! URIS-QTABLES 1
//! table oa_h 143 25
//! <143 lines of 25 entries>
//! table oa_v 13 7
//! <13 lines of 7 entries>
//! table tf_h 220 45
//! <220 lines of 45 entries>
//! table tf_v 11 11
//! <11 lines of 11 entries>
//! end fnv1a64 <16 lowercase hex digits>
//! ```
//!
//! - Line 1 is the magic `URIS-QTABLES` and the format version (1).
//! - The four tables follow in the fixed order oa_h, oa_v, tf_h, tf_v, each introduced by
//!   `table <learner> <states> <actions>`; row `x` holds Q(x, a) for a = 0 … actions − 1,
//!   separated by single spaces. State and action indices are the mixed-radix codings of
//!   [`crate::learners`] (first variable most significant).
//! - An entry is a finite decimal number written so that it reads back to the identical f64
//!   (Rust's shortest round-trip form, possibly with an exponent, e.g. `-0.436`, `-1.5e-7`),
//!   or `.` for an entry never updated (whose Q is 0). `0.0` is an updated entry that is 0.
//! - The last line is `end fnv1a64 ` and the 64-bit FNV-1a hash, in hex, of every byte of the
//!   file before that line (newlines included). Lines end with `\n`.
//!
//! Loading checks everything — magic, version, order, learner names, dimensions, the entry
//! count of every row, each number, the hash, nothing after the end line — and an error names
//! the file, the line and the problem. A table is never silently empty.

use std::fmt::Write as _;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::learners::LEARNERS;
use crate::qlambda::QTable;

/// First token of line 1.
pub const MAGIC: &str = "URIS-QTABLES";
/// The format version this code writes and reads.
pub const VERSION: u32 = 1;

/// A table file that could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("Q-table file '{}': {problem}", path.display())]
pub struct TableError {
    pub path: PathBuf,
    pub problem: String,
}

/// 64-bit FNV-1a.
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The file text of four tables in [`LEARNERS`] order.
#[must_use]
pub fn to_text(tables: [&QTable; 4]) -> String {
    let mut s = format!("{MAGIC} {VERSION}\n");
    for (def, t) in LEARNERS.iter().zip(tables) {
        let _ = writeln!(s, "table {} {} {}", def.name, t.n_states, t.n_actions);
        for x in 0..t.n_states {
            for a in 0..t.n_actions {
                let i = x * t.n_actions + a;
                if a > 0 {
                    s.push(' ');
                }
                if t.updated[i] {
                    let _ = write!(s, "{:?}", t.q[i]);
                } else {
                    s.push('.');
                }
            }
            s.push('\n');
        }
    }
    let hash = fnv1a64(s.as_bytes());
    let _ = writeln!(s, "end fnv1a64 {hash:016x}");
    s
}

/// Parse file text into four tables in [`LEARNERS`] order; the error is the problem, with
/// its line number.
pub fn from_text(text: &str) -> Result<Vec<QTable>, String> {
    if text.is_empty() {
        return Err("the file is empty".into());
    }
    let mut lines = text
        .split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l));
    let offset = std::cell::Cell::new(0usize);
    let mut next = |what: &str| -> Result<(usize, &str), String> {
        match lines.next() {
            Some((n, l)) => {
                offset.set(offset.get() + l.len());
                if !l.ends_with('\n') {
                    return Err(format!(
                        "line {n}: truncated (no end of line) while reading {what}"
                    ));
                }
                Ok((n, l.trim_end_matches('\n')))
            }
            None => Err(format!(
                "truncated: the file ends where {what} was expected"
            )),
        }
    };
    let (_, first) = next("the header")?;
    let mut words = first.split(' ');
    if words.next() != Some(MAGIC) {
        return Err(format!(
            "line 1: not a URIS Q-table file (expected '{MAGIC} {VERSION}', found '{}')",
            clip(first)
        ));
    }
    match words.next().map(str::parse::<u32>) {
        Some(Ok(VERSION)) if words.next().is_none() => {}
        Some(Ok(v)) => {
            return Err(format!(
                "line 1: unsupported format version {v} (this controller reads version {VERSION})"
            ))
        }
        _ => return Err(format!("line 1: malformed header '{}'", clip(first))),
    }
    let mut tables = Vec::with_capacity(LEARNERS.len());
    for def in LEARNERS {
        let what = format!("the header of table {}", def.name);
        let (n, header) = next(&what)?;
        let fields: Vec<&str> = header.split(' ').collect();
        if fields.len() != 4 || fields[0] != "table" {
            if header.starts_with("end ") {
                return Err(format!(
                    "line {n}: table {} is missing (the file ends early)",
                    def.name
                ));
            }
            return Err(format!(
                "line {n}: expected 'table {} {} {}', found '{}'",
                def.name,
                def.n_states(),
                def.n_actions(),
                clip(header)
            ));
        }
        if fields[1] != def.name {
            return Err(format!("line {n}: expected table '{}' here, found table '{}' (tables must be oa_h, oa_v, tf_h, tf_v in order)", def.name, clip(fields[1])));
        }
        let dims = (fields[2].parse::<usize>(), fields[3].parse::<usize>());
        let (Ok(ns), Ok(na)) = dims else {
            return Err(format!(
                "line {n}: malformed dimensions '{} {}'",
                clip(fields[2]),
                clip(fields[3])
            ));
        };
        if (ns, na) != (def.n_states(), def.n_actions()) {
            return Err(format!(
                "line {n}: table {} is {ns} states × {na} actions in the file, but this controller's is {} × {} (mismatching learner definition)",
                def.name,
                def.n_states(),
                def.n_actions()
            ));
        }
        let mut q = Vec::with_capacity(ns * na);
        let mut updated = Vec::with_capacity(ns * na);
        for x in 0..ns {
            let (n, row) = next(&format!("row {x} of table {}", def.name))?;
            let mut count = 0;
            for token in row.split(' ') {
                count += 1;
                if count > na {
                    break;
                }
                if token == "." {
                    q.push(0.0);
                    updated.push(false);
                } else {
                    match token.parse::<f64>() {
                        Ok(v) if v.is_finite() => {
                            q.push(v);
                            updated.push(true);
                        }
                        _ => return Err(format!("line {n}: entry {} of row {x} of table {} is not a finite number: '{}'", count - 1, def.name, clip(token))),
                    }
                }
            }
            if count != na {
                return Err(format!(
                    "line {n}: row {x} of table {} has {count} entries, expected {na}",
                    def.name
                ));
            }
        }
        tables.push(QTable::from_parts(ns, na, q, updated).map_err(|e| e.to_string())?);
    }
    let hashed = offset.get();
    let (n, end) = next("the end line")?;
    let Some(hex) = end.strip_prefix("end fnv1a64 ") else {
        return Err(format!(
            "line {n}: expected the end line 'end fnv1a64 <hash>', found '{}'",
            clip(end)
        ));
    };
    let want = u64::from_str_radix(hex, 16)
        .map_err(|_| format!("line {n}: malformed hash '{}'", clip(hex)))?;
    let got = fnv1a64(&text.as_bytes()[..hashed]);
    if got != want {
        return Err(format!("line {n}: checksum mismatch (file says {want:016x}, content hashes to {got:016x}): the file is corrupt or was edited"));
    }
    if let Ok((n, _)) = next("nothing") {
        return Err(format!("line {n}: unexpected content after the end line"));
    }
    Ok(tables)
}

fn clip(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}

/// Largest Q table file read (bytes). The four paper tables in text are about 1 MB; this
/// leaves room for configurations with much finer state bins.
pub const MAX_TABLE_FILE_BYTES: u64 = 256 << 20;

/// Load the four tables of a file.
pub fn load(path: &Path) -> Result<Vec<QTable>, TableError> {
    let err = |problem: String| TableError {
        path: path.to_path_buf(),
        problem,
    };
    let io = |e: std::io::Error| {
        err(match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => format!("cannot read it: {e}"),
        })
    };
    // A regular file of bounded size: `/dev/zero`, a FIFO or a huge file is an error, not a hang.
    if !std::fs::metadata(path).map_err(io)?.is_file() {
        return Err(err("not a regular file".into()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_TABLE_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(io)?;
    if bytes.len() as u64 > MAX_TABLE_FILE_BYTES {
        return Err(err(format!(
            "larger than {MAX_TABLE_FILE_BYTES} bytes: not a Q table file"
        )));
    }
    let text =
        String::from_utf8(bytes).map_err(|_| err("not a text file (invalid UTF-8)".into()))?;
    from_text(&text).map_err(err)
}

/// Save four tables; the file is written next to its destination and renamed into place, so
/// an interrupted save never leaves a half-written file under `path`.
pub fn save(path: &Path, tables: [&QTable; 4]) -> Result<(), TableError> {
    let err = |problem: String| TableError {
        path: path.to_path_buf(),
        problem,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".part");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, to_text(tables)).map_err(|e| err(format!("cannot write it: {e}")))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(format!("cannot move it into place: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Config, Controller};

    fn trained() -> Controller {
        let mut c = Controller::new(Config::default()).unwrap();
        for k in 0..3000 {
            c.step(&crate::controller::tests::sensors_at(k));
        }
        c
    }

    #[test]
    fn round_trip_is_exact() {
        let c = trained();
        let text = to_text(c.tables());
        let back = from_text(&text).unwrap();
        for (a, b) in c.tables().iter().zip(&back) {
            assert_eq!(*a, b);
            assert_eq!(a.null_share(), b.null_share());
        }
        assert!(back.iter().all(|t| t.null_share() < 1.0));
        // Through a file.
        let dir = std::env::temp_dir().join(format!("uris-qtables-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("q.txt");
        c.save_tables(&path).unwrap();
        let mut d = Controller::new(Config::default()).unwrap();
        d.load_tables(&path).unwrap();
        assert_eq!(c.tables(), d.tables());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// `check(edit, expected words in the problem)`: the edited text is rejected with them.
    fn check(edit: impl Fn(String) -> String, want: &[&str]) {
        let text = edit(to_text(trained().tables()));
        let problem = from_text(&text).expect_err("corrupt text accepted");
        for w in want {
            assert!(problem.contains(w), "'{problem}' lacks '{w}'");
        }
    }

    fn rehash(text: String) -> String {
        let body = &text[..text.rfind("end fnv1a64").unwrap()];
        format!("{body}end fnv1a64 {:016x}\n", fnv1a64(body.as_bytes()))
    }

    #[test]
    fn corrupt_and_mismatching_files_are_rejected() {
        check(|_| String::new(), &["empty"]);
        check(
            |t| t.replacen("URIS-QTABLES 1", "QTABLES 1", 1),
            &["line 1", "not a URIS Q-table file"],
        );
        check(
            |t| t.replacen("URIS-QTABLES 1", "URIS-QTABLES 2", 1),
            &["version 2"],
        );
        check(|t| t[..t.len() / 2].to_string(), &["truncated"]);
        check(
            |t| t[..t.rfind("end").unwrap()].to_string(),
            &["truncated", "end line"],
        );
        check(
            |t| t.replacen("table oa_h 143 25", "table oa_h 143 24", 1),
            &["line 2", "mismatching"],
        );
        check(
            |t| rehash(t.replacen("table oa_v 13 7", "table tf_v 13 7", 1)),
            &["expected table 'oa_v'"],
        );
        // A number changed: the hash catches it.
        check(
            |t| {
                let i = t.find(" -").unwrap();
                format!("{}{}{}", &t[..i + 1], "-9", &t[i + 2..])
            },
            &["checksum mismatch"],
        );
        // A bad token, even with a recomputed hash.
        check(
            |t| rehash(t.replacen(" .", " x", 1)),
            &["not a finite number", "'x'"],
        );
        check(
            |t| rehash(t.replacen(" .", " NaN", 1)),
            &["not a finite number"],
        );
        // A row one entry short / long.
        check(
            |t| rehash(t.replacen(" .\n", "\n", 1)),
            &["entries, expected"],
        );
        check(
            |t| rehash(t.replacen(" .\n", " . .\n", 1)),
            &["entries, expected"],
        );
        // A table missing.
        check(
            |t| {
                let i = t.find("table tf_v").unwrap();
                rehash(format!("{}end fnv1a64 0\n", &t[..i]))
            },
            &["table tf_v is missing"],
        );
        check(|t| t + "more\n", &["after the end line"]);
    }

    #[test]
    fn load_names_the_file() {
        let missing = Path::new("no-such-dir/q-tables.txt");
        let e = load(missing).unwrap_err();
        assert!(
            e.to_string().contains("no-such-dir/q-tables.txt")
                && e.to_string().contains("no such file"),
            "{e}"
        );
        let dir = std::env::temp_dir().join(format!("uris-qtables-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.txt");
        std::fs::write(&path, "hello\n").unwrap();
        let mut c = Controller::new(Config::default()).unwrap();
        let before = c.clone();
        let e = c.load_tables(&path).unwrap_err();
        assert!(
            e.to_string().contains("bad.txt") && e.to_string().contains("not a URIS Q-table file"),
            "{e}"
        );
        assert_eq!(c, before, "a failed load must not change the tables");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
