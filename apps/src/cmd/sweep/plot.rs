//! One PNG per swept parameter and metric: the metric's mean over every other axis (seeds
//! included) against the parameter, with the mean ± one sample standard deviation as the
//! spread (the same statistic as the per-group table). A parameter with text values is plotted
//! at 0, 1, 2... with the values named in the axis label. Drawn with the CLI's one line-plot
//! path ([`crate::output::write_line_png`]).

use super::spec::Spec;
use super::table::{grouped, Table};
use crate::output::{write_line_png, Curve, LinePlot};
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Writes `dir/<key>--<metric>.png` for every parameter with two or more values and every
/// metric of the spec the table has; returns the paths.
pub fn write(spec: &Spec, t: &Table, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (a, axis) in spec.axes.iter().enumerate() {
        if axis.seed || axis.values.len() < 2 {
            continue;
        }
        let col = a + 2;
        for metric in &spec.metrics {
            let Some(m) = t.column(metric) else { continue };
            let groups = grouped(t, &[col], m);
            let numeric = groups.iter().all(|(k, ..)| k[0].as_f64().is_some());
            let x = |i: usize| -> f64 {
                if numeric {
                    groups[i].0[0].as_f64().unwrap_or(f64::NAN)
                } else {
                    i as f64
                }
            };
            let curve = |label: &str, f: &dyn Fn(f64, f64) -> f64| Curve {
                label: label.into(),
                points: (0..groups.len())
                    .map(|i| (x(i), f(groups[i].1, groups[i].2)))
                    .collect(),
            };
            let curves = vec![
                curve("mean", &|m, _| m),
                curve("mean + sd", &|m, sd| m + sd),
                curve("mean - sd", &|m, sd| m - sd),
            ];
            let x_label = if numeric {
                axis.key.clone()
            } else {
                let names: Vec<String> = groups
                    .iter()
                    .enumerate()
                    .map(|(i, (k, ..))| format!("{i} = {}", k[0].label()))
                    .collect();
                format!("{} ({})", axis.key, names.join(", "))
            };
            let n = groups.first().map_or(0, |g| g.3);
            let plot = LinePlot {
                title: format!("{metric} against {} ({n} cases per point)", axis.key),
                x_label,
                y_label: metric.clone(),
                log_y: false,
            };
            std::fs::create_dir_all(dir)?;
            let path = dir.join(format!("{}--{metric}.png", axis.key));
            write_line_png(&path, &curves, &plot)?;
            written.push(path);
        }
    }
    Ok(written)
}
