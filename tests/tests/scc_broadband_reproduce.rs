//! Regenerates the README's `scc-broadband` table alone (the `snwfc reproduce` full run's
//! section 3 in broadband light, [`snwfc::reproduce::scc_broadband`]), without the 27-minute
//! full run: `cargo test --release -p tests --test scc_broadband_reproduce -- --ignored
//! --nocapture` prints the table with its markers and writes it to
//! `target/scc-broadband-table.md` (and the summaries to `target/scc-broadband.json`), to
//! paste between the README's markers. Not a CI test (minutes at the paper's size).

#[test]
#[ignore]
fn regenerate_the_scc_broadband_table() {
    let t0 = std::time::Instant::now();
    let r = snwfc::reproduce::scc_broadband::run(&snwfc::NoProgress).unwrap();
    let md = snwfc::reproduce::scc_broadband::table(&r).markdown();
    let dir = format!("{}/../target", env!("CARGO_MANIFEST_DIR"));
    std::fs::write(format!("{dir}/scc-broadband-table.md"), &md).unwrap();
    let json = serde_json::to_string_pretty(&r).unwrap();
    std::fs::write(format!("{dir}/scc-broadband.json"), json).unwrap();
    println!("{md}");
    println!("runtime {:.1} s", t0.elapsed().as_secs_f64());
}
