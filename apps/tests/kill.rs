//! Crash safety (issue 7): a run killed with SIGKILL at random moments never leaves a truncated
//! or invalid FITS, PNG, CSV or JSON file in its output folder (outputs are written to a
//! temporary dot-file, flushed and renamed; the temporaries are the only partial files).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

const CONFIG: &str = "image_size = 1024\nbeam_ratio = 4.0\nsupersampling = 6\n[spot]\namplitude_rad = 0.13\nangle_deg = 1.0\ncpa = 4.0\n[speckle]\namplitude_rad = 0.064\nangle_deg = 28.7\ncpa = 2.95\n";

fn check_file(path: &Path) {
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    if name.starts_with('.') && name.ends_with(".tmp") {
        return; // a temporary of an interrupted write: never under a final name
    }
    let bytes = std::fs::read(path).unwrap();
    if name.ends_with(".fits") {
        assert!(
            !bytes.is_empty() && bytes.len() % 2880 == 0,
            "{name}: truncated FITS ({} bytes)",
            bytes.len()
        );
        let parsed = fitsio_pure::hdu::parse_fits(&bytes)
            .unwrap_or_else(|e| panic!("{name}: invalid FITS {e:?}"));
        fitsio_pure::image::read_image_physical(&bytes, &parsed.hdus[0])
            .unwrap_or_else(|e| panic!("{name}: bad data {e:?}"));
    } else if name.ends_with(".png") {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}: not a PNG");
        assert_eq!(
            &bytes[bytes.len() - 8..bytes.len() - 4],
            b"IEND",
            "{name}: truncated PNG"
        );
    } else if name.ends_with(".json") {
        serde_json::from_slice::<serde_json::Value>(&bytes)
            .unwrap_or_else(|e| panic!("{name}: invalid JSON {e}"));
    } else if name.ends_with(".csv") {
        let text = String::from_utf8(bytes).unwrap();
        assert!(text.ends_with('\n'), "{name}: truncated CSV");
        let cols = text.lines().next().unwrap().split(',').count();
        assert!(
            text.lines().all(|l| l.split(',').count() == cols),
            "{name}: ragged CSV"
        );
    }
}

#[test]
fn sigkill_at_random_moments_leaves_only_valid_files() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    // A fixed sequence of kill delays (a seeded LCG): bounded count and time.
    let mut state: u64 = 0x5eed;
    let mut killed_mid_write = 0;
    for trial in 0..12 {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay_ms = 150 + (state >> 33) % 1500;
        let out = dir.path().join(format!("out{trial}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_snwfc"))
            .args(["null", "--quiet", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill(); // SIGKILL on Unix
        let _ = child.wait();
        if let Ok(entries) = std::fs::read_dir(&out) {
            let files: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
            if files.iter().any(|p| p.to_string_lossy().ends_with(".tmp")) {
                killed_mid_write += 1;
            }
            for f in files {
                check_file(&f);
            }
        }
    }
    eprintln!("{killed_mid_write} of 12 runs were killed in the middle of a write");
}
