//! Shared helpers of the CLI integration tests: run `snwfc` on a config text, and check the
//! bad-input contract (exit code 2, one stderr line naming the field, no panic, no output).

use std::path::Path;
use std::process::Command;

/// Writes `config` to `dir/config.toml`, runs `snwfc <sub> --quiet --config .. --out dir/out`;
/// returns the exit code, stdout and stderr.
pub fn run(sub: &str, config: &str, dir: &Path) -> (i32, String, String) {
    let cfg = dir.join("config.toml");
    std::fs::write(&cfg, config).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args([sub, "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Asserts that `config` is rejected: exit code 2, one stderr line containing `needle`, no
/// panic, nothing on stdout, no output folder.
pub fn assert_rejected(sub: &str, config: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, err) = run(sub, config, dir.path());
    assert_eq!(code, 2, "exit code for {needle}: {err}");
    assert!(err.contains(needle), "stderr should name {needle}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(stdout.is_empty());
    assert!(!dir.path().join("out").exists(), "no output on bad input");
}
