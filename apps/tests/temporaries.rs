//! A killed run's temporaries are removed by the next run into the same folder, and only
//! they: a temporary is `.<name>.<host>.<pid>.<serial>.tmp` (the atomic writer's, and the
//! sweeps' case folders'), and the next run removes those of this host whose process is gone.
//! A live process's, another host's, and any other dot-file stay (a shared output folder stays
//! safe while other runs write into it). `apps/tests/kill.rs` checks the same after real kills.

mod common;

use apps::output::temporary::host;

#[test]
fn the_next_run_removes_only_the_temporaries_of_dead_processes_of_this_host() {
    // A process id that is gone: a child that has exited and been reaped.
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let me = host();
    let live = std::process::id();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let stale = [
        format!(".psf.fits.{me}.{dead}.0.tmp"),
        format!(".summary.json.{me}.{dead}.17.tmp"),
    ];
    let kept = [
        format!(".psf.fits.{me}.{live}.0.tmp"),
        format!(".psf.fits.another-host.{dead}.0.tmp"),
        format!(".psf.fits.{dead}.tmp"),
        ".notes.tmp".to_string(),
        "psf.fits.tmp".to_string(),
    ];
    for n in stale.iter().chain(&kept) {
        std::fs::write(out.join(n), b"partial").unwrap();
    }
    let (code, _, err) = common::run_to(
        "psf",
        "image_size = 64\nbeam_ratio = 4.0\nsupersampling = 1\n",
        dir.path(),
        &out,
    );
    assert_eq!(code, 0, "{err}");
    for n in &stale {
        assert!(!out.join(n).exists(), "{n} was left");
    }
    for n in &kept {
        assert!(out.join(n).exists(), "{n} was removed");
    }
    assert!(out.join("summary.json").is_file());
}
