//! The GPI entrance pupil and its H-band Lyot stop (the paper's section 3 aperture) as grey
//! masks: the binned open area converges to the analytic area as the grid gets finer.
//!
//! Run: `cargo run --release --example gpi_pupil -p pupil`

use optics_core::Grid;
use pupil::gpi;

fn main() -> Result<(), pupil::Error> {
    let aperture = gpi::pupil_aperture();
    let stop = gpi::lyot_stop_080m12_04();
    println!(
        "GPI pupil: obscuration ratio {:.4}, {} spiders, analytic open area {:.6} D^2",
        aperture.obscuration_ratio(),
        aperture.spiders().len(),
        aperture.analytic_area()
    );
    println!("pixels across D   binned area / analytic (pupil)   (Lyot stop)");
    for n in [64, 128, 256, 512] {
        let grid = Grid::pupil_across(n)?;
        let p = pupil::open_area(&grid, &aperture.mask(&grid, 4)?);
        let s = pupil::open_area(&grid, &stop.mask(&grid, 4)?);
        println!(
            "{n:15}   {:30.6}   {:11.6}",
            p / aperture.analytic_area(),
            s / stop.analytic_area()
        );
    }
    // The stop passes this fraction of the pupil's open area.
    println!(
        "Lyot stop throughput (area ratio): {:.4}",
        stop.analytic_area() / aperture.analytic_area()
    );
    // A clear circle for comparison: pi / 4.
    let grid = Grid::pupil_across(256)?;
    let clear = pupil::open_area(&grid, &pupil::circular_pupil(&grid, 10)?);
    println!(
        "clear circle: {clear:.6} D^2 (pi/4 = {:.6})",
        std::f64::consts::PI / 4.0
    );
    Ok(())
}
