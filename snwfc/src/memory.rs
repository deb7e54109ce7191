//! Peak-memory estimates of the experiments, from the config alone, and the refusal
//! when a run would not fit.
//!
//! A large allocation that fails aborts the process, so every experiment estimates its peak
//! before it allocates: each estimate is the sum of the arrays the run holds at once at its
//! largest stage, counted in the code (named in each function's docs), plus
//! [`PROCESS_BASELINE_BYTES`]. The estimates model the `snwfc` binary, whose allocator maps
//! every block of 128 KiB or more on its own and unmaps it when freed
//! (`apps::memory::release_freed_arrays`): its resident set is the arrays alive at once. They
//! are reported as `peak_memory_estimate_bytes` in each `summary.json`; `apps/tests/memory.rs`
//! holds each experiment's within 10% of the measured peak resident set at two sizes.
//!
//! Per-thread buffers are counted for every core ([`std::thread::available_parallelism`],
//! rayon's default pool), so the estimate does not change with `RAYON_NUM_THREADS` (the
//! summary stays the same bytes) and bounds a run on fewer threads.

use crate::error::Result;
use crate::null::NullConfig;
use crate::psf::PsfConfig;

pub use crate::super_nyquist::SccSizes;
pub use coronagraph::memory::{screen_bytes, PROCESS_BASELINE_BYTES};

/// Bytes of one `f64`.
pub(crate) const F64: u64 = 8;
/// Bytes of one `Complex64`.
pub(crate) const C64: u64 = 16;

/// The encoder's buffer of a FITS file (`fitsio-pure`'s `ImageWriter`, its default chunk).
pub const FITS_CHUNK_BYTES: u64 = 1 << 20;

/// The header blocks of an `snwfc` FITS file (at most three 2880-byte blocks of cards).
const FITS_HEADER_BYTES: u64 = 3 * 2880;

/// The RGB canvas of a line plot (900 x 600 pixels).
const LINE_CANVAS_BYTES: u64 = 3 * 900 * 600;

/// The L3 size assumed where `/sys` does not give it.
const DEFAULT_L3_BYTES: u64 = 32 << 20;

/// The cores rayon's default pool uses.
pub fn threads() -> u64 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u64)
}

/// The write buffers of the writing stage, of a run whose files hold `files` bytes each in
/// memory while they are written ([`fits_write_bytes`], `.npy` bytes, PNG renderings): the
/// `snwfc` binary writes them in parallel, largest first, one per thread, so the
/// [`threads`] largest are in memory at once (with two threads, `snwfc coronagraph` peaked
/// 23 MB above its 1-thread run, 121 against 98 MB, `configs/gpi-aplc.toml`).
pub fn write_buffers(files: &[u64]) -> u64 {
    let mut sizes = files.to_vec();
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    sizes.iter().take(threads() as usize).sum()
}

/// Bytes of writing one FITS image of `pixels` f64 (then its `.npy` twin, one after the other
/// in the same task): the file's bytes in memory (header blocks and data, checksummed before
/// the write) and the encoder's [`FITS_CHUNK_BYTES`].
pub fn fits_write_bytes(pixels: u64) -> u64 {
    F64 * pixels + FITS_HEADER_BYTES + FITS_CHUNK_BYTES
}

/// The RGB canvas of one image plot of a `rows x cols` image: the plot side
/// `s = clamp(max(rows, cols), 560, 800)` plus 240 x 90 pixels of axes and colour bar.
fn png_canvas(rows: usize, cols: usize) -> u64 {
    let side = rows.max(cols).clamp(560, 800) as u64;
    3 * (side + 240) * (side + 90)
}

/// Bytes of rendering one image PNG of a `rows x cols` image (the `snwfc` binary's image
/// plots): the canvas and, while it is encoded, its copy handed to the encoder (the plot
/// area's bitmap, at most the canvas, is freed before). A run's writing stage holds one per
/// core ([`write_buffers`]) where its PNGs are the largest files.
pub fn png_render_bytes(rows: usize, cols: usize) -> u64 {
    2 * png_canvas(rows, cols)
}

/// Bytes of rendering image plots side by side into one PNG: every panel's canvas (kept until
/// they are joined), the joined canvas and its copy handed to the encoder.
pub fn panels_render_bytes(panels: &[(usize, usize)]) -> u64 {
    3 * panels.iter().map(|&(r, c)| png_canvas(r, c)).sum::<u64>()
}

/// Bytes of rendering one line plot PNG: its canvas and the encoder's copy.
pub fn line_png_bytes() -> u64 {
    2 * LINE_CANVAS_BYTES
}

/// The L3 cache of this machine (`/sys/devices/system/cpu/cpu0/cache/index3/size`), bytes;
/// `DEFAULT_L3_BYTES` where it cannot be read.
pub fn l3_bytes() -> u64 {
    std::fs::read_to_string("/sys/devices/system/cpu/cpu0/cache/index3/size")
        .ok()
        .and_then(|t| {
            let t = t.trim();
            let (digits, shift) = match t.strip_suffix('K') {
                Some(d) => (d, 10),
                None => match t.strip_suffix('M') {
                    Some(d) => (d, 20),
                    None => (t, 0),
                },
            };
            digits.parse::<u64>().ok().map(|v| v << shift)
        })
        .filter(|&b| b > 0)
        .unwrap_or(DEFAULT_L3_BYTES)
}

/// The packed left operand of a parallel faer matrix product of `rows x depth` f64 on `lanes`
/// threads, bytes: `private-gemm-x86` packs the operand's rows, `min(depth, 512)` columns at a
/// time, into a buffer of one L3 ([`l3_bytes`]) per thread, kept by the thread for the rest of
/// the run (a thread-local), the threads splitting the rows. The sequential factorisations'
/// products pack little (0.3 MiB of the buffer measured resident after the lab's SVD and the
/// apodizer design).
pub fn gemm_packing_bytes(rows: usize, depth: usize, lanes: u64) -> u64 {
    (F64 * rows as u64 * depth.min(512) as u64).min(lanes * l3_bytes())
}

/// `matrixmultiply`'s packing buffer of one complex product of an `m x k` by a `k x n`
/// matrix, bytes: its zgemm blocks (`mc = 32`, `kc = 256`, `nc = 512`), the left block packed
/// once per thread and the right one once (1.18 MB measured for the lab's noiseless-curve
/// engine, `m = k = 128`, `n = 688`, two threads), allocated for the product.
pub fn zgemm_packing_bytes(m: usize, k: usize, n: usize) -> u64 {
    C64 * k.min(256) as u64 * (m.min(32) as u64 * threads() + n.min(512) as u64)
}

/// The part of faer's workspace of the self-adjoint eigendecomposition of an `n x n` f64
/// matrix with its eigenvectors (sequential, `self_adjoint_evd_scratch`) that the solve
/// touches, bytes: the requirement (the tridiagonal copy, the Householder block and the
/// divide-and-conquer's two `n x n` buffers, about `3 n^2` f64) less one `n x n` f64, the
/// part the measured peaks leave out: the apodizer designs of 949, 1648 and 2552 blocked
/// samples peaked 4.0 to 4.3 `m^2` f64 above the rest of the run with the design matrix and
/// its eigenvectors (`2 m^2`).
pub fn evd_workspace_bytes(n: usize) -> u64 {
    use faer::linalg::evd::{self_adjoint_evd_scratch, ComputeEigenvectors};
    let required = self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::Yes,
        faer::Par::Seq,
        Default::default(),
    )
    .size_bytes() as u64;
    required.saturating_sub(F64 * (n * n) as u64)
}

/// The blocked samples of a focal mask `diameter` lambda/D across sampled at `samples` per
/// lambda/D: the unknowns of the eigen apodizer design, about `pi/4 (diameter x samples + 1)^2`
/// (949 counted against 940 for GPI's 5.6 lambda/D at 6), at most
/// [`coronagraph::apodizer::MAX_DESIGN_SAMPLES`].
pub(crate) fn blocked_mask_samples(diameter: f64, samples: f64) -> usize {
    let across = diameter * samples + 1.0;
    let blocked = (std::f64::consts::FRAC_PI_4 * across * across).ceil() as usize;
    blocked.min(coronagraph::apodizer::MAX_DESIGN_SAMPLES)
}

/// The eigen apodizer design (`coronagraph::design_apodizer`) of a `p x p` pupil with `m`
/// blocked mask samples ([`blocked_mask_samples`]), bytes: the design matrix `S` and its
/// eigenvectors (`m x m` f64 each), faer's eigen workspace ([`evd_workspace_bytes`]), the
/// squared pupil (`P x P` c64) and two candidate eigenfunctions (`P x P` f64).
pub(crate) fn apodizer_design_bytes(m: usize, p: usize) -> u64 {
    let (mm, pp) = ((m * m) as u64, (p * p) as u64);
    2 * F64 * mm + evd_workspace_bytes(m) + C64 * pp + 2 * F64 * pp
}

/// The refusal when `estimate` exceeds `limit_bytes`: the configuration error that
/// `validate()` returns, naming the parameters to reduce (`reduce`) and the limit's source.
pub fn check_peak(estimate: u64, limit_bytes: u64, limit_source: &str, reduce: &str) -> Result<()> {
    match coronagraph::memory::memory_refusal(estimate, limit_bytes, limit_source, reduce) {
        None => Ok(()),
        Some(e) => Err(e.into()),
    }
}

/// An `n x n` image of `f64`.
pub(crate) fn image(n: usize) -> u64 {
    F64 * (n as u64) * (n as u64)
}

/// The FFT propagator's `P x N` intermediate (optics-core `FftScratch::tiles`).
pub(crate) fn tiles(p: usize, n: usize) -> u64 {
    C64 * p as u64 * n as u64
}

/// The per-worker buffers of an FFT propagator's scratch for an `m`-point FFT, bytes
/// (optics-core's kernel, `FftScratch`: two workers a thread, each with a block of 128
/// columns, 2 KiB of c64 per row, of `m + 4` values, and RustFFT's scratch, counted as `m`
/// values), written when the scratch is made.
pub(crate) fn fft_workers(m: usize) -> u64 {
    let workers = 2 * threads();
    workers * C64 * (128 * (m as u64 + 4) + m as u64)
}

/// The writing stage's buffers ([`write_buffers`]) of a run whose files are `fits` `N x N`
/// FITS images (each with its `.npy` after it), `pngs` image PNGs and `lines` line plots.
pub(crate) fn image_writes(n: usize, fits: usize, pngs: usize, lines: usize) -> u64 {
    let mut files = vec![fits_write_bytes((n * n) as u64); fits];
    files.extend(std::iter::repeat_n(png_render_bytes(n, n), pngs));
    files.extend(std::iter::repeat_n(line_png_bytes(), lines));
    write_buffers(&files)
}

impl NullConfig {
    /// Columns of the nulling engine's focal-point kernels: the axis, the point, its pixel and
    /// the disc points, each shifted by `n k_anti` for `|n| <= n_max + 2`, with `n_max` from
    /// the truncation [`crate::null::NullSetup::new`] uses ([`crate::null::jacobi_anger_order`]
    /// at the Bessel start, which eq. 1's start is within a few percent of).
    pub fn engine_points(&self) -> u64 {
        self.engine_points_at(1.0)
    }

    /// [`NullConfig::engine_points`] of the engine at the wavelength `lambda_ref / scale`,
    /// where the anti-speckle's amplitude is `scale` times larger.
    fn engine_points_at(&self, scale: f64) -> u64 {
        let q = self.beam_ratio;
        let disc = optics_core::disc_points((0.0, 0.0), self.disc_radius_lambda_d, 1.0 / q).len();
        let a0 = crate::null::bessel_amplitude(self.spot.amplitude_rad, self.speckle.amplitude_rad)
            .unwrap_or(0.0);
        let n_max = crate::null::jacobi_anger_order(a0 * self.scan.fudge_max * scale);
        ((3 + disc) * (2 * (n_max as usize + 2) + 1)) as u64
    }

    /// The setup stage's largest arrays: the grey pupil (f64), the spot+speckle field (c64),
    /// the engine's focal-point kernels (`K_x^T`, `K_y` and the product `E K_x^T`: three
    /// `P x K` c64 for the [`NullConfig::engine_points`] `K`) and the product's packing
    /// ([`zgemm_packing_bytes`]).
    pub fn setup_bytes(&self) -> u64 {
        let p = (self.image_size as f64 / self.beam_ratio).round() as usize;
        let k = self.engine_points();
        let pp = (p * p) as u64;
        (F64 + C64) * pp + 3 * C64 * p as u64 * k + zgemm_packing_bytes(p, p, k as usize)
    }

    /// Peak memory of `snwfc null` (a validated config), bytes: the largest of
    /// - the setup stage ([`NullConfig::setup_bytes`]);
    /// - the images stage: the grey pupil (f64) and the spot+speckle field (c64) of the setup,
    ///   the pupil field with the anti-speckle (c64), the FFT's `P x N` intermediate (c64) and
    ///   the two `N x N` images (f64);
    /// - the writing stage: the two images and the buffers of the files written at once
    ///   ([`write_buffers`] of the two images' [`fits_write_bytes`], two PNG renderings,
    ///   [`png_render_bytes`], and the curve's plot);
    /// - with a `[bandpass]`, the images stage adds every wavelength's plan and one MFT
    ///   propagation;
    ///
    /// plus [`PROCESS_BASELINE_BYTES`].
    pub fn peak_memory_bytes(&self) -> u64 {
        let n = self.image_size;
        let p = (n as f64 / self.beam_ratio).round() as usize;
        let pupil = (p * p) as u64;
        let images = (F64 + 2 * C64) * pupil + tiles(p, n) + 2 * image(n);
        let writing = 2 * image(n) + image_writes(n, 2, 2, 1);
        // A band: the images stage holds every wavelength's plan (an MFT: four `N x P` c64) and
        // one MFT propagation (two `N x P` products, the `N x N` c64 field) at a time; the
        // per-wavelength engines are built one after the other, the largest at the shortest
        // wavelength (its anti-speckle `lambda_ref / lambda` times the centre's), beside the
        // setup's pupil and field.
        let band = crate::null::optional_bandpass(&self.bandpass, self.wavelength_m.get())
            .ok()
            .flatten();
        let samples = band.as_ref().map_or(0, |b| b.len() as u64);
        let np = (n * p) as u64;
        let (band, engines) = match band {
            None => (0, 0),
            Some(b) => {
                let shortest = b
                    .wavelengths()
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                let scale = (b.centre() / shortest).max(1.0);
                let engine =
                    (F64 + C64) * pupil + 3 * C64 * p as u64 * self.engine_points_at(scale);
                (
                    samples * 4 * C64 * np + 2 * C64 * np + C64 * (n * n) as u64,
                    engine,
                )
            }
        };
        PROCESS_BASELINE_BYTES
            + self
                .setup_bytes()
                .max(engines)
                .max(images + band)
                .max(writing)
    }
}

impl PsfConfig {
    /// Peak memory of `snwfc psf` (a validated config), bytes: the larger of the FFT stage (the
    /// grey pupil, the pupil field, the FFT's `P x N` intermediate and the image) and the
    /// writing stage (the intensity and contrast images and the buffers of the files written at
    /// once, [`write_buffers`] of the two images' [`fits_write_bytes`] and a PNG rendering,
    /// [`png_render_bytes`]), plus
    /// [`PROCESS_BASELINE_BYTES`]; with a `[bandpass]`, the per-wavelength plans, one
    /// propagation and the cube (counted in the code).
    pub fn peak_memory_bytes(&self) -> u64 {
        let n = self.image_size;
        let p = (n as f64 / self.beam_ratio).round() as usize;
        let pupil = (p * p) as u64;
        let fft = (F64 + C64) * pupil + tiles(p, n) + image(n);
        let writing = 2 * image(n) + image_writes(n, 2, 1, 0);
        let samples = crate::null::optional_bandpass(&self.bandpass, self.wavelength_m.get())
            .ok()
            .flatten()
            .map_or(0, |b| b.len() as u64);
        if samples == 0 {
            return PROCESS_BASELINE_BYTES + fft.max(writing);
        }
        // A band: every wavelength's plan is held (an MFT keeps four `N x P` c64 matrices), one
        // wavelength is propagated at a time (the MFT's two `N x P` products and the `N x N` c64
        // field), the cube and the sum are kept, and the writing stage adds the cube's FITS
        // buffer.
        let (np, cube) = ((n * p) as u64, samples * image(n));
        let plans = samples * 4 * C64 * np;
        let propagation = (F64 + C64) * pupil + 2 * C64 * np + C64 * (n * n) as u64 + image(n);
        let band = plans + propagation + cube + image(n);
        PROCESS_BASELINE_BYTES + band.max(writing + 2 * cube)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The L3 of `/sys` is read in bytes, and a product's packing is capped at one L3 a thread.
    #[test]
    fn gemm_packing_is_capped_at_one_l3_per_thread() {
        let l3 = l3_bytes();
        assert!(l3 >= 1 << 20, "{l3}");
        assert_eq!(gemm_packing_bytes(100, 40, 2), 8 * 100 * 40);
        assert_eq!(gemm_packing_bytes(100, 4000, 2), 8 * 100 * 512);
        assert_eq!(gemm_packing_bytes(1 << 20, 4000, 2), 2 * l3);
    }

    /// The refusal is the configuration error and names what to reduce and the limit.
    #[test]
    fn refusal_names_the_parameters() {
        assert!(check_peak(10, 10, "--max-memory", "image_size").is_ok());
        let e =
            check_peak(3 << 30, 1 << 30, "--max-memory", "pupil_pixels, image_size").unwrap_err();
        assert!(matches!(e, crate::Error::Param(_)));
        let msg = e.to_string();
        for part in [
            "pupil_pixels/image_size",
            "3.00 GiB",
            "1.00 GiB",
            "--max-memory",
        ] {
            assert!(msg.contains(part), "{msg}");
        }
        assert!(!msg.contains('\n'));
    }
}
