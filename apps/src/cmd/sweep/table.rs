//! The results table of a sweep: one row per case, in case order, holding the case's index and
//! hash, its parameters, and every scalar number of its `summary.json` (nested keys dotted;
//! arrays, strings and booleans left out, and so are the wall-clock fields, whose key has a
//! part ending in `_s` or `_seconds`: they differ from run to run, and the table of a resumed,
//! sharded or distributed sweep must be the bytes of the serial run's). Written as CSV (numbers
//! in Rust's shortest round-trip form) and Parquet ([`super::parquet`]); the per-group table
//! A summary key that is also a parameter's is `summary.<key>`. The per-group table
//! averages the [`Spec::metrics`] over the seeds (mean and sample standard deviation, as the
//! README's multi-seed tables).

use super::spec::{Case, Spec};
use anyhow::{Context, Result};
use snwfc::reproduce::markdown::{fixed, sci};
use snwfc::reproduce::scc::mean_sd;
use std::path::Path;
use toml::Value;

/// One cell of the table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// An integer.
    Int(i64),
    /// A real number.
    Float(f64),
    /// A boolean (a parameter).
    Bool(bool),
    /// Text (a parameter).
    Text(String),
    /// No value (a summary key that this case's summary lacks).
    Missing,
}

impl Cell {
    /// The cell as a real number, when it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Cell::Int(i) => Some(*i as f64),
            Cell::Float(f) => Some(*f),
            _ => None,
        }
    }

    fn csv(&self) -> String {
        match self {
            Cell::Int(i) => i.to_string(),
            Cell::Float(f) => format!("{f:?}"),
            Cell::Bool(b) => b.to_string(),
            Cell::Text(s) if s.contains([',', '"', '\n', '\r']) => {
                format!("\"{}\"", s.replace('"', "\"\""))
            }
            Cell::Text(s) => s.clone(),
            Cell::Missing => String::new(),
        }
    }

    /// A parameter value as a cell (tables and arrays as their TOML text).
    pub fn from_toml(v: &Value) -> Self {
        match v {
            Value::Integer(i) => Cell::Int(*i),
            Value::Float(f) => Cell::Float(*f),
            Value::Boolean(b) => Cell::Bool(*b),
            Value::String(s) => Cell::Text(s.clone()),
            v => Cell::Text(v.to_string()),
        }
    }

    /// A label for plots and the per-group table.
    pub fn label(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            c => c.csv(),
        }
    }
}

/// The table: named columns (each name once) and rows of cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column names: `case`, `hash`, the parameters' keys, then the summary's keys.
    pub columns: Vec<String>,
    /// One row per case, in case order.
    pub rows: Vec<Vec<Cell>>,
    /// How many leading columns are `case`, `hash` and the parameters.
    pub key_columns: usize,
}

/// A wall-clock field: a key part ending in `_s` or `_seconds`.
fn is_timing(key: &str) -> bool {
    key.split('.')
        .any(|p| p.ends_with("_s") || p.ends_with("_seconds"))
}

/// The scalar numbers of a summary, dotted keys in the JSON's (sorted) order.
pub fn summary_numbers(v: &serde_json::Value) -> Vec<(String, Cell)> {
    fn walk(v: &serde_json::Value, key: &str, out: &mut Vec<(String, Cell)>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let key = if key.is_empty() {
                        k.clone()
                    } else {
                        format!("{key}.{k}")
                    };
                    walk(x, &key, out);
                }
            }
            serde_json::Value::Number(n) if !is_timing(key) => {
                let cell = match n.as_i64() {
                    Some(i) => Cell::Int(i),
                    None => Cell::Float(n.as_f64().unwrap_or(f64::NAN)),
                };
                out.push((key.to_string(), cell));
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}

/// Reads `summary.json` of a finished case folder.
pub fn read_summary(case_dir: &Path) -> Result<serde_json::Value> {
    let p = case_dir.join("summary.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not JSON", p.display()))
}

impl Table {
    /// The table of `cases` (each with its hash and its summary), in the given order.
    pub fn build(spec: &Spec, cases: &[(Case, String, serde_json::Value)]) -> Self {
        let mut columns: Vec<String> = vec!["case".into(), "hash".into()];
        columns.extend(spec.axes.iter().map(|a| a.key.clone()));
        let key_columns = columns.len();
        // A summary key that names a parameter too (an experiment that reports its input)
        // becomes `summary.<key>`: one name, one column.
        let numbers: Vec<Vec<(String, Cell)>> = cases
            .iter()
            .map(|(_, _, s)| {
                let mut n = summary_numbers(s);
                for (k, _) in &mut n {
                    if columns[..key_columns].contains(k) {
                        *k = format!("summary.{k}");
                    }
                }
                n
            })
            .collect();
        for row in &numbers {
            for (k, _) in row {
                if !columns[key_columns..].contains(k) {
                    columns.push(k.clone());
                }
            }
        }
        let rows = cases
            .iter()
            .zip(numbers)
            .map(|((case, hash, _), nums)| {
                let mut r = vec![Cell::Int(case.index as i64), Cell::Text(hash.clone())];
                r.extend(case.params.iter().map(|(_, v)| Cell::from_toml(v)));
                r.extend(columns[key_columns..].iter().map(|c| {
                    nums.iter()
                        .find(|(k, _)| k == c)
                        .map_or(Cell::Missing, |(_, v)| v.clone())
                }));
                r
            })
            .collect();
        Self {
            columns,
            rows,
            key_columns,
        }
    }

    /// The CSV text (header line, then one line per row).
    pub fn csv(&self) -> String {
        let mut s = self
            .columns
            .iter()
            .map(|c| Cell::Text(c.clone()).csv())
            .collect::<Vec<_>>()
            .join(",");
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.iter().map(Cell::csv).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// Mean and sample standard deviation of `metric` over the rows whose parameter columns `by`
/// hold one combination of values, per combination in order of first appearance: the labels
/// of the combination, the mean, the sd and the count.
pub fn grouped(t: &Table, by: &[usize], metric: usize) -> Vec<(Vec<Cell>, f64, f64, usize)> {
    let mut groups: Vec<(Vec<Cell>, Vec<f64>)> = Vec::new();
    for r in &t.rows {
        let key: Vec<Cell> = by.iter().map(|&i| r[i].clone()).collect();
        let Some(x) = r[metric].as_f64() else {
            continue;
        };
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(x),
            None => groups.push((key, vec![x])),
        }
    }
    groups
        .into_iter()
        .map(|(k, v)| {
            let (m, sd) = mean_sd(&v);
            (k, m, sd, v.len())
        })
        .collect()
}

/// A number at the README's precision: 2 decimals, or 3 significant digits in scientific form
/// below 1e-2 (contrasts).
fn readme_number(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-2 {
        sci(x, 2)
    } else {
        fixed(x, 2)
    }
}

/// The per-group table: per combination of the parameters other than the seeds, each of the
/// spec's metrics as `mean ± sd` over the seeds (markdown) and as full-precision columns (CSV).
pub fn groups(spec: &Spec, t: &Table) -> Option<(String, String)> {
    let metrics: Vec<(String, usize)> = spec
        .metrics
        .iter()
        .filter_map(|m| t.column(m).map(|i| (m.clone(), i)))
        .collect();
    if metrics.is_empty() {
        return None;
    }
    let by: Vec<usize> = (0..spec.axes.len())
        .filter(|&i| !spec.axes[i].seed)
        .map(|i| i + 2)
        .collect();
    let per_metric: Vec<_> = metrics.iter().map(|(_, i)| grouped(t, &by, *i)).collect();
    let names: Vec<String> = by.iter().map(|&i| t.columns[i].clone()).collect();
    let mut md_head = names.clone();
    md_head.push("cases".into());
    md_head.extend(metrics.iter().map(|(m, _)| format!("{m} (mean ± sd)")));
    let mut md = format!(
        "| {} |\n|{}\n",
        md_head.join(" | "),
        "---|".repeat(md_head.len())
    );
    let mut csv_head = names;
    csv_head.push("cases".into());
    for (m, _) in &metrics {
        csv_head.push(format!("{m}.mean"));
        csv_head.push(format!("{m}.sd"));
    }
    let mut csv = csv_head.join(",") + "\n";
    for (g, (key, _, _, n)) in per_metric[0].iter().enumerate() {
        let labels: Vec<String> = key.iter().map(Cell::label).collect();
        let mut md_row = labels.clone();
        md_row.push(n.to_string());
        let mut csv_row: Vec<String> = key.iter().map(Cell::csv).collect();
        csv_row.push(n.to_string());
        for groups in &per_metric {
            let (m, sd) = groups.get(g).map_or((f64::NAN, f64::NAN), |x| (x.1, x.2));
            md_row.push(if *n > 1 {
                format!("{} ± {}", readme_number(m), readme_number(sd))
            } else {
                readme_number(m)
            });
            csv_row.push(format!("{m:?}"));
            csv_row.push(format!("{sd:?}"));
        }
        md.push_str(&format!("| {} |\n", md_row.join(" | ")));
        csv.push_str(&(csv_row.join(",") + "\n"));
    }
    Some((md, csv))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_numbers_leave_out_timings_text_and_arrays() {
        let v: serde_json::Value = serde_json::from_str(
            r#"{"gain": 4.5, "modes": 944, "kind": "far", "runtime_s": 1.0,
                "stage_times_s": {"setup": 2.0}, "cost": {"rms_nm": 3.25}, "x": [1, 2]}"#,
        )
        .unwrap();
        let n = summary_numbers(&v);
        assert_eq!(
            n,
            vec![
                ("cost.rms_nm".to_string(), Cell::Float(3.25)),
                ("gain".to_string(), Cell::Float(4.5)),
                ("modes".to_string(), Cell::Int(944)),
            ]
        );
    }

    #[test]
    fn csv_cells_round_trip_and_quote() {
        assert_eq!(
            Cell::Float(1.7360149133974524e-6).csv(),
            "1.7360149133974524e-6"
        );
        assert_eq!(Cell::Text("a, \"b\"".into()).csv(), "\"a, \"\"b\"\"\"");
        assert_eq!(Cell::Missing.csv(), "");
    }
}
