//! The shipped configs under `configs/` are the library presets they stand for (issue 12): a
//! preset used by `snwfc reproduce` and a file a user runs cannot drift apart. Each config is
//! parsed strictly (unknown keys fail) and must equal its preset field for field.

use coronagraph::CoronagraphConfig;
use snwfc::lab::LabConfig;
use snwfc::null::NullConfig;
use snwfc::super_nyquist::SccConfig;

fn shipped<T: serde::de::DeserializeOwned>(name: &str) -> T {
    let path = format!("{}/../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn airy_ring_toml_is_the_airy_ring_preset() {
    assert_eq!(
        shipped::<NullConfig>("airy-ring.toml"),
        NullConfig::airy_ring()
    );
}

#[test]
fn dark_ring_toml_is_the_dark_ring_preset() {
    assert_eq!(
        shipped::<NullConfig>("dark-ring.toml"),
        NullConfig::dark_ring()
    );
}

#[test]
fn lab_toml_is_the_paper_lab_preset() {
    assert_eq!(shipped::<LabConfig>("lab.toml"), LabConfig::paper());
}

#[test]
fn gpi_aplc_toml_is_the_gpi_paper_preset() {
    assert_eq!(
        shipped::<CoronagraphConfig>("gpi-aplc.toml"),
        CoronagraphConfig::gpi_paper()
    );
}

#[test]
fn scc_gpi_toml_is_the_scc_default() {
    assert_eq!(shipped::<SccConfig>("scc-gpi.toml"), SccConfig::default());
}
