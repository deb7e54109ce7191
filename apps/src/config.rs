//! TOML configuration loading: strict (`deny_unknown_fields` on every config struct), with
//! one-line error messages that name the file, the line and the field. Every error here is
//! bad input ([`crate::failure::BadInput`], exit code 2).

use crate::failure::BadInput;
use anyhow::Result;
use serde::de::DeserializeOwned;
use std::path::Path;

/// Reads and parses a TOML config into `T`; the error is a single line, a [`BadInput`].
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| BadInput(format!("cannot read config {}: {e}", path.display())))?;
    Ok(parse(&text).map_err(|e| BadInput(format!("config {}: {e}", path.display())))?)
}

/// Parses TOML text into `T`; the error message is one line (with the line number).
pub fn parse<T: DeserializeOwned>(text: &str) -> std::result::Result<T, String> {
    toml::from_str::<T>(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let msg = e.message().replace('\n', " ");
        match line {
            Some(l) => format!("line {l}: {msg}"),
            None => msg,
        }
    })
}
