//! Segmented telescope pupils: for each of the ELT, TMT, Keck and GMT, the segment
//! count, the unit D in metres and the binned open area against the exact one.
//!
//! `cargo run --release -p pupil --example segmented_pupils [pixels] [supersampling] [name]`
//! (name: one of elt, tmt, keck, gmt; all by default)

use optics_core::Grid;
use pupil::{elt, keck, tmt, GmtAperture, SegmentedAperture, SegmentedPupil};

fn report(name: &str, d_m: f64, ap: &impl SegmentedAperture, grid: &Grid, s: usize) {
    let p = SegmentedPupil::sample(grid, ap, s).expect("the aperture fits the grid");
    let (binned, exact) = (p.open_area(), ap.analytic_area());
    println!(
        "{name:5} segments {:4} (in map {:4})  D = {d_m:8.4} m  area {:10.4} m^2  exact {:10.4} m^2  rel {:+.2e}",
        ap.segment_count(),
        p.segments_present(),
        binned * d_m * d_m,
        exact * d_m * d_m,
        (binned - exact) / exact
    );
}

fn main() {
    let words: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<usize> = words.iter().filter_map(|a| a.parse().ok()).collect();
    let only = words.iter().find(|w| w.parse::<usize>().is_err()).cloned();
    let want = |name: &str| only.as_deref().is_none_or(|o| o.eq_ignore_ascii_case(name));
    let n = args.first().copied().unwrap_or(512);
    let s = args.get(1).copied().unwrap_or(8);
    let grid = match Grid::pupil_across(n) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = pupil::grey::check_supersampling(s) {
        eprintln!("{e}");
        std::process::exit(2);
    }
    println!("{n} px across D, supersampling {s}");
    if want("elt") {
        report("ELT", elt::diameter_m(), &elt::aperture(), &grid, s);
    }
    if want("tmt") {
        report("TMT", tmt::diameter_m(), &tmt::aperture(), &grid, s);
    }
    if want("keck") {
        report("Keck", keck::diameter_m(), &keck::aperture(), &grid, s);
    }
    if want("gmt") {
        let d = pupil::segmented::gmt::DIAMETER_M;
        report("GMT", d, &GmtAperture::new(), &grid, s);
    }
}
