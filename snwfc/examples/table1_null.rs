//! One case of the paper's Table 1 (section 2.1-2.2): the "Airy ring" speckle nulled by a
//! third sine wave at the full 2048^2 size. Prints our anti-speckle beside Table 1's and the
//! contrast at the point of interest before and after (the README's Table 1 section says why
//! our phase and amplitude differ from the paper's).
//!
//! Run: `cargo run --release --example table1_null -p snwfc`

use snwfc::null::{run, NullConfig};

fn main() -> Result<(), snwfc::Error> {
    let config = NullConfig::airy_ring();
    let result = run(&config)?;
    let s = &result.summary;
    let a = &s.anti_speckle;
    let [x, y] = s.point_of_interest_lambda_d;
    println!(
        "case {}: point of interest ({x:.3}, {y:.3}) lambda/D",
        s.case
    );
    let paper = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v}"));
    println!("                 ours        Table 1");
    println!("cpa        {:10.4}   {:>10}", a.cpa, paper(a.paper_cpa));
    println!(
        "angle deg  {:10.4}   {:>10}",
        a.angle_deg,
        paper(a.paper_angle_deg)
    );
    println!(
        "phase rad  {:10.4}   {:>10}",
        a.phase_rad,
        paper(a.paper_phase_rad)
    );
    println!(
        "ampl. rad  {:10.5}   {:>10}",
        a.amplitude_rad,
        paper(a.paper_amplitude_rad)
    );
    println!(
        "contrast at the nearest pixel: {:.3e} before, {:.3e} after ({} evaluations)",
        s.initial_contrast.pixel, s.final_contrast.pixel, s.evaluations
    );
    println!(
        "the star's own contrast there: {:.3e}",
        s.point_geometry.star_contrast
    );
    Ok(())
}
