//! The README's "Validated parameters" table against the code (issue 7): for every numeric
//! bound not marked `†` (coupled to other fields), the shipped config of the subcommand with the
//! value just inside the bound is accepted by validation, and just outside is rejected with a
//! message naming the field. Validation only (no run); `slopes`, whose validation is part of the
//! CLI, goes through the binary on a small config.

use std::path::{Path, PathBuf};
use std::process::Command;
use toml::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// One table row.
#[derive(Debug)]
struct Row {
    sub: String,
    key: String,
    int: bool,
    lo: Bound,
    hi: Bound,
}

#[derive(Debug, Clone, Copy)]
enum Bound {
    /// A number, inclusive or not.
    Num(f64, bool),
    /// Plus or minus infinity (`inf`): only finite values are allowed.
    Inf,
    /// Depends on other fields (`†`) or is not a number: not checked alone.
    Coupled,
}

fn bound(text: &str, inclusive: bool) -> Bound {
    let t = text.trim();
    if t.contains('†') {
        return Bound::Coupled;
    }
    if t == "inf" || t == "-inf" {
        return Bound::Inf;
    }
    match t.parse::<f64>() {
        Ok(v) => Bound::Num(v, inclusive),
        Err(_) => Bound::Coupled,
    }
}

fn table() -> Vec<Row> {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let begin = readme
        .find("<!-- params:begin -->")
        .expect("params:begin marker");
    let end = readme
        .find("<!-- params:end -->")
        .expect("params:end marker");
    let mut rows = Vec::new();
    for line in readme[begin..end].lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells.len(), 5, "row: {line}");
        let range = cells[3];
        let (open, close) = (range.chars().next().unwrap(), range.chars().last().unwrap());
        assert!(
            "[(".contains(open) && "])".contains(close),
            "range: {range}"
        );
        let inner = &range[open.len_utf8()..range.len() - close.len_utf8()];
        // Split at the top-level comma (bounds like min(a, b) hold their own commas).
        let mut depth = 0;
        let mut split = None;
        for (i, ch) in inner.char_indices() {
            match ch {
                '(' => depth += 1,
                ')' => depth -= 1,
                ',' if depth == 0 => {
                    split = Some(i);
                    break;
                }
                _ => {}
            }
        }
        let at = split.unwrap_or_else(|| panic!("no comma in {range}"));
        rows.push(Row {
            sub: cells[0].trim_matches('`').to_string(),
            key: cells[1].trim_matches('`').to_string(),
            int: match cells[2] {
                "int" => true,
                "float" => false,
                other => panic!("type {other}"),
            },
            lo: bound(&inner[..at], open == '['),
            hi: bound(&inner[at + 1..], close == ']'),
        });
    }
    rows
}

fn shipped(sub: &str) -> Value {
    let file = match sub {
        "null" => "airy-ring.toml",
        "psf" => "psf-clear.toml",
        "lab" => "lab.toml",
        "slopes" => "slopes-lab.toml",
        "coronagraph" => "gpi-aplc.toml",
        "scc" => "scc-gpi.toml",
        other => panic!("unknown subcommand {other}"),
    };
    let text = std::fs::read_to_string(root().join("configs").join(file)).unwrap();
    toml::from_str(&text).unwrap()
}

/// `config` with `key` (dotted path) set to `value`, tables created as needed.
fn with(mut config: Value, key: &str, value: Value) -> Value {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = config.as_table_mut().unwrap();
    for p in &parts[..parts.len() - 1] {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Default::default()))
            .as_table_mut()
            .unwrap();
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    config
}

/// Validation of `config` for `sub`: `Err(message)` when rejected.
fn validate(sub: &str, config: &Value) -> Result<(), String> {
    let text = toml::to_string(config).unwrap();
    fn lib<T: serde::de::DeserializeOwned>(
        text: &str,
        check: impl Fn(&T) -> Result<(), String>,
    ) -> Result<(), String> {
        let c: T = toml::from_str(text).map_err(|e| e.to_string())?;
        check(&c)
    }
    match sub {
        "null" => lib(&text, |c: &snwfc::null::NullConfig| {
            c.validate().map_err(|e| e.to_string())
        }),
        "psf" => lib(&text, |c: &snwfc::psf::PsfConfig| {
            c.validate().map(|_| ()).map_err(|e| e.to_string())
        }),
        "lab" => lib(&text, |c: &snwfc::lab::LabConfig| {
            c.validate().map_err(|e| e.to_string())
        }),
        "coronagraph" => lib(&text, |c: &coronagraph::CoronagraphConfig| {
            c.validate().map_err(|e| e.to_string())
        }),
        "scc" => lib(&text, |c: &snwfc::super_nyquist::SccConfig| {
            c.validate().map_err(|e| e.to_string())
        }),
        "slopes" => {
            let dir = tempfile::tempdir().unwrap();
            let cfg = dir.path().join("c.toml");
            std::fs::write(&cfg, &text).unwrap();
            let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
                .args(["slopes", "--quiet", "--config"])
                .arg(&cfg)
                .arg("--out")
                .arg(dir.path().join("out"))
                .output()
                .unwrap();
            if o.status.success() {
                Ok(())
            } else {
                Err(String::from_utf8_lossy(&o.stderr).to_string())
            }
        }
        other => panic!("unknown subcommand {other}"),
    }
}

fn value(int: bool, v: f64) -> Option<Value> {
    if int {
        (v >= 0.0 && v.fract() == 0.0).then_some(Value::Integer(v as i64))
    } else {
        Some(Value::Float(v))
    }
}

#[test]
fn every_readme_bound_is_the_code_s_bound() {
    let rows = table();
    assert!(rows.len() > 80, "the table lists {} rows", rows.len());
    let mut checked = 0;
    let mut failures = Vec::new();
    for r in &rows {
        let base = shipped(&r.sub);
        assert!(
            validate(&r.sub, &base).is_ok(),
            "shipped {} config rejected",
            r.sub
        );
        let delta = |b: f64| {
            if r.int {
                1.0
            } else {
                1e-9 * if b == 0.0 { 1.0 } else { b.abs() }
            }
        };
        // (value, expected accepted) pairs for this row's bounds.
        let mut cases = Vec::new();
        for (b, upper) in [(r.lo, false), (r.hi, true)] {
            match b {
                Bound::Num(v, inclusive) => {
                    let d = if upper { delta(v) } else { -delta(v) };
                    let (inside, outside) = if inclusive { (v, v + d) } else { (v - d, v) };
                    cases.push((inside, true));
                    cases.push((outside, false));
                }
                Bound::Inf if !r.int => cases.push((
                    if upper {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    },
                    false,
                )),
                _ => {}
            }
        }
        for (v, accept) in cases {
            let Some(val) = value(r.int, v) else {
                continue; // a negative integer: unrepresentable in the field's type
            };
            checked += 1;
            let got = validate(&r.sub, &with(base.clone(), &r.key, val));
            let field = r.key.rsplit('.').next().unwrap();
            match (accept, got) {
                (true, Ok(())) => {}
                (false, Err(msg)) if msg.contains(field) => {}
                (true, Err(msg)) => {
                    failures.push(format!("{} {} = {v}: rejected: {msg}", r.sub, r.key))
                }
                (false, Err(msg)) => failures.push(format!(
                    "{} {} = {v}: the message does not name the field: {msg}",
                    r.sub, r.key
                )),
                (false, Ok(())) => failures.push(format!("{} {} = {v}: accepted", r.sub, r.key)),
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(checked > 200, "only {checked} bounds checked");
}
