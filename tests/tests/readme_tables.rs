//! Every generated table of the README, rendered from the committed full run.
//!
//! `tests/data/reproduction.json` is the `reproduction.json` of one full
//! `snwfc reproduce --out DIR` run (every seed, every band), committed as written. This test
//! reads it back bit for bit ([`snwfc::reproduce::json`]), renders every table through the
//! code `snwfc reproduce` renders with ([`Record::tables`]) and requires each to equal the
//! README's between its `<!-- reproduce:NAME:begin/end -->` markers, cell by cell: the tables,
//! the rows, their order and every cell as printed, so no generated cell can be edited by hand.
//! It is a **regression pin** (no physics runs here): `tests/tests/readme_pins.rs` ties the
//! committed file to the code by requiring the fast run to equal its seed-1 runs at full
//! precision. When a physics number moves, rerun the full reproduction, commit its
//! `reproduction.json` here and regenerate the README (`--update-readme README.md`).

use snwfc::reproduce::markdown;
use snwfc::reproduce::record::Record;

/// The committed full run, read back.
fn committed() -> Record {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/reproduction.json");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Record::from_json(&text).unwrap()
}

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap()
}

#[test]
fn every_readme_table_equals_the_committed_full_run_cell_by_cell() {
    let record = committed();
    assert!(
        !record.fast && record.only.is_empty(),
        "tests/data/reproduction.json must be a full run of every section"
    );
    let tables = record.tables();
    let diffs = markdown::every_difference(&readme(), &tables);
    assert!(
        diffs.is_empty(),
        "the README's generated tables differ from the committed full run ({} cells); \
         regenerate them from a full run (`cargo run --release -p apps -- reproduce --out DIR \
         --update-readme README.md`, then commit DIR/reproduction.json as \
         tests/data/reproduction.json) and say in the commit why the numbers moved:\n{}",
        diffs.len(),
        diffs.join("\n")
    );
}

#[test]
fn the_committed_run_renders_every_readme_table_in_readme_order() {
    let tables = committed().tables();
    let generated: Vec<&str> = tables.iter().map(|t| t.name).collect();
    assert_eq!(generated, markdown::marker_names(&readme()));
}
