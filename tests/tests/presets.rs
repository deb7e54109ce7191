//! The shipped configs under `configs/` are the library presets they stand for (issue 12,
//! issue 14 item 2): a preset used by `snwfc reproduce` or printed by `snwfc config print` and
//! a file a user runs cannot drift apart. Each config is parsed strictly (unknown keys and
//! unknown variants fail), must equal its preset field for field and must validate; every file
//! under `configs/` is covered.

use snwfc::coronagraph::CoronagraphConfig;
use snwfc::lab::LabConfig;
use snwfc::null::NullConfig;
use snwfc::psf::PsfConfig;
use snwfc::slopes::SlopesConfig;
use snwfc::super_nyquist::SccConfig;

fn shipped<T: serde::de::DeserializeOwned>(name: &str) -> T {
    let path = format!("{}/../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The shipped file `name` parsed as `T` equals `preset`, and `check` accepts it.
fn same<T, R, E>(name: &str, preset: T, check: impl FnOnce(&T) -> Result<R, E>)
where
    T: serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
    E: std::fmt::Debug,
{
    assert_eq!(shipped::<T>(name), preset, "configs/{name}");
    if let Err(e) = check(&preset) {
        panic!("configs/{name} does not validate: {e:?}");
    }
}

#[test]
fn every_shipped_config_is_its_preset_and_validates() {
    same(
        "airy-ring.toml",
        NullConfig::airy_ring(),
        NullConfig::validate,
    );
    same(
        "dark-ring.toml",
        NullConfig::dark_ring(),
        NullConfig::validate,
    );
    same("psf-clear.toml", PsfConfig::clear(), PsfConfig::validate);
    same("lab.toml", LabConfig::paper(), LabConfig::validate);
    same("slopes-lab.toml", SlopesConfig::lab(), SlopesConfig::setup);
    same(
        "slopes-2.5cpa.toml",
        SlopesConfig::single_wave(),
        SlopesConfig::setup,
    );
    same(
        "gpi-aplc.toml",
        CoronagraphConfig::gpi_paper(),
        CoronagraphConfig::validate,
    );
    same("scc-gpi.toml", SccConfig::default(), SccConfig::validate);
    same("scc-small.toml", SccConfig::small(), SccConfig::validate);
    let files = std::fs::read_dir(format!("{}/../configs", env!("CARGO_MANIFEST_DIR")))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(files, 9, "a new configs/*.toml needs its preset here");
}

/// The coronagraph table is one type: the SCC's default optics are the paper's APLC.
#[test]
fn the_scc_and_the_coronagraph_share_the_paper_aplc() {
    assert_eq!(
        SccConfig::default().coronagraph,
        CoronagraphConfig::gpi_paper().coronagraph
    );
}
