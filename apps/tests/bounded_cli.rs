//! End to end: a config field with a bounded newtype (`snwfc::bounded`) is
//! checked at parse time, so a value out of its declared range given by `--set` (or in the
//! file) is refused with the one line that names the TOML key and the allowed range, exit
//! code 2, before anything is written.

mod common;

use std::path::Path;

const LAB: &str = "[spot]\namplitude_rad = 0.05\nangle_deg = 0.0\ncpa = 5.0\n\n\
                   [speckle]\namplitude_rad = 0.05\nangle_deg = 45.0\ncpa = 5.0\n";

fn set(sub: &str, config: &str, dir: &Path, s: &str) -> (i32, String) {
    let o = common::snwfc(sub, &common::write_config(dir, config), &dir.join("out"))
        .args(["--set", s])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn an_out_of_range_override_fails_at_parse_time_naming_key_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = set("lab", LAB, dir.path(), "wavelength_m=2e-3");
    assert_eq!(code, 2, "{err}");
    common::assert_one_line_error(
        &err,
        "--set wavelength_m=2e-3: wavelength_m = 0.002 is out of range: allowed finite, in \
         [1e-8, 0.001)",
    );
    assert!(!dir.path().join("out").exists(), "no output on bad input");
    // An integer newtype inside a table, and the same bound from the file.
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = set("lab", LAB, dir.path(), "camera.supersampling=0");
    assert_eq!(code, 2, "{err}");
    common::assert_one_line_error(
        &err,
        "camera.supersampling = 0 is out of range: allowed an integer in [1, 64]",
    );
    common::assert_rejected(
        "lab",
        &format!("scan = {{ curve_points = 1 }}\n{LAB}"),
        "scan.curve_points = 1 is out of range: allowed an integer in [2, 1e5]",
    );
}
