//! Every FITS file each experiment writes, opened with the FITS
//! reader: the checksum convention (the 32-bit ones' complement sum of the whole HDU is -0,
//! `DATASUM` is the sum of the data blocks; both recomputed here, independently of the writer),
//! the provenance cards, `BUNIT` / `BNORM`, the world coordinates (the focal planes' `CRPIX`
//! on the optical axis of `optics_core::Grid::focal` for odd and even sizes, the star's pixel
//! at world 0, arcsec = lambda/D x wavelength / diameter; the pupil planes' `CRPIX` on the
//! array centre), and the `.npy` twin of each FITS equal to its data bit for bit.
//!
//! Where `bench/compare/setup.sh` made its venv (CI does), or with `SNWFC_FITS_ORACLE` naming a
//! Python that has astropy and numpy, the same files also go through
//! `bench/compare/fits_oracle.py` (astropy's checksum verification and WCS, warnings as errors).

mod common;

use fitsio_pure::value::Value;
use ndarray::{Array2, ArrayD};
use num_complex::Complex64;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Arcseconds per radian.
const ARCSEC: f64 = 648_000.0 / std::f64::consts::PI;

/// One FITS file: its raw bytes, cards, and data.
struct Fits {
    name: String,
    bytes: Vec<u8>,
    cards: HashMap<String, Value>,
    shape: Vec<usize>,
    data: Vec<f64>,
}

impl Fits {
    fn read(path: &Path) -> Self {
        let bytes = std::fs::read(path).unwrap();
        let parsed = fitsio_pure::hdu::parse_fits(&bytes)
            .unwrap_or_else(|e| panic!("{}: invalid FITS {e:?}", path.display()));
        assert_eq!(parsed.hdus.len(), 1, "{}: one HDU", path.display());
        let hdu = &parsed.hdus[0];
        let mut cards = HashMap::new();
        for c in &hdu.cards {
            if let Some(v) = &c.value {
                cards.insert(c.keyword_str().to_string(), v.clone());
            }
        }
        // The raw big-endian samples (BITPIX = -64, no BSCALE/BZERO), bit for bit: the
        // reader's physical values would turn -0.0 into 0.0.
        let data: Vec<f64> = bytes[hdu.data_start..hdu.data_start + hdu.data_len]
            .chunks_exact(8)
            .map(|b| f64::from_be_bytes(b.try_into().unwrap()))
            .collect();
        let mut f = Self {
            name: path.file_name().unwrap().to_string_lossy().into_owned(),
            bytes,
            cards,
            shape: Vec::new(),
            data,
        };
        let naxis = f.int("NAXIS");
        // numpy's shape: NAXISn first (C order, NAXIS1 varies fastest).
        f.shape = (1..=naxis)
            .rev()
            .map(|i| f.int(&format!("NAXIS{i}")))
            .collect();
        f
    }

    fn float(&self, key: &str) -> f64 {
        match self.cards.get(key) {
            Some(Value::Float(v)) => *v,
            Some(Value::Integer(v)) => *v as f64,
            other => panic!("{}: {key} is {other:?}", self.name),
        }
    }

    fn int(&self, key: &str) -> usize {
        match self.cards.get(key) {
            Some(Value::Integer(v)) => *v as usize,
            other => panic!("{}: {key} is {other:?}", self.name),
        }
    }

    fn text(&self, key: &str) -> String {
        match self.cards.get(key) {
            Some(Value::String(s)) => s.trim_end().to_string(),
            other => panic!("{}: {key} is {other:?}", self.name),
        }
    }

    fn has(&self, key: &str) -> bool {
        self.cards.contains_key(key)
    }
}

/// The 32-bit ones' complement sum of `bytes` read as big-endian words (the FITS checksum
/// convention), with the end-around carry.
fn ones_complement_sum(bytes: &[u8]) -> u32 {
    assert_eq!(bytes.len() % 4, 0);
    let mut sum: u64 = 0;
    for w in bytes.chunks_exact(4) {
        sum += u64::from(u32::from_be_bytes([w[0], w[1], w[2], w[3]]));
        sum = (sum & 0xFFFF_FFFF) + (sum >> 32);
    }
    sum as u32
}

fn check_checksums(f: &Fits) {
    assert_eq!(f.bytes.len() % 2880, 0, "{}: 2880-byte blocks", f.name);
    let header_len = f
        .bytes
        .chunks(80)
        .position(|c| c.starts_with(b"END     "))
        .map(|i| (i * 80 / 2880 + 1) * 2880)
        .unwrap();
    let datasum = ones_complement_sum(&f.bytes[header_len..]);
    assert_eq!(
        f.text("DATASUM"),
        datasum.to_string(),
        "{}: DATASUM",
        f.name
    );
    let total = ones_complement_sum(&f.bytes);
    assert!(
        total == 0xFFFF_FFFF || total == 0,
        "{}: the HDU sums to {total:#x}, not -0",
        f.name
    );
    let checksum = f.text("CHECKSUM");
    assert_eq!(checksum.len(), 16, "{}", f.name);
    assert!(
        checksum.bytes().all(|b| b.is_ascii_alphanumeric()),
        "{checksum}"
    );
}

fn check_provenance(f: &Fits) {
    let date = f.text("DATE");
    let b = date.as_bytes();
    assert!(
        b.len() == 19 && b[4] == b'-' && b[7] == b'-' && b[10] == b'T' && b[13] == b':',
        "{}: DATE = {date}",
        f.name
    );
    assert_eq!(
        f.text("CREATOR"),
        format!("snwfc {}", env!("CARGO_PKG_VERSION"))
    );
    let hash = f.text("CONFHASH");
    assert!(
        hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_hexdigit()),
        "{hash}"
    );
    let unit = f.text("BUNIT");
    assert!(
        ["", "rad"].contains(&unit.as_str()),
        "{}: BUNIT {unit}",
        f.name
    );
    assert!(!f.text("BNORM").is_empty(), "{}: BNORM", f.name);
}

/// A focal plane: `CRPIX` of both WCSs on `Grid::focal`'s axis, `CDELT` in lambda/D for the
/// alternate WCS and in arcsec for the primary one when the diameter is known.
fn check_focal(f: &Fits) {
    let n = f.shape[1];
    assert_eq!(f.shape[0], n, "{}: square", f.name);
    assert_eq!(f.text("WCSNAMEL"), "lambda/D");
    let s = f.float("CDELT1L");
    let grid = optics_core::Grid::focal(n, s).unwrap();
    for axis in [1, 2] {
        for alt in ["", "L"] {
            assert_eq!(
                f.float(&format!("CRPIX{axis}{alt}")),
                grid.origin() + 1.0,
                "{}: CRPIX{axis}{alt} (n = {n})",
                f.name
            );
            assert_eq!(f.float(&format!("CRVAL{axis}{alt}")), 0.0);
        }
        // Every pixel's lambda/D coordinate is the optics' own pixel centre.
        for i in [0, n / 2, n - 1] {
            let w = (i as f64 + 1.0 - f.float(&format!("CRPIX{axis}L"))) * s;
            assert!((w - grid.coord(i)).abs() <= 1e-12 * (1.0 + w.abs()));
        }
    }
    assert_eq!(f.float("OVERSAMP"), 1.0 / s, "{}", f.name);
    if f.has("DIAM") {
        let lambda_d = f.float("WAVELEN") / f.float("DIAM") * ARCSEC;
        assert_eq!(f.text("CUNIT1"), "arcsec");
        assert!((f.float("DIFFLMT") - lambda_d).abs() <= 1e-12 * lambda_d);
        for key in ["CDELT1", "CDELT2", "PIXELSCL"] {
            let v = f.float(key);
            assert!((v - s * lambda_d).abs() <= 1e-12 * v, "{}: {key}", f.name);
        }
    } else {
        assert!(!f.has("CUNIT1"), "{}: lambda/D is not a FITS unit", f.name);
        assert_eq!(f.float("CDELT1"), s);
    }
}

/// A pupil plane: `CRPIX` on the array centre (the pupil grid's origin, `(n - 1) / 2`).
fn check_pupil(f: &Fits, centre: f64) {
    assert_eq!(f.text("WCSNAMED"), "pupil diameters");
    for axis in [1, 2] {
        assert_eq!(f.float(&format!("CRPIX{axis}D")), centre, "{}", f.name);
        assert_eq!(f.float(&format!("CRPIX{axis}")), centre, "{}", f.name);
    }
    if f.has("DIAM") {
        assert_eq!(f.text("CUNIT1"), "m");
        let m = f.float("CDELT1D") * f.float("DIAM");
        assert!((f.float("CDELT1") - m).abs() <= 1e-15, "{}", f.name);
        assert!((f.float("PIXELSCL") - m).abs() <= 1e-15, "{}", f.name);
    }
}

fn check_npy(f: &Fits, out: &Path) {
    let npy = out.join(f.name.replace(".fits", ".npy"));
    let a: ArrayD<f64> =
        ndarray_npy::read_npy(&npy).unwrap_or_else(|e| panic!("{}: {e}", npy.display()));
    assert_eq!(a.shape(), &f.shape[..], "{}", npy.display());
    let same = a
        .iter()
        .zip(&f.data)
        .all(|(x, y)| x.to_bits() == y.to_bits());
    assert!(same, "{} differs from its FITS", npy.display());
}

/// The complex field `<stem>.npy` in `out` (complex128, read back as `Array2<Complex64>`).
fn complex_field(out: &Path, stem: &str) -> Array2<Complex64> {
    let npy = out.join(format!("{stem}.npy"));
    ndarray_npy::read_npy(&npy).unwrap_or_else(|e| panic!("{}: {e}", npy.display()))
}

/// `|E|^2` of the field `<image>_field.npy` is the FITS intensity `<image>.fits` to 1e-12
/// relative, pixel by pixel (the field is the intensity's own FFT output over the square root
/// of the same normalisation, so only rounding separates them).
fn check_field_intensity(files: &[Fits], out: &Path, image: &str) {
    let f = files
        .iter()
        .find(|f| f.name == format!("{image}.fits"))
        .unwrap();
    let field = complex_field(out, &format!("{image}_field"));
    assert_eq!(field.shape(), &f.shape[..], "{image}_field.npy");
    for (e, &v) in field.iter().zip(&f.data) {
        let e2 = e.norm_sqr();
        assert!(
            (e2 - v).abs() <= 1e-12 * v.abs(),
            "{image}: |E|^2 = {e2:e}, FITS {v:e}"
        );
    }
}

/// Checks every FITS file in `out`, each against the plane its `WCSNAME*` names; returns them.
fn check_folder(out: &Path) -> Vec<Fits> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fits"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no FITS in {}", out.display());
    let mut all = Vec::new();
    for path in files {
        let f = Fits::read(&path);
        check_checksums(&f);
        check_provenance(&f);
        check_npy(&f, out);
        if f.has("WCSNAMEL") {
            check_focal(&f);
        } else {
            let n = f.shape[1] as f64;
            let centre = if f.name.contains("slopes") {
                0.5 // subaperture j's centre is (j + 1/2) d from the corner
            } else {
                (n - 1.0) / 2.0 + 1.0
            };
            check_pupil(&f, centre);
        }
        all.push(f);
    }
    oracle(out);
    all
}

/// `bench/compare/fits_oracle.py` on `out`, with the Python `SNWFC_FITS_ORACLE` names, else
/// with `bench/compare/.venv` where `bench/compare/setup.sh` made it (as CI does).
fn oracle(out: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let venv = root.join("bench/compare/.venv/bin/python");
    let python = match std::env::var_os("SNWFC_FITS_ORACLE") {
        Some(p) => PathBuf::from(p),
        None if venv.is_file() => venv,
        None => {
            eprintln!(
                "no bench/compare/.venv: astropy oracle not run on {}",
                out.display()
            );
            return;
        }
    };
    let script = root.join("bench/compare/fits_oracle.py");
    let o = std::process::Command::new(python)
        .args([script.as_os_str(), out.as_os_str()])
        .output()
        .unwrap();
    let report = [&o.stdout, &o.stderr].map(|b| String::from_utf8_lossy(b).into_owned());
    assert!(
        o.status.success(),
        "astropy oracle on {}: {}",
        out.display(),
        report.concat()
    );
}

/// The FITS pixel (1-based, along NAXIS1 and NAXIS2) of the brightest value.
fn brightest_pixel(f: &Fits) -> (f64, f64) {
    let cols = f.shape[1];
    let (mut best, mut at) = (f64::MIN, 0);
    for (i, v) in f.data.iter().enumerate() {
        if *v > best {
            (best, at) = (*v, i);
        }
    }
    ((at % cols + 1) as f64, (at / cols + 1) as f64)
}

#[test]
fn psf_fits_of_odd_and_even_sizes_put_the_star_at_crpix() {
    for (n, q) in [(45, 3.0), (64, 4.0)] {
        let (_dir, out) = common::run_ok(
            "psf",
            &format!("image_size = {n}\nbeam_ratio = {q}\nsupersampling = 2\n"),
        );
        let files = check_folder(&out);
        assert_eq!(files.len(), 2);
        for f in &files {
            // No sine wave: the star's image peaks on the optical axis, world (0, 0).
            let (x, y) = brightest_pixel(f);
            assert_eq!((x, y), (f.float("CRPIX1"), f.float("CRPIX2")), "n = {n}");
            assert_eq!(f.float("CRPIX1"), (n / 2 + 1) as f64);
        }
    }
}

/// A `[bandpass]` run's wavelength cube (`psf_cube.fits`, `CTYPE3 = 'WAVE'`) and its
/// broadband image pass the astropy oracle: checksums, a WCS astropy reads without a warning,
/// the `.npy` twins equal to the data.
#[test]
fn a_bandpass_psf_cube_passes_the_astropy_oracle() {
    let (_dir, out) = common::run_ok(
        "psf",
        "image_size = 64\nbeam_ratio = 4.0\nsupersampling = 2\n\
         [bandpass]\nfractional_width = 0.2\nsamples = 4\n",
    );
    assert!(out.join("psf_cube.fits").is_file());
    oracle(&out);
}

/// The lab's wavelength cubes (`before_cube.fits`, `after_cube.fits`) of a `[bandpass]` run
/// pass the astropy oracle as the psf's do.
#[test]
fn a_bandpass_lab_cube_passes_the_astropy_oracle() {
    let (_dir, out) = common::run_ok(
        "lab",
        concat!(
            common::table1_spot_and_speckle!(),
            "[camera]\npupil_pixels = 64\n[bandpass]\nfractional_width = 0.1\nsamples = 3\n"
        ),
    );
    assert!(out.join("after_cube.fits").is_file());
    oracle(&out);
}

#[test]
fn null_and_lab_fits_have_focal_plane_headers() {
    let (_a, out) = common::run_ok(
        "null",
        concat!(
            "image_size = 256\nbeam_ratio = 4.0\nsupersampling = 4\n",
            common::table1_spot_and_speckle!(),
            "[scan]\nmax_alternations = 1\n"
        ),
    );
    let names: Vec<String> = check_folder(&out).into_iter().map(|f| f.name).collect();
    assert_eq!(names, ["after.fits", "before.fits"]);
    let (_b, out) = common::run_ok(
        "lab",
        concat!(
            common::table1_spot_and_speckle!(),
            "[camera]\npupil_pixels = 64\n"
        ),
    );
    assert_eq!(check_folder(&out).len(), 4);
}

#[test]
fn coronagraph_fits_have_arcsec_and_metre_coordinates() {
    let (_dir, out) = common::run_ok("coronagraph", include_str!("common/coronagraph-small.toml"));
    let files = check_folder(&out);
    assert_eq!(files.len(), 6);
    let image = files.iter().find(|f| f.name == "image.fits").unwrap();
    assert_eq!(image.text("CUNIT1"), "arcsec");
    // GPI: 1.65 um on the 7.701 m primary is 44.19 mas per lambda/D.
    assert!((image.float("DIFFLMT") - 0.044_19).abs() < 5e-6);
    let pupil = files.iter().find(|f| f.name == "pupil.fits").unwrap();
    assert_eq!(pupil.text("CUNIT1"), "m");
    assert_eq!(pupil.text("BUNIT"), "");
    let phase = files
        .iter()
        .find(|f| f.name == "phase_screen.fits")
        .unwrap();
    assert_eq!(phase.text("BUNIT"), "rad");
    // The coronagraphic focal fields, complex128 beside their intensity images.
    check_field_intensity(&files, &out, "image");
    check_field_intensity(&files, &out, "image_aberrated");
}

#[test]
fn scc_and_slopes_fits_have_their_planes() {
    let (_a, out) = common::run_ok("scc", include_str!("../../configs/scc-small.toml"));
    let files = check_folder(&out);
    let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "after.fits",
            "before.fits",
            "dark_hole.fits",
            "dm_phase.fits"
        ]
    );
    // The true focal field after correction is the after image's; the SCC estimates `I-`
    // (eq. 1-3) live on the control dark hole's pixels (inside dark_hole.fits's regions, as
    // many as summary.json counts) and nowhere else, and the correction lowers them as it
    // lowers the contrast.
    check_field_intensity(&files, &out, "after");
    let hole = files.iter().find(|f| f.name == "dark_hole.fits").unwrap();
    let pixels = common::summary(&out)["dark_hole"]["pixels"]
        .as_u64()
        .unwrap() as usize;
    let mut power = [0.0; 2];
    for (k, stem) in ["i_minus_before", "i_minus_after"].iter().enumerate() {
        let estimate = complex_field(&out, stem);
        assert_eq!(estimate.shape(), &hole.shape[..], "{stem}");
        let mut measured = 0;
        for (e, &region) in estimate.iter().zip(&hole.data) {
            if *e != Complex64::default() {
                assert!(region >= 1.0, "{stem}: {e} outside the dark hole");
                measured += 1;
            }
            power[k] += e.norm_sqr();
        }
        assert_eq!(measured, pixels, "{stem}");
    }
    assert!(power[1] < power[0], "sum |I-|^2 {power:?}");
    let (_b, out) = common::run_ok(
        "slopes",
        "subapertures_across = 8\n[[waves]]\namplitude_rad = 0.1\nangle_deg = 0.0\ncpa = 2.5\n",
    );
    let files = check_folder(&out);
    assert_eq!(files.len(), 2);
    assert_eq!(files[0].text("BUNIT"), "rad");
}

#[test]
fn source_date_epoch_sets_the_date() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::write_config(dir.path(), "image_size = 64\nbeam_ratio = 4.0\n");
    let out = dir.path().join("out");
    let o = common::snwfc("psf", &cfg, &out)
        .env("SOURCE_DATE_EPOCH", "951827696")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 951827696 s after the epoch is 2000-02-29T12:34:56 UTC (11016 days + 45296 s).
    assert_eq!(
        Fits::read(&out.join("psf.fits")).text("DATE"),
        "2000-02-29T12:34:56"
    );
}
