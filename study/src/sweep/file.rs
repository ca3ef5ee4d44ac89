//! The sweep file (TOML, or JSON with the same keys) and its expansion into episodes.
//!
//! ```toml
//! preset = "mission"                 # or a list: every preset is an axis value
//! coordinator = ["hybrid", "competitive"]
//! iterations = 5000                  # communication steps of `step` s per episode
//! seeds = { first = 1, count = 4 }   # or a list: seeds = [1, 2, 3, 4]
//! params = ["controller.epsilon=0.05"]   # the same for every episode
//! worlds = { first = 1, count = 5 }  # generated worlds: an axis over vehicle.scenario = world:N
//!
//! [grid]                             # Cartesian product: every key is an axis
//! "controller.tf_h_gamma" = [0.3, 0.7]
//!
//! [[zip]]                            # one axis: the lists advance together
//! "controller.oa_h_act_range" = [2, 3]
//! "controller.oa_v_act_range" = [2, 3]
//! ```
//!
//! Episodes are presets × coordinators × grid keys (in name order) × zip groups (in file order)
//! × seeds, the seed varying fastest. Every episode carries its own seed, so a parameter point's
//! episodes are the same seeds whatever ran them, and points are compared seed by seed.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::coordination::Coordinator;
use crate::experiment::{episode_record::MetricsConfig, preset};
use uris::system::ParamOverride;

/// A value of a parameter list: written into the `--param` text as the file has it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
enum Scalar {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl Scalar {
    fn text(&self) -> String {
        match self {
            Scalar::Bool(b) => b.to_string(),
            Scalar::Int(i) => i.to_string(),
            // Rust's shortest representation that reads back as the same number
            Scalar::Float(f) => format!("{f}"),
            Scalar::Text(s) => s.clone(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Seeds {
    List(Vec<i64>),
    Range { first: i64, count: i64 },
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Zip {
    One(BTreeMap<String, Vec<Scalar>>),
    Many(Vec<BTreeMap<String, Vec<Scalar>>>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    preset: Option<OneOrMany>,
    coordinator: Option<OneOrMany>,
    iterations: i64,
    step: Option<f64>,
    window: Option<i64>,
    seeds: Seeds,
    #[serde(default)]
    params: Vec<String>,
    #[serde(default)]
    grid: BTreeMap<String, Vec<Scalar>>,
    zip: Option<Zip>,
    /// Generated worlds: an axis over `vehicle.scenario` = `world:N` (a list, or first/count).
    worlds: Option<Seeds>,
}

/// Why a sweep file was refused: one line, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct SweepFileError {
    pub file: String,
    pub message: String,
}

/// One swept parameter: `component.variable` and its values, in order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Axis {
    pub name: String,
    pub values: Vec<String>,
}

/// A validated sweep file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sweep {
    pub presets: Vec<String>,
    pub coordinators: Vec<Coordinator>,
    pub iterations: usize,
    pub step: f64,
    /// Convergence window (and block) of the indexes, iterations.
    pub window: usize,
    pub seeds: Vec<i32>,
    /// Start values of every episode, after the preset's.
    pub params: Vec<String>,
    /// Swept parameters: every grid key is an axis of its own; the keys of one zip group are
    /// one axis whose lists advance together.
    pub axes: Vec<Vec<Axis>>,
}

/// One episode of a sweep: what `uris sweep-episode` reads and every backend runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Position in the expansion (0-based).
    pub index: usize,
    /// 16 hex digits of a hash of [`Episode::key`]: the name of its result file.
    pub id: String,
    /// Everything that determines the episode's result, as text.
    pub key: String,
    pub preset: String,
    pub coordinator: Coordinator,
    pub seed: i32,
    pub iterations: usize,
    pub step: f64,
    pub window: usize,
    /// The swept parameters' values, in the order of [`Sweep::swept_names`].
    pub point: Vec<String>,
    /// Every `component.variable=value` after the preset's: the fixed ones, then the swept ones.
    pub params: Vec<String>,
}

impl Episode {
    /// The start values of the episode: the preset's, then [`Episode::params`].
    pub fn overrides(&self) -> Result<Vec<ParamOverride>, String> {
        let user: Vec<ParamOverride> = self
            .params
            .iter()
            .map(|p| p.parse())
            .collect::<Result<_, uris::system::ParamSyntaxError>>()
            .map_err(|e| e.to_string())?;
        preset::with_preset(Some(&self.preset), &user)
    }

    /// The key its fields give: equal to [`Episode::key`] unless the episode was altered
    /// between the expansion and the run.
    #[must_use]
    pub fn key_of_fields(&self) -> String {
        episode_key(
            &self.preset,
            self.coordinator,
            self.seed,
            self.iterations,
            self.step,
            self.window,
            &self.params,
        )
    }

    #[must_use]
    pub fn metrics_config(&self) -> MetricsConfig {
        MetricsConfig {
            window: self.window,
            block: self.window,
        }
    }
}

/// FNV-1a, 64 bits: a stable name for an episode's key (the key itself is checked on resume).
#[must_use]
pub fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl Sweep {
    /// Reads and validates a sweep file (`.json` as JSON, anything else as TOML).
    pub fn from_file(path: &Path) -> Result<Self, SweepFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SweepFileError {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let json = path.extension().is_some_and(|e| e == "json");
        Self::parse(&text, json).map_err(|message| SweepFileError { file, message })
    }

    /// Parses and validates the text of a sweep file.
    pub fn parse(text: &str, json: bool) -> Result<Self, String> {
        let raw: Raw = if json {
            serde_json::from_str(text).map_err(|e| e.to_string())?
        } else {
            toml::from_str(text).map_err(|e| {
                let msg = e.message().trim().replace('\n', " ");
                match e.span() {
                    Some(s) => format!("line {}: {msg}", line_of(text, s.start)),
                    None => msg,
                }
            })?
        };
        Self::validate(raw)
    }

    fn validate(raw: Raw) -> Result<Self, String> {
        let many = |v: Option<OneOrMany>, default: &str| match v {
            None => vec![default.to_string()],
            Some(OneOrMany::One(s)) => vec![s],
            Some(OneOrMany::Many(v)) => v,
        };
        let presets = many(raw.preset, "paper");
        if presets.is_empty() {
            return Err("`preset` is an empty list".into());
        }
        for p in &presets {
            preset::named(p)?;
        }
        let mut coordinators = Vec::new();
        for c in many(raw.coordinator, "hybrid") {
            coordinators.push(match c.as_str() {
                "hybrid" => Coordinator::Hybrid,
                "competitive" => Coordinator::Competitive,
                "cooperative" => Coordinator::Cooperative,
                _ => {
                    return Err(format!(
                        "`coordinator`: no coordinator '{c}' (there are: hybrid, competitive, cooperative)"
                    ))
                }
            });
        }
        if coordinators.is_empty() {
            return Err("`coordinator` is an empty list".into());
        }
        if raw.iterations < 1 || raw.iterations > 1_000_000_000 {
            return Err(format!(
                "`iterations` must be between 1 and 10^9, got {}",
                raw.iterations
            ));
        }
        let iterations = raw.iterations as usize;
        let step = raw.step.unwrap_or(1.0);
        if !(step > 0.0 && step.is_finite()) {
            return Err(format!(
                "`step` must be a positive number of seconds, got {step}"
            ));
        }
        let window = match raw.window {
            None => 10_000.min(iterations),
            Some(w) if w >= 1 => (w as usize).min(iterations),
            Some(w) => return Err(format!("`window` must be at least 1, got {w}")),
        };
        let seeds: Vec<i64> = match raw.seeds {
            Seeds::List(v) => v,
            Seeds::Range { first, count } => {
                if !(1..=10_000_000).contains(&count) {
                    return Err(format!(
                        "`seeds`: count must be between 1 and 10^7, got {count}"
                    ));
                }
                (0..count).map(|k| first.saturating_add(k)).collect()
            }
        };
        if seeds.is_empty() {
            return Err("`seeds` is empty".into());
        }
        let mut seen = std::collections::BTreeSet::new();
        for s in &seeds {
            if i32::try_from(*s).is_err() {
                return Err(format!("`seeds`: {s} is not a 32-bit integer"));
            }
            if !seen.insert(*s) {
                return Err(format!("`seeds`: {s} appears twice"));
            }
        }
        let seeds: Vec<i32> = seeds.into_iter().map(|s| s as i32).collect();

        // Names: every parameter is set once, by the fixed list or by one axis.
        let mut names: BTreeMap<String, &'static str> = BTreeMap::new();
        let mut claim = |name: &str, by: &'static str| -> Result<(), String> {
            let p: ParamOverride = format!("{name}=0")
                .parse()
                .map_err(|_| format!("{by}: {name:?} is not component.variable"))?;
            if p.variable.contains('=') {
                return Err(format!("{by}: {name:?} is not component.variable"));
            }
            if p.variable == "seed" || p.variable == "coordination" {
                return Err(format!(
                    "{by}: {name} is set by the `{}` key, not as a parameter",
                    if p.variable == "seed" {
                        "seeds"
                    } else {
                        "coordinator"
                    }
                ));
            }
            if let Some(other) = names.insert(name.to_string(), by) {
                return Err(format!("{name} is set twice (in {other} and in {by})"));
            }
            Ok(())
        };
        for p in &raw.params {
            let o: ParamOverride = p.parse().map_err(|e: uris::system::ParamSyntaxError| {
                format!("`params`: {}", e.to_string().trim_start_matches("--param "))
            })?;
            claim(&format!("{}.{}", o.component, o.variable), "`params`")?;
        }
        let texts = |name: &str, v: &[Scalar], by: &str| -> Result<Vec<String>, String> {
            if v.is_empty() {
                return Err(format!("{by}: {name} has no values"));
            }
            let t: Vec<String> = v.iter().map(Scalar::text).collect();
            for (i, a) in t.iter().enumerate() {
                if t[..i].contains(a) {
                    return Err(format!("{by}: {name} lists {a} twice"));
                }
            }
            Ok(t)
        };
        let mut axes = Vec::new();
        if let Some(w) = &raw.worlds {
            let seeds: Vec<i64> = match w {
                Seeds::List(l) => l.clone(),
                Seeds::Range { first, count } if *count >= 1 && *count <= 100_000 => {
                    (*first..first.saturating_add(*count)).collect()
                }
                Seeds::Range { .. } => return Err("`worlds`: count must be 1 to 100000".into()),
            };
            if seeds.is_empty() || seeds.iter().any(|&s| s < 0) {
                return Err("`worlds`: world seeds are non-negative integers, at least one".into());
            }
            let name = "vehicle.scenario";
            claim(name, "`worlds`")?;
            let values: Vec<Scalar> = seeds
                .iter()
                .map(|s| Scalar::Text(format!("world:{s}")))
                .collect();
            axes.push(vec![Axis {
                name: name.into(),
                values: texts(name, &values, "`worlds`")?,
            }]);
        }
        for (name, values) in &raw.grid {
            claim(name, "[grid]")?;
            axes.push(vec![Axis {
                name: name.clone(),
                values: texts(name, values, "[grid]")?,
            }]);
        }
        let groups = match raw.zip {
            None => Vec::new(),
            Some(Zip::One(g)) => vec![g],
            Some(Zip::Many(g)) => g,
        };
        for (gi, group) in groups.iter().enumerate() {
            if group.is_empty() {
                return Err(format!("zip group {} is empty", gi + 1));
            }
            let mut axis = Vec::new();
            let mut len = None;
            for (name, values) in group {
                claim(name, "[[zip]]")?;
                let t = texts(name, values, "[[zip]]")?;
                match len {
                    None => len = Some((name, t.len())),
                    Some((first, n)) if n != t.len() => {
                        return Err(format!(
                            "zip group {}: {first} has {n} values but {name} has {}",
                            gi + 1,
                            t.len()
                        ))
                    }
                    Some(_) => {}
                }
                axis.push(Axis {
                    name: name.clone(),
                    values: t,
                });
            }
            axes.push(axis);
        }
        let sweep = Sweep {
            presets,
            coordinators,
            iterations,
            step,
            window,
            seeds,
            params: raw.params,
            axes,
        };
        let n = sweep.episode_count();
        if n > 10_000_000 {
            return Err(format!("{n} episodes are too many (at most 10^7)"));
        }
        Ok(sweep)
    }

    /// The swept parameters' names, in column order.
    #[must_use]
    pub fn swept_names(&self) -> Vec<String> {
        self.axes.iter().flatten().map(|a| a.name.clone()).collect()
    }

    fn points(&self) -> usize {
        self.axes
            .iter()
            .map(|a| a[0].values.len())
            .fold(1usize, usize::saturating_mul)
    }

    /// Number of episodes of the expansion.
    #[must_use]
    pub fn episode_count(&self) -> usize {
        self.presets
            .len()
            .saturating_mul(self.coordinators.len())
            .saturating_mul(self.points())
            .saturating_mul(self.seeds.len())
    }

    /// Every episode, in order: presets, coordinators, the axes (the last fastest), seeds.
    #[must_use]
    pub fn episodes(&self) -> Vec<Episode> {
        let mut out = Vec::with_capacity(self.episode_count());
        let points = self.points();
        for preset in &self.presets {
            for &coordinator in &self.coordinators {
                for p in 0..points {
                    // mixed-radix digits of p, the last axis fastest
                    let mut digits = vec![0; self.axes.len()];
                    let mut rest = p;
                    for (d, axis) in digits.iter_mut().zip(&self.axes).rev() {
                        let n = axis[0].values.len();
                        *d = rest % n;
                        rest /= n;
                    }
                    let mut point = Vec::new();
                    let mut params = self.params.clone();
                    for (axis, &d) in self.axes.iter().zip(&digits) {
                        for a in axis {
                            point.push(a.values[d].clone());
                            params.push(format!("{}={}", a.name, a.values[d]));
                        }
                    }
                    for &seed in &self.seeds {
                        let key = episode_key(
                            preset,
                            coordinator,
                            seed,
                            self.iterations,
                            self.step,
                            self.window,
                            &params,
                        );
                        out.push(Episode {
                            index: out.len(),
                            id: format!("{:016x}", fnv1a(&key)),
                            key,
                            preset: preset.clone(),
                            coordinator,
                            seed,
                            iterations: self.iterations,
                            step: self.step,
                            window: self.window,
                            point: point.clone(),
                            params: params.clone(),
                        });
                    }
                }
            }
        }
        out
    }
}

/// The text that determines an episode's result (the parameters sorted, so that the order of
/// the file's keys does not matter).
fn episode_key(
    preset: &str,
    coordinator: Coordinator,
    seed: i32,
    iterations: usize,
    step: f64,
    window: usize,
    params: &[String],
) -> String {
    let mut sorted = params.to_vec();
    sorted.sort();
    let mut key = String::new();
    let _ = write!(
        key,
        "preset={preset};coordinator={};seed={seed};iterations={iterations};step={step:?};window={window}",
        coordinator.name()
    );
    for p in sorted {
        let _ = write!(key, ";{p}");
    }
    key
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Sweep, String> {
        Sweep::parse(text, false)
    }

    #[test]
    fn worlds_are_an_axis_over_the_vehicle_scenario() {
        let s =
            parse("iterations = 10\nseeds = [1, 2]\nworlds = { first = 4, count = 3 }\n").unwrap();
        assert_eq!(
            s.axes,
            vec![vec![Axis {
                name: "vehicle.scenario".into(),
                values: vec!["world:4".into(), "world:5".into(), "world:6".into()],
            }]]
        );
        assert_eq!(s.episodes().len(), 6);
        let e = parse("iterations = 10\nseeds = [1]\nworlds = [1]\n[grid]\n\"vehicle.scenario\" = [\"a.json\"]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("vehicle.scenario is set twice"), "{e}");
        assert!(parse("iterations = 10\nseeds = [1]\nworlds = [-1]\n").is_err());
    }

    #[test]
    fn grid_is_a_product_zip_advances_together_and_seeds_vary_fastest() {
        let s = parse(
            r#"
            preset = "mission"
            coordinator = ["hybrid", "competitive"]
            iterations = 3000
            seeds = { first = 5, count = 2 }
            params = ["controller.epsilon=0.05"]
            [grid]
            "controller.tf_h_gamma" = [0.3, 0.7]
            "controller.tf_h_lambda" = [0.4, 0.8, 0.9]
            [[zip]]
            "controller.oa_h_act_range" = [2, 3]
            "controller.oa_v_act_range" = [2.5, 3.5]
            "#,
        )
        .unwrap();
        assert_eq!(s.window, 3000, "the window is capped by the episode");
        assert_eq!(
            s.swept_names(),
            [
                "controller.tf_h_gamma",
                "controller.tf_h_lambda",
                "controller.oa_h_act_range",
                "controller.oa_v_act_range"
            ]
        );
        let e = s.episodes();
        assert_eq!(e.len(), 2 * 2 * 3 * 2 * 2);
        assert_eq!(s.episode_count(), e.len());
        assert_eq!(e[0].point, ["0.3", "0.4", "2", "2.5"]);
        assert_eq!((e[0].seed, e[1].seed), (5, 6));
        assert_eq!(e[1].point, e[0].point);
        // the zip group moves both of its parameters at once
        assert_eq!(e[2].point, ["0.3", "0.4", "3", "3.5"]);
        assert_eq!(e[4].point, ["0.3", "0.8", "2", "2.5"]);
        assert_eq!(e[12].point, ["0.7", "0.4", "2", "2.5"]);
        assert_eq!(e[24].coordinator, Coordinator::Competitive);
        assert_eq!(e[24].point, e[0].point);
        assert_eq!(
            e[2].params,
            [
                "controller.epsilon=0.05",
                "controller.tf_h_gamma=0.3",
                "controller.tf_h_lambda=0.4",
                "controller.oa_h_act_range=3",
                "controller.oa_v_act_range=3.5"
            ]
        );
        // every episode has its own id; indexes are positions
        let ids: std::collections::BTreeSet<&str> = e.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids.len(), e.len());
        assert!(e.iter().enumerate().all(|(i, e)| e.index == i));
        // the preset's values come first, the episode's after them
        let o = e[2].overrides().unwrap();
        assert!(o.iter().any(|p| p.variable == "guard_span"));
        assert_eq!(o.last().unwrap().variable, "oa_v_act_range");
    }

    #[test]
    fn the_id_depends_on_what_determines_the_result_only() {
        let a = parse(
            "iterations = 100\nseeds = [1, 2]\n[grid]\n\"controller.epsilon\" = [0.1, 0.2]\n",
        )
        .unwrap();
        let b = parse(
            "iterations = 100\nseeds = [2]\n[grid]\n\"controller.epsilon\" = [0.2, 0.1, 0.3]\n",
        )
        .unwrap();
        let (ea, eb) = (a.episodes(), b.episodes());
        // seed 2 at epsilon 0.2: index 3 in a, index 0 in b, the same episode
        assert_eq!(ea[3].key, eb[0].key);
        assert_eq!(ea[3].id, eb[0].id);
        assert_ne!(ea[3].index, eb[0].index);
        assert_eq!(
            ea[0].key,
            "preset=paper;coordinator=hybrid;seed=1;iterations=100;step=1.0;window=100;controller.epsilon=0.1"
        );
        let c = parse("iterations = 101\nseeds = [1]\n").unwrap();
        let d = parse("iterations = 100\nseeds = [1]\n").unwrap();
        assert_ne!(c.episodes()[0].id, d.episodes()[0].id);
        assert_eq!(fnv1a(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn json_has_the_same_keys() {
        let s = Sweep::parse(
            r#"{"preset": ["paper", "mission"], "iterations": 10, "seeds": [3],
                "zip": {"controller.tf_h_gamma": [0.3, 0.7], "controller.tf_h_lambda": [0.4, 0.8]}}"#,
            true,
        )
        .unwrap();
        let e = s.episodes();
        assert_eq!(e.len(), 4);
        assert_eq!(e[1].point, ["0.7", "0.8"]);
        assert_eq!(e[2].preset, "mission");
    }

    #[test]
    fn bad_files_say_what_is_wrong_in_one_line() {
        let cases: &[(&str, &str)] = &[
            ("seeds = [1]\n", "missing field `iterations`"),
            ("iterations = 10\nseeds = [1]\nitertions = 3\n", "line 3: unknown field `itertions`"),
            ("iterations = 0\nseeds = [1]\n", "`iterations` must be between 1"),
            ("iterations = 10\nseeds = [1, 1]\n", "`seeds`: 1 appears twice"),
            ("iterations = 10\nseeds = [4294967296]\n", "not a 32-bit integer"),
            ("iterations = 10\nseeds = []\n", "`seeds` is empty"),
            ("iterations = 10\nseeds = [1]\npreset = \"fast\"\n", "no preset 'fast'"),
            ("iterations = 10\nseeds = [1]\ncoordinator = \"boss\"\n", "no coordinator 'boss'"),
            ("iterations = 10\nseeds = [1]\nstep = -1.0\n", "`step` must be a positive"),
            ("iterations = 10\nseeds = [1]\nwindow = 0\n", "`window` must be at least 1"),
            ("iterations = 10\nseeds = [1]\nparams = [\"epsilon\"]\n", "`params`"),
            (
                "iterations = 10\nseeds = [1]\nparams = [\"controller.epsilon=0.1\"]\n[grid]\n\"controller.epsilon\" = [0.2]\n",
                "controller.epsilon is set twice (in `params` and in [grid])",
            ),
            ("iterations = 10\nseeds = [1]\n[grid]\n\"controller.epsilon\" = []\n", "has no values"),
            ("iterations = 10\nseeds = [1]\n[grid]\nepsilon = [1]\n", "not component.variable"),
            (
                "iterations = 10\nseeds = [1]\n[grid]\n\"vehicle.seed\" = [1, 2]\n",
                "[grid]: vehicle.seed is set by the `seeds` key",
            ),
            (
                "iterations = 10\nseeds = [1]\nparams = [\"controller.coordination=1\"]\n",
                "`params`: controller.coordination is set by the `coordinator` key",
            ),
            ("iterations = 10\nseeds = [1]\n[grid]\n\"controller.epsilon\" = [0.1, 0.1]\n", "lists 0.1 twice"),
            (
                "iterations = 10\nseeds = [1]\n[[zip]]\n\"controller.a\" = [1, 2]\n\"controller.b\" = [1]\n",
                "zip group 1: controller.a has 2 values but controller.b has 1",
            ),
            ("iterations = 10\nseeds = [1]\n[grid\n", "line 3"),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.contains(want), "{text:?}: {e}");
            assert!(!e.contains('\n'), "one line: {e:?}");
        }
        let e = Sweep::parse("{\"iterations\": 1,", true).unwrap_err();
        assert!(e.contains("line 1"), "{e}");
        let e = Sweep::from_file(Path::new("no/such/sweep.toml")).unwrap_err();
        assert!(e.to_string().starts_with("no/such/sweep.toml: "), "{e}");
    }
}
