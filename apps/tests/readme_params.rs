//! The README's "Validated parameters" table against the code: the
//! table between the `params` markers is the render of the declared bounds
//! (`apps::parameters::readme_table`, also printed by `snwfc config table`), and for every
//! declared bound not marked `†` (coupled to other fields) the shipped config of the
//! subcommand with the value just inside the bound is accepted by its `validate()`, and just
//! outside is rejected with a message naming the field. Validation only (no run).

use apps::parameters::registered;
use snwfc::bounds::{Bound, End};
use std::path::{Path, PathBuf};
use std::process::Command;
use toml::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn the_readme_table_is_the_render_of_the_declared_bounds() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let updated = apps::parameters::with_readme_table(&readme).expect("params markers");
    assert!(
        updated == readme,
        "the README's \"Validated parameters\" table differs from the declared bounds: \
         replace it with the output of `snwfc config table`"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["config", "table"])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8(o.stdout).unwrap(),
        apps::parameters::readme_table()
    );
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
    let msg = |e: snwfc::Error| e.to_string();
    match sub {
        "null" => lib(&text, |c: &snwfc::null::NullConfig| {
            c.validate().map_err(msg)
        }),
        "psf" => lib(&text, |c: &snwfc::psf::PsfConfig| {
            c.validate().map(|_| ()).map_err(msg)
        }),
        "lab" => lib(&text, |c: &snwfc::lab::LabConfig| c.validate().map_err(msg)),
        "slopes" => lib(&text, |c: &snwfc::slopes::SlopesConfig| {
            c.setup().map(|_| ()).map_err(msg)
        }),
        "coronagraph" => lib(&text, |c: &snwfc::coronagraph::CoronagraphConfig| {
            c.validate().map_err(msg)
        }),
        "scc" => lib(&text, |c: &snwfc::super_nyquist::SccConfig| {
            c.validate().map_err(msg)
        }),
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

/// The (value, accepted) cases of one bound: just inside and just outside each numeric end
/// that no other field tightens, and the infinities of a real field's `inf` ends.
fn cases(b: &Bound) -> Vec<(f64, bool)> {
    let delta = |v: f64| {
        if b.integer {
            1.0
        } else {
            1e-9 * if v == 0.0 { 1.0 } else { v.abs() }
        }
    };
    let mut out = Vec::new();
    for (end, upper) in [(b.lo, false), (b.hi, true)] {
        let (v, inclusive) = match end {
            End::Closed(v) => (v, true),
            End::Open(v) => (v, false),
            End::Infinite if !b.integer => {
                out.push((
                    if upper {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    },
                    false,
                ));
                continue;
            }
            _ => continue,
        };
        let d = if upper { delta(v) } else { -delta(v) };
        let (inside, outside) = if inclusive { (v, v + d) } else { (v - d, v) };
        out.push((inside, true));
        out.push((outside, false));
    }
    out
}

#[test]
fn every_declared_bound_is_the_code_s_bound() {
    let mut checked = 0;
    let mut rows = 0;
    let mut failures = Vec::new();
    for &(sub, groups) in registered() {
        let base = shipped(sub);
        assert!(
            validate(sub, &base).is_ok(),
            "shipped {sub} config rejected"
        );
        for b in groups.iter().flat_map(|g| g.iter()) {
            rows += 1;
            for (v, accept) in cases(b) {
                let Some(val) = value(b.integer, v) else {
                    continue; // a negative integer: unrepresentable in the field's type
                };
                checked += 1;
                let got = validate(sub, &with(base.clone(), b.key, val));
                let field = b.key.rsplit('.').next().unwrap();
                match (accept, got) {
                    (true, Ok(())) => {}
                    (false, Err(msg)) if msg.contains(field) => {}
                    (true, Err(msg)) => {
                        failures.push(format!("{sub} {} = {v}: rejected: {msg}", b.key))
                    }
                    (false, Err(msg)) => failures.push(format!(
                        "{sub} {} = {v}: the message does not name the field: {msg}",
                        b.key
                    )),
                    (false, Ok(())) => failures.push(format!("{sub} {} = {v}: accepted", b.key)),
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(rows > 80, "the table lists {rows} rows");
    assert!(checked > 200, "only {checked} bounds checked");
}
