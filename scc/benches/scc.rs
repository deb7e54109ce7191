//! Criterion benches of the SCC hot paths (filled below).
fn main() {}
