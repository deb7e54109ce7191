//! `snwfc coronagraph` end to end on a small config, and its bad-input behaviour: one line on
//! stderr, exit code 2, no panic, no output file.

mod common;
use common::{
    assert_edits_rejected, assert_files, assert_png, assert_same_files, image_png_size, read_fits,
    run_ok, summary, LINE_PNG_SIZE,
};

const SMALL: &str = include_str!("common/coronagraph-small.toml");

#[test]
fn small_gpi_aplc_run_writes_every_output_and_the_summary_keys() {
    let (_dir, out) = run_ok("coronagraph", SMALL);
    assert_files(
        &out,
        "pupil.fits apodizer.fits apodizer.png lyot_stop.fits lyot_stop.png \
         image.fits image.png image_aberrated.fits image_aberrated.png \
         phase_screen.fits contrast_curve.csv contrast_curve.png summary.json",
    );
    let s = summary(&out);
    let eig = s["apodizer"]["eigenvalue"].as_f64().unwrap();
    let tp = s["apodizer"]["throughput"].as_f64().unwrap();
    assert!(eig > 0.5 && eig < 1.0, "eigenvalue {eig}");
    assert!(tp > 0.0 && tp < 1.0, "throughput {tp}");
    // Physics check, independent of the library's area code: the open area summed from
    // pupil.fits (64 px of 7.701/64 m) against the analytic annulus minus the four vanes
    // (45.11594 m^2, computed from the gpipsfs geometry by chord integrals). The binning of a
    // 128-sample binary mask leaves an edge error of order (edge length x sample) / area ~ 1e-3
    // at this size; measured here +9.7e-4 (README: -1.1e-5 at 253 px, 4x, pinned in pupil).
    let (rows, cols, pupil) = read_fits(&out.join("pupil.fits"));
    assert_eq!((rows, cols), (64, 64));
    let px = 7.701 / 64.0;
    let area = pupil.iter().sum::<f64>() * px * px;
    let analytic = 45.11594;
    assert!(
        (area / analytic - 1.0).abs() < 2e-3,
        "area from pupil.fits {area} m^2 vs analytic {analytic}"
    );
    assert!((s["pupil"]["area_m2"].as_f64().unwrap() / area - 1.0).abs() < 1e-12);
    // Physics check: the summary's mean contrasts over 5-15 lambda/D are the mean of the
    // image files' pixels with 5 <= r < 15 lambda/D (radius from the axis pixel n/2 at
    // 4 px per lambda/D), recomputed here from the FITS files.
    for (file, key) in [
        ("image.fits", "mean_contrast_5_15"),
        ("image_aberrated.fits", "mean_contrast_5_15_aberrated"),
    ] {
        let (n, _, img) = read_fits(&out.join(file));
        let (mut sum, mut count) = (0.0, 0usize);
        for r in 0..n {
            for c in 0..n {
                let rad = ((r as f64 - (n / 2) as f64).hypot(c as f64 - (n / 2) as f64)) / 4.0;
                if (5.0..15.0).contains(&rad) {
                    sum += img[r * n + c];
                    count += 1;
                }
            }
        }
        let mean = sum / count as f64;
        let reported = s[key].as_f64().unwrap();
        assert!(
            (mean / reported - 1.0).abs() < 1e-9,
            "{file}: annulus mean {mean:e} vs the summary's {reported:e}"
        );
    }
    let c5 = s["mean_contrast_5_15"].as_f64().unwrap();
    let c5_ab = s["mean_contrast_5_15_aberrated"].as_f64().unwrap();
    assert!(
        c5_ab > 10.0 * c5,
        "aberrations must raise the floor: {c5} -> {c5_ab}"
    );
    for f in ["image.png", "image_aberrated.png"] {
        assert_png(&out.join(f), image_png_size(256), 16);
    }
    for f in ["apodizer.png", "lyot_stop.png"] {
        assert_png(&out.join(f), image_png_size(64), 8);
    }
    assert_png(&out.join("contrast_curve.png"), LINE_PNG_SIZE, 4);
    // Same config, same bytes.
    let (_dir2, out2) = run_ok("coronagraph", SMALL);
    assert_same_files(
        &out,
        &out2,
        "image_aberrated.fits apodizer.fits contrast_curve.csv",
    );
    let csv = std::fs::read_to_string(out.join("contrast_curve.csv")).unwrap();
    assert!(csv.starts_with("r_lambda_d,mean,robust_std,mean_aberrated,robust_std_aberrated"));
}

#[test]
fn bad_input_gives_one_line_exit_2_and_no_output() {
    assert_edits_rejected(
        "coronagraph",
        SMALL,
        &[
            // A focal mask smaller than 1 lambda/D.
            (
                "diameter_lambda_d = 5.6",
                "diameter_lambda_d = 0.5",
                "focal_mask.diameter_lambda_d",
            ),
            // A focal mask larger than the 64 lambda/D field of view.
            (
                "diameter_lambda_d = 5.6\nsamples_per_lambda_d = 4.0",
                "diameter_lambda_d = 80.0\nsamples_per_lambda_d = 2.0",
                "field of view",
            ),
            // A Lyot stop larger than its array (1 D across).
            (
                "kind = \"gpi-080m12_04\"",
                "kind = \"annular\"\nouter_diameter = 1.3\ninner_diameter = 0.3\nspider_width = 0.04",
                "outer_diameter",
            ),
            // Negative rms.
            ("phase_rms_nm = 40.0", "phase_rms_nm = -40.0", "phase_rms_nm"),
            ("amplitude_rms = 0.01", "amplitude_rms = -0.01", "amplitude_rms"),
            // Unknown keys and unknown presets.
            ("seed = 3", "seed = 3\nsed = 4", "sed"),
            // An unknown variant fails at parse time, with serde's list of the allowed ones.
            ("pupil = \"gpi\"", "pupil = \"vlt\"", "expected one of"),
            // A segmented pupil never gets GPI's stop (nor a circular one).
            ("pupil = \"gpi\"", "pupil = \"keck\"", "lyot_stop.kind"),
            // The segmented stop needs a segmented pupil.
            ("kind = \"gpi-080m12_04\"", "kind = \"segmented\"", "lyot_stop.kind"),
            // Vortex: an odd charge, a Lyot grid larger than the entrance grid.
            (
                "\n[coronagraph]\n",
                "kind = \"vortex\"\n[vortex]\ncharge = 3\n[coronagraph]\n",
                "vortex.charge",
            ),
            (
                "\n[coronagraph]\n",
                "lyot_pixels = 80\nkind = \"vortex\"\n[coronagraph]\n",
                "lyot_pixels",
            ),
        ],
    );
}

/// `kind = "vortex"` behind the small GPI pupil with `compare_aplc`: the vortex's outputs, the
/// APLC's curves beside them in the CSV and the summary, and the physics of a clear circular
/// pupil with a stop equal to it (the 64-px pixelated-edge leak, coronagraph/tests/vortex.rs:
/// 2.6e-5 of the peak at most).
#[test]
fn small_vortex_run_writes_both_curves() {
    let cfg = SMALL.replace(
        "\n[coronagraph]\n",
        "kind = \"vortex\"\n[vortex]\ncharge = 2\ncompare_aplc = true\n[coronagraph]\n",
    );
    let (_dir, out) = run_ok("coronagraph", &cfg);
    assert_files(
        &out,
        "pupil.fits lyot_stop.fits image.fits image_aberrated.fits contrast_curve.csv \
         contrast_curve.png summary.json",
    );
    let s = summary(&out);
    assert_eq!(s["coronagraph"], "vortex");
    assert_eq!(s["vortex_charge"], 2);
    let a = &s["aplc_comparison"];
    assert!(a["mean_contrast_5_15"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(out.join("contrast_curve.csv")).unwrap();
    assert!(csv.starts_with("r_lambda_d,mean,robust_std,mean_aberrated,robust_std_aberrated,aplc_mean,aplc_mean_aberrated"));
    let clear = cfg
        .replace("pupil = \"gpi\"", "pupil = \"circular\"")
        .replace("kind = \"gpi-080m12_04\"", "kind = \"pupil\"")
        .replace("compare_aplc = true", "compare_aplc = false");
    let (_dir2, out2) = run_ok("coronagraph", &clear);
    let (_, _, img) = read_fits(&out2.join("image.fits"));
    let max = img.iter().cloned().fold(0.0, f64::max);
    assert!(
        max < 3e-5,
        "clear circular pupil, stop = pupil: max contrast {max:e}"
    );
}

/// `kind = "fqpm"`: the four-quadrant phase mask (coronagraph/src/fqpm.rs) runs behind the
/// small GPI pupil from the config arm alone, and behind a clear circular pupil with a stop
/// equal to it it rejects the star down to the pixelated edge's leak (physics check: the
/// analytic rejection of a circular pupil is total, Rouan et al. 2000; coronagraph/tests/fqpm.rs
/// measures the 64-px edge's leak at 4.15e-5 of the reference peak, halving with each doubling
/// of the pupil's pixels).
#[test]
fn small_fqpm_run_rejects_a_clear_circular_star_to_its_edge_leak() {
    let cfg = SMALL.replace("\n[coronagraph]\n", "kind = \"fqpm\"\n[coronagraph]\n");
    let (_dir, out) = run_ok("coronagraph", &cfg);
    assert_files(
        &out,
        "pupil.fits lyot_stop.fits image.fits image_aberrated.fits contrast_curve.csv \
         contrast_curve.png summary.json",
    );
    let s = summary(&out);
    assert_eq!(s["coronagraph"], "fqpm");
    assert!(s["mean_contrast_5_15_aberrated"].as_f64().unwrap() > 0.0);
    let clear = cfg
        .replace("pupil = \"gpi\"", "pupil = \"circular\"")
        .replace("kind = \"gpi-080m12_04\"", "kind = \"pupil\"");
    let (_dir2, out2) = run_ok("coronagraph", &clear);
    let (_, _, img) = read_fits(&out2.join("image.fits"));
    let max = img.iter().cloned().fold(0.0, f64::max);
    // The leak of the grey (supersampled) 64-px edge, of the order of the library test's
    // 4.15e-5 for its pupil; a pupil the FQPM did not reject would leave about 1.
    assert!(
        max < 1e-4,
        "clear circular pupil, stop = pupil: max contrast {max:e}"
    );
    eprintln!("FQPM clear circular pupil, 64 px: max contrast {max:e}");
}

/// A segmented pupil with its own Lyot stop (behind the vortex: at 5.6 lambda/D every top
/// eigenfunction of the 64-px Keck pupil has a negative lobe, so the APLC design refuses it):
/// the Keck pupil's open area against the analytic one (36 hexagons minus gaps), and a stop
/// smaller than the pupil.
#[test]
fn small_segmented_run_builds_the_stop_from_the_pupil() {
    let cfg = SMALL
        .replace("\n[coronagraph]\n", "kind = \"vortex\"\n[coronagraph]\n")
        .replace("pupil = \"gpi\"", "pupil = \"keck\"")
        .replace("kind = \"gpi-080m12_04\"", "kind = \"segmented\"");
    let (_dir, out) = run_ok("coronagraph", &cfg);
    let s = summary(&out);
    let err = s["pupil"]["area_relative_error"].as_f64().unwrap();
    // Binning error of a 64-px grey pupil along 36 hexagons' edges: of order 1e-3.
    assert!(err.abs() < 5e-3, "Keck open area relative error {err:e}");
    let (_, _, pupil) = read_fits(&out.join("pupil.fits"));
    let (_, _, stop) = read_fits(&out.join("lyot_stop.fits"));
    let (sp, pp): (f64, f64) = (stop.iter().sum(), pupil.iter().sum());
    assert!(sp < pp && sp > 0.8 * pp, "stop {sp} vs pupil {pp}");
}
