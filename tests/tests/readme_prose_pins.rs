//! Regression pins of the numbers the README's prose prints outside its generated tables and
//! outside section 3's SCC prose (that one is `readme_pins.rs`): the APLC design's figures of
//! section 3 (GPI: the chosen apodizer's minimum and the rejected candidates; TMT: the design
//! of `configs/tmt-aplc.toml` and the negative lobes at GPI's 5.6 lambda/D mask).
//!
//! Each test is a **regression pin**, not a physics check: it recomputes the number from the
//! library (the source is named beside each), requires it at the README's printed precision,
//! and requires the README's prose to print that text, so neither the code nor the prose can
//! move alone. A pin changes only in a commit whose message says why the number moved.

use snwfc::coronagraph::CoronagraphConfig;
use snwfc::reproduce::markdown::{fixed, sci};

/// The README's section `heading` up to the next `## ` heading, white space collapsed.
fn section(heading: &str) -> String {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let start = readme
        .find(heading)
        .unwrap_or_else(|| panic!("no {heading:?}"));
    let body = &readme[start + heading.len()..];
    let end = body.find("\n## ").unwrap_or(body.len());
    body[..end].split_whitespace().collect::<Vec<_>>().join(" ")
}

const APLC_SECTION: &str = "## Paper section 3: GPI pupil and apodized pupil Lyot coronagraph";

/// `x` with an explicit sign and `digits` digits after the point (`+1.19e-3`).
fn signed_sci(x: f64, digits: usize) -> String {
    format!("{x:+.digits$e}")
}

#[test]
fn regression_pin_gpi_apodizer_minimum_and_rejected_candidates() {
    // Source: the GPI design (`CoronagraphConfig::gpi_paper`, `configs/gpi-aplc.toml`), the
    // `apodizer.minimum` and `rejected_candidates` of its `summary.json`.
    let setup = CoronagraphConfig::gpi_paper().build().unwrap();
    let design = setup.design.as_ref().unwrap();
    let rejected = design
        .candidate_minima
        .iter()
        .filter(|m| **m < -coronagraph::NEGATIVE_LOBE_TOLERANCE)
        .count();
    let text = format!(
        "minimum {}; {rejected} of the top {} are rejected, the largest-eigenvalue mode with a \
         minimum of {})",
        signed_sci(design.minimum, 2),
        design.candidates.len(),
        fixed(design.candidate_minima[0], 2)
    );
    assert_eq!(
        text,
        "minimum +1.19e-3; 7 of the top 8 are rejected, the largest-eigenvalue mode with a \
         minimum of -0.77)"
    );
    let prose = section(APLC_SECTION);
    assert!(
        prose.contains(&text),
        "the APLC section does not say {text:?}"
    );
}

#[test]
fn regression_pin_tmt_aplc_design_and_contrasts() {
    // Source: `configs/tmt-aplc.toml` (`CoronagraphConfig::tmt_aplc`): its design and its
    // images' mean contrasts, as `snwfc coronagraph` writes them in `summary.json`.
    let config = CoronagraphConfig::tmt_aplc();
    let setup = config.build().unwrap();
    let design = setup.design.as_ref().unwrap();
    let grid = *setup.aplc.image_grid();
    let images = config
        .images(&setup, &config.aberrations(&setup).unwrap())
        .unwrap();
    let mean = |lo: f64, hi: f64| coronagraph::annulus_mean(&images.image, &grid, 1.0, lo, hi);
    let text = format!(
        "eigenvalue {}, peak throughput {}, apodizer minimum {}; mean contrast 5-15 / 19-51 \
         lambda/D {} / {})",
        fixed(design.eigenvalue, 3),
        fixed(design.peak_throughput, 3),
        signed_sci(design.minimum, 2),
        sci(mean(5.0, 15.0), 1),
        sci(mean(19.0, 51.0), 2)
    );
    assert_eq!(
        text,
        "eigenvalue 0.898, peak throughput 0.469, apodizer minimum +1.44e-2; mean contrast \
         5-15 / 19-51 lambda/D 9.9e-7 / 1.37e-7)"
    );
    let prose = section(APLC_SECTION);
    assert!(
        prose.contains(&text),
        "the APLC section does not say {text:?}"
    );
}

#[test]
fn regression_pin_tmt_pupil_has_only_negative_lobes_at_gpis_mask() {
    // Source: the TMT design at GPI's 5.6 lambda/D mask over the top 40 candidates
    // (`configs/tmt-aplc.toml`'s comment): refused, every candidate's minimum listed in the
    // error; the best of them is what the README prints.
    let mut config = CoronagraphConfig::tmt_aplc();
    config.coronagraph.focal_mask.diameter_lambda_d = 5.6;
    config.coronagraph.apodizer.candidates = 40;
    let error = config.build().err().expect("refused").to_string();
    let list = error
        .split_once('[')
        .and_then(|(_, rest)| rest.split_once(']'))
        .map(|(list, _)| list)
        .unwrap_or_else(|| panic!("no minima in {error:?}"));
    let minima: Vec<f64> = list.split(", ").map(|m| m.parse().unwrap()).collect();
    assert_eq!(minima.len(), 40, "{error}");
    let best = minima.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let text = format!(
        "at 5.6 lambda/D every one of the top {} eigenfunctions of the TMT pupil has a negative \
         lobe (the best: {})",
        minima.len(),
        sci(best, 1)
    );
    assert!(best < 0.0);
    let prose = section(APLC_SECTION);
    assert!(
        prose.contains(&text),
        "the APLC section does not say {text:?}"
    );
    assert_eq!(sci(best, 1), "-4.4e-2");
}

/// One row of `fuzz/logs/summary.md`'s table (`| target | date | seconds | executions | exec/s |
/// cov | ft | corpus | exit | crash artifacts | wall s |`).
struct FuzzRow {
    target: String,
    seconds: u64,
    executions: u64,
    exit: i64,
    artifacts: String,
    wall: u64,
}

/// The rows of the summary's table, in its order.
fn fuzz_rows(log: &str) -> Vec<FuzzRow> {
    log.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(cells.len(), 11, "a summary row of 11 cells: {l}");
            let number = |i: usize| -> u64 {
                cells[i]
                    .parse()
                    .unwrap_or_else(|_| panic!("cell {i} of {l}"))
            };
            FuzzRow {
                target: cells[0].trim_matches('`').to_string(),
                seconds: number(2),
                executions: number(3),
                exit: cells[8].parse().unwrap_or_else(|_| panic!("exit of {l}")),
                artifacts: cells[9].to_string(),
                wall: number(10),
            }
        })
        .collect()
}

/// A count of targets in words, as the README writes it.
fn count_word(n: usize) -> &'static str {
    [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve",
    ]
    .get(n)
    .copied()
    .unwrap_or_else(|| panic!("{n} targets: extend count_word"))
}

/// The seconds every row of a group ran (the summary keeps each row's own).
fn group_seconds(rows: &[&FuzzRow]) -> u64 {
    let seconds = rows[0].seconds;
    assert!(
        rows.iter().all(|r| r.seconds == seconds),
        "the README gives one duration per group of targets"
    );
    seconds
}

#[test]
fn regression_pin_reliability_fuzzing_totals_follow_the_logged_run() {
    // Source: `fuzz/logs/summary.md` (written by `fuzz/logged-run.sh`): its rows, split into the
    // config and constructor targets and the run targets (`*_run`), and its `Total:` line.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../fuzz/logs/summary.md");
    let log = std::fs::read_to_string(path).unwrap();
    let rows = fuzz_rows(&log);
    let total = log
        .lines()
        .find_map(|l| l.strip_prefix("Total: "))
        .expect("a Total line");
    let words: Vec<&str> = total.split_whitespace().collect();
    // `N executions in S s of wall time over T targets.`
    let executions: u64 = words[0].parse().unwrap();
    let seconds: u64 = words[3].parse().unwrap();
    let targets: usize = words[9].parse().unwrap();
    assert_eq!(targets, rows.len(), "{total}");
    assert_eq!(
        executions,
        rows.iter().map(|r| r.executions).sum::<u64>(),
        "{total}"
    );
    assert_eq!(seconds, rows.iter().map(|r| r.wall).sum::<u64>(), "{total}");
    let (run, other): (Vec<&FuzzRow>, Vec<&FuzzRow>) =
        rows.iter().partition(|r| r.target.ends_with("_run"));
    assert!(
        !run.is_empty() && !other.is_empty(),
        "both groups in the summary"
    );
    let sum = |group: &[&FuzzRow]| group.iter().map(|r| r.executions).sum::<u64>() as f64;
    let findings: Vec<String> = rows
        .iter()
        .filter(|r| r.exit != 0 || r.artifacts != "none")
        .map(|r| format!("`{}`", r.target))
        .collect();
    let outcome = if findings.is_empty() {
        "without a finding".to_string()
    } else {
        format!("with a finding in {}", findings.join(", "))
    };
    let text = format!(
        "made {} million executions over the {} config and constructor targets ({} s each) and \
         {} thousand over the {} run targets ({} s each), {} million over the {} targets in {} \
         min of wall time, {outcome}",
        fixed(sum(&other) / 1e6, 1),
        count_word(other.len()),
        group_seconds(&other),
        fixed(sum(&run) / 1e3, 0),
        count_word(run.len()),
        group_seconds(&run),
        fixed(executions as f64 / 1e6, 1),
        count_word(targets),
        fixed(seconds as f64 / 60.0, 1),
    );
    assert_eq!(text, README_FUZZING, "the summary moved: {text}");
    let prose = section("## Reliability");
    assert!(prose.contains(&text), "Reliability does not say {text:?}");
}

/// The README's fuzzing sentence as the committed summary gives it (a pin: it moves with a
/// logged run, in the commit that brings its summary).
const README_FUZZING: &str = "made 2.9 million executions over the six config and constructor \
     targets (40 s each) and 591 thousand over the five run targets (600 s each), 3.5 million \
     over the eleven targets in 54.4 min of wall time, without a finding";

/// The root of `f` in `[lo, hi]` (a sign change), by bisection to the last bit.
fn root(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(lo) * f(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn regression_pin_section_2_airy_rings_and_the_speckle_ratio() {
    // Source: the Airy pattern `(2 J1(x) / x)^2` (`optics_core::bessel`): its dark rings are the
    // zeros of J1, its bright rings those of J2 = 2 J1(x) / x - J0(x), over pi in lambda/D;
    // the speckle's own ratio is `(J1(a) / J0(a))^2` at the speckle's 0.064 rad, and the
    // small-amplitude Bessel amplitude `2 a_speckle / a_spot` (0.13 rad, Table 1's spot).
    use optics_core::bessel::{j0, j1};
    let pi = std::f64::consts::PI;
    let dark: Vec<String> = [(3.0, 4.5), (6.5, 7.5), (9.5, 10.5)]
        .iter()
        .map(|&(lo, hi)| fixed(root(j1, lo, hi) / pi, 4))
        .collect();
    let j2 = |x: f64| 2.0 * j1(x) / x - j0(x);
    let bright: Vec<String> = [(4.5, 5.5), (8.0, 9.0), (11.0, 12.0)]
        .iter()
        .map(|&(lo, hi)| fixed(root(j2, lo, hi) / pi, 4))
        .collect();
    let ratio = (j1(0.064) / j0(0.064)).powi(2);
    let texts = [
        format!(
            "the dark rings are at {}, {}, {} lambda/D and the bright rings at {}, {}, {}.",
            dark[0], dark[1], dark[2], bright[0], bright[1], bright[2]
        ),
        format!("((J1(0.064)/J0(0.064))^2 = {})", sci(ratio, 1)),
        format!("limit 2 x 0.064 / 0.13 = {})", fixed(2.0 * 0.064 / 0.13, 3)),
    ];
    assert_eq!(
        texts,
        [
            "the dark rings are at 1.2197, 2.2331, 3.2383 lambda/D and the bright rings at \
             1.6347, 2.6793, 3.6987.",
            "((J1(0.064)/J0(0.064))^2 = 1.0e-3)",
            "limit 2 x 0.064 / 0.13 = 0.985)",
        ]
    );
    let prose = section("## Paper section 2.1-2.2: Table 1 against ours");
    for text in &texts {
        assert!(
            prose.contains(text.as_str()),
            "section 2.1-2.2 does not say {text:?}"
        );
    }
}
