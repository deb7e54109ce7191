//! The sweep spec (TOML) and its cases.
//!
//! A spec names a base experiment (`experiment`, a `config` file relative to the spec and/or an
//! inline `[base]` table laid over it), the swept parameters (`[[parameter]]`: a dotted config
//! key and a list of `values` or a `range`) and the `[seeds]` (the same, innermost). The cases
//! are the product of the axes in the spec's order, the first outermost and the seeds last;
//! case `i` is the `i`-th of that product. Each case is the base config with its parameters set
//! through the one dotted-key override of the config layer ([`crate::config`]), so a key that
//! another experiment's config gains later needs no change here. Every error is bad input
//! (exit code 2) naming the spec and the offending entry.

use crate::failure::BadInput;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The most cases one spec may describe.
pub const MAX_CASES: usize = 1_000_000;

/// The experiments a sweep can run (the subcommands of the one experiment path).
pub const EXPERIMENTS: &[&str] = &crate::parameters::EXPERIMENTS;

/// The spec file as written (strict: unknown keys are errors).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    /// The subcommand each case runs.
    experiment: String,
    /// The base config file, relative to the spec's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    config: Option<PathBuf>,
    /// Summary keys that the per-parameter plots and the per-group table report.
    #[serde(default)]
    metrics: Vec<String>,
    /// The swept parameters, the first outermost.
    #[serde(default)]
    parameter: Vec<AxisFile>,
    /// The seeds (innermost axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    seeds: Option<AxisFile>,
    /// An inline base config, laid over `config`.
    #[serde(default)]
    base: Table,
}

/// One axis as written: a key and either `values` or a `range`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    key: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values: Option<Vec<Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    range: Option<RangeFile>,
}

/// `{ start, stop, step }` (stop included when it falls on the grid) or `{ start, stop, num }`
/// (`num` evenly spaced values, both ends included).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeFile {
    start: Value,
    stop: Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    step: Option<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    num: Option<i64>,
}

/// One swept config key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The dotted config key.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<Value>,
    /// The seeds axis (averaged over in the per-group table and the plots).
    pub seed: bool,
}

/// A parsed sweep spec: the experiment, the full base config and the axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// The subcommand (one of [`EXPERIMENTS`]).
    pub experiment: String,
    /// The base config (the file with `[base]` laid over it).
    pub base: Table,
    /// The axes, the first outermost; the seeds, when given, last.
    pub axes: Vec<Axis>,
    /// Summary keys for the plots and the per-group table.
    pub metrics: Vec<String>,
}

/// One case: its index in the product and its parameter values.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the product (the table's row order).
    pub index: usize,
    /// `(key, value)` per axis, in the axes' order.
    pub params: Vec<(String, Value)>,
}

impl Case {
    /// The case's parameters as `key = value, ...` (for messages).
    pub fn describe(&self) -> String {
        let p: Vec<String> = self
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        format!("case {} ({})", self.index, p.join(", "))
    }
}

fn bad(spec: &Path, what: String) -> anyhow::Error {
    BadInput(format!("sweep spec {}: {what}", spec.display())).into()
}

impl Spec {
    /// Reads and checks the spec at `path` (the base config file relative to its folder).
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(|e| bad(path, format!("cannot read it: {e}")))?;
        let file: SpecFile = crate::config::parse(&text).map_err(|e| bad(path, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_file(file, dir, path)
    }

    fn from_file(file: SpecFile, dir: &Path, path: &Path) -> Result<Self> {
        if !EXPERIMENTS.contains(&file.experiment.as_str()) {
            return Err(bad(
                path,
                format!(
                    "experiment = \"{}\": allowed {}",
                    file.experiment,
                    EXPERIMENTS.join(", ")
                ),
            ));
        }
        let mut base = match &file.config {
            Some(c) => {
                let p = dir.join(c);
                let text = std::fs::read_to_string(&p).map_err(|e| {
                    bad(
                        path,
                        format!(
                            "config = \"{}\": cannot read {}: {e}",
                            c.display(),
                            p.display()
                        ),
                    )
                })?;
                crate::config::parse::<Table>(&text)
                    .map_err(|e| bad(path, format!("config {}: {e}", p.display())))?
            }
            None => Table::new(),
        };
        for (key, value) in flatten(&file.base, "") {
            crate::config::apply(&mut base, &key, value)
                .map_err(|e| bad(path, format!("base.{key}: {e}")))?;
        }
        let mut axes = Vec::new();
        for (i, a) in file.parameter.iter().enumerate() {
            axes.push(axis(a, false, &format!("parameter[{i}]"), path)?);
        }
        if let Some(s) = &file.seeds {
            axes.push(axis(s, true, "seeds", path)?);
        }
        for (i, a) in axes.iter().enumerate() {
            if let Some(b) = axes[..i].iter().find(|b| keys_overlap(&a.key, &b.key)) {
                return Err(bad(
                    path,
                    format!("key \"{}\" is swept twice (with \"{}\")", a.key, b.key),
                ));
            }
        }
        let count = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|n| *n <= MAX_CASES);
        if count.is_none() {
            return Err(bad(path, format!("more than {MAX_CASES} cases")));
        }
        for (i, m) in file.metrics.iter().enumerate() {
            if m.trim().is_empty() {
                return Err(bad(path, format!("metrics[{i}] is empty")));
            }
        }
        Ok(Self {
            experiment: file.experiment,
            base,
            axes,
            metrics: file.metrics,
        })
    }

    /// The spec as self-contained TOML (base inlined, ranges expanded): what a sweep folder
    /// keeps as `sweep.toml`, so that `sweep merge` needs no other file.
    pub fn to_toml(&self) -> Result<String> {
        let axis = |a: &Axis| AxisFile {
            key: a.key.clone(),
            values: Some(a.values.clone()),
            range: None,
        };
        let file = SpecFile {
            experiment: self.experiment.clone(),
            config: None,
            metrics: self.metrics.clone(),
            parameter: self.axes.iter().filter(|a| !a.seed).map(axis).collect(),
            seeds: self.axes.iter().find(|a| a.seed).map(axis),
            base: self.base.clone(),
        };
        Ok(toml::to_string(&file)?)
    }

    /// Parses the self-contained TOML of [`Spec::to_toml`] (`path` names it in errors).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self> {
        let file: SpecFile = crate::config::parse(text).map_err(|e| bad(path, e))?;
        Self::from_file(file, Path::new("."), path)
    }

    /// The number of cases.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Whether the spec has no case (never, once parsed: an empty list is refused).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Case `index` of the product (the last axis fastest).
    pub fn case(&self, index: usize) -> Case {
        let mut rest = index;
        let mut params = vec![(String::new(), Value::Boolean(false)); self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            let n = a.values.len();
            params[i] = (a.key.clone(), a.values[rest % n].clone());
            rest /= n;
        }
        Case { index, params }
    }

    /// Every case, in order.
    pub fn cases(&self) -> Vec<Case> {
        (0..self.len()).map(|i| self.case(i)).collect()
    }

    /// The config table of `case`: the base with the case's parameters set.
    pub fn config(&self, case: &Case) -> Result<Table> {
        let mut t = self.base.clone();
        for (k, v) in &case.params {
            crate::config::apply(&mut t, k, v.clone())
                .map_err(|e| BadInput(format!("{}: {k}: {e}", case.describe())))?;
        }
        Ok(t)
    }
}

/// `a` and `b` name the same key or one holds the other.
fn keys_overlap(a: &str, b: &str) -> bool {
    a == b || a.starts_with(&format!("{b}.")) || b.starts_with(&format!("{a}."))
}

/// The leaves of `t` as `(dotted key, value)`, tables descended (arrays are values).
fn flatten(t: &Table, prefix: &str) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) if !sub.is_empty() => out.extend(flatten(sub, &key)),
            v => out.push((key, v.clone())),
        }
    }
    out
}

fn axis(a: &AxisFile, seed: bool, name: &str, path: &Path) -> Result<Axis> {
    let key = a.key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(bad(
            path,
            format!("{name}.key = \"{}\" is not a key path (a.b.c)", a.key),
        ));
    }
    let at = format!("{name} ({key})");
    let values = match (&a.values, &a.range) {
        (Some(_), Some(_)) => {
            return Err(bad(path, format!("{at}: give values or range, not both")))
        }
        (None, None) => return Err(bad(path, format!("{at}: give values or range"))),
        (Some(v), None) if v.is_empty() => {
            return Err(bad(
                path,
                format!("{at}: values is empty: give at least one"),
            ))
        }
        (Some(v), None) => v.clone(),
        (None, Some(r)) => range(r).map_err(|e| bad(path, format!("{at}: range: {e}")))?,
    };
    if seed && values.iter().any(|v| v.as_integer().is_none_or(|s| s < 0)) {
        return Err(bad(path, format!("{at}: seeds are integers >= 0")));
    }
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            return Err(bad(path, format!("{at}: value {v} is listed twice")));
        }
    }
    Ok(Axis {
        key: key.to_string(),
        values,
        seed,
    })
}

/// A number of a range, and whether it was written as an integer.
fn number(v: &Value, what: &str) -> std::result::Result<(f64, bool), String> {
    match v {
        Value::Integer(i) => Ok((*i as f64, true)),
        Value::Float(f) if f.is_finite() => Ok((*f, false)),
        v => Err(format!("{what} = {v}: allowed a finite number")),
    }
}

/// The values of a range (see [`RangeFile`]).
fn range(r: &RangeFile) -> std::result::Result<Vec<Value>, String> {
    let (start, si) = number(&r.start, "start")?;
    let (stop, ei) = number(&r.stop, "stop")?;
    if stop < start {
        return Err(format!(
            "stop = {stop} is below start = {start}: allowed stop >= start"
        ));
    }
    match (&r.step, r.num) {
        (Some(_), Some(_)) => Err("give step or num, not both".into()),
        (None, None) => Err("give step or num".into()),
        (Some(step), None) => {
            let (step, ti) = number(step, "step")?;
            if step <= 0.0 {
                return Err(format!("step = {step}: allowed > 0"));
            }
            // The stop is included when it falls on the grid (to 1e-9 of a step).
            let n = ((stop - start) / step + 1e-9).floor() + 1.0;
            if n > MAX_CASES as f64 {
                return Err(format!("more than {MAX_CASES} values"));
            }
            let n = n as usize;
            Ok(if si && ei && ti {
                let (a, d) = (start as i64, step as i64);
                (0..n as i64).map(|i| Value::Integer(a + i * d)).collect()
            } else {
                (0..n)
                    .map(|i| Value::Float(start + i as f64 * step))
                    .collect()
            })
        }
        (None, Some(num)) => {
            if !(1..=MAX_CASES as i64).contains(&num) {
                return Err(format!("num = {num}: allowed 1 to {MAX_CASES}"));
            }
            if num == 1 && start != stop {
                return Err("num = 1 needs start = stop".into());
            }
            let n = num as usize;
            Ok((0..n)
                .map(|i| {
                    let x = if i + 1 == n {
                        stop
                    } else {
                        start + (stop - start) * i as f64 / (n - 1).max(1) as f64
                    };
                    Value::Float(x)
                })
                .collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Spec> {
        let file: SpecFile = crate::config::parse(text).map_err(anyhow::Error::msg)?;
        Spec::from_file(file, Path::new("."), Path::new("s.toml"))
    }

    #[test]
    fn the_cases_are_the_product_with_the_seeds_innermost() {
        let s = spec(
            "experiment = \"psf\"\n[[parameter]]\nkey = \"a.b\"\nvalues = [\"x\", \"y\"]\n\
             [[parameter]]\nkey = \"c\"\nrange = { start = 1.0, stop = 2.0, step = 0.5 }\n\
             [seeds]\nkey = \"seed\"\nrange = { start = 1, stop = 2, step = 1 }\n",
        )
        .unwrap();
        assert_eq!(s.len(), 12);
        let c = s.case(7);
        // 7 = ((1 * 3) + 0) * 2 + 1: y, 1.0, seed 2.
        assert_eq!(
            c.params,
            vec![
                ("a.b".into(), Value::String("y".into())),
                ("c".into(), Value::Float(1.0)),
                ("seed".into(), Value::Integer(2))
            ]
        );
        let t = s.config(&c).unwrap();
        assert_eq!(t["a"]["b"].as_str(), Some("y"));
        // The expanded spec reads back as the same spec.
        let again = Spec::from_toml(&s.to_toml().unwrap(), Path::new("x")).unwrap();
        assert_eq!(again, s);
    }

    #[test]
    fn ranges_by_count_include_both_ends() {
        let v = range(&RangeFile {
            start: Value::Float(0.1),
            stop: Value::Float(0.3),
            step: None,
            num: Some(3),
        })
        .unwrap();
        assert_eq!(
            v,
            vec![Value::Float(0.1), Value::Float(0.2), Value::Float(0.3)]
        );
    }

    #[test]
    fn bad_specs_name_the_entry() {
        let cases = [
            ("experiment = \"nope\"\n", "allowed null, psf"),
            ("experiment = \"psf\"\nfoo = 1\n", "unknown field `foo`"),
            (
                "experiment = \"psf\"\n[[parameter]]\nkey = \"a\"\nvalues = []\n",
                "parameter[0] (a): values is empty",
            ),
            (
                "experiment = \"psf\"\n[[parameter]]\nkey = \"a\"\n\
                 range = { start = 2, stop = 1, step = 1 }\n",
                "stop = 1 is below start = 2",
            ),
            (
                "experiment = \"psf\"\n[[parameter]]\nkey = \"a\"\n\
                 range = { start = 1, stop = 2, step = 0 }\n",
                "step = 0: allowed > 0",
            ),
            (
                "experiment = \"psf\"\n[seeds]\nkey = \"s\"\nvalues = [1.5]\n",
                "seeds are integers",
            ),
            (
                "experiment = \"psf\"\n[[parameter]]\nkey = \"a\"\nvalues = [1]\n\
                 [[parameter]]\nkey = \"a.b\"\nvalues = [1]\n",
                "swept twice",
            ),
        ];
        for (text, needle) in cases {
            let e = format!("{:#}", spec(text).unwrap_err());
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }
}
