//! The README's generated tables: number formatting at the printed precision, Markdown tables
//! between `<!-- reproduce:NAME:begin -->` / `<!-- reproduce:NAME:end -->` markers, and the
//! comparison of a freshly generated set of tables with the README's.
//!
//! A table is a [`Table`]: a header, rows of cells, and the number of leading cells that name a
//! row (its key). The fast reproduction produces a subset of the rows of the full one; the
//! README check compares every row the fast run produced with the README row of the same key,
//! cell by cell as printed, so a number that moves at its printed precision fails the check.

use std::fmt::Write as _;

/// Contrasts below this are zero to rounding: two real parameters can zero the field at one
/// point, and what is left (1e-16 to 1e-15 of the peak) is the last bits of the FFT, not
/// physics; the table prints `< 1e-12` for them.
pub const ROUNDING_FLOOR: f64 = 1e-12;

/// A cell the run did not compute (the fast subset's columns over every seed): printed as is,
/// and never compared with the README ([`differences`]), so the fast run pins the cells it
/// computes and leaves the full run's to the full run.
pub const NOT_RUN: &str = "(not run)";

/// `x` in scientific notation with `digits` digits after the point, Rust style (`4.24e-7`).
pub fn sci(x: f64, digits: usize) -> String {
    if x == 0.0 {
        return format!("{:.digits$}", 0.0);
    }
    format!("{x:.digits$e}")
}

/// A contrast: [`sci`] with two digits, or `< 1e-12` below [`ROUNDING_FLOOR`].
pub fn contrast(x: f64) -> String {
    if x.abs() < ROUNDING_FLOOR {
        "< 1e-12".into()
    } else {
        sci(x, 2)
    }
}

/// `x` with `digits` digits after the point; a value that rounds to zero prints without a sign.
pub fn fixed(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// One generated Markdown table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Marker name (`table1`, `scc`, ...).
    pub name: &'static str,
    /// Column titles.
    pub header: Vec<String>,
    /// Rows of cells, as printed.
    pub rows: Vec<Vec<String>>,
    /// The number of leading cells that identify a row.
    pub key_cells: usize,
}

impl Table {
    /// A table with the given marker name, header (its column titles as the Markdown header
    /// row writes them, separated by ` | `) and key width.
    pub fn new(name: &'static str, header: &str, key_cells: usize) -> Self {
        Self {
            name,
            header: header.split(" | ").map(str::to_string).collect(),
            rows: Vec::new(),
            key_cells,
        }
    }

    /// Appends a row.
    pub fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len(), "table {}", self.name);
        self.rows.push(row);
    }

    /// The table as Markdown between its markers.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "<!-- reproduce:{}:begin -->", self.name);
        let line = |cells: &[String]| format!("| {} |", cells.join(" | "));
        let _ = writeln!(s, "{}", line(&self.header));
        let _ = writeln!(
            s,
            "|{}",
            self.header.iter().map(|_| "---|").collect::<String>()
        );
        for r in &self.rows {
            let _ = writeln!(s, "{}", line(r));
        }
        let _ = writeln!(s, "<!-- reproduce:{}:end -->", self.name);
        s
    }
}

/// Splits a Markdown table row into its trimmed cells (`\|` inside a cell is kept).
pub fn cells(line: &str) -> Vec<String> {
    let inner = line.trim().trim_start_matches('|').trim_end_matches('|');
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut prev = '\0';
    for c in inner.chars() {
        if c == '|' && prev != '\\' {
            out.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(c);
        }
        prev = c;
    }
    out.push(cur.trim().to_string());
    out
}

/// The lines strictly between the markers of table `name` in `text`, or `None`.
pub fn block<'a>(text: &'a str, name: &str) -> Option<Vec<&'a str>> {
    let begin = format!("<!-- reproduce:{name}:begin -->");
    let end = format!("<!-- reproduce:{name}:end -->");
    let start = text.find(&begin)? + begin.len();
    let stop = start + text[start..].find(&end)?;
    Some(
        text[start..stop]
            .lines()
            .filter(|l| !l.trim().is_empty())
            .collect(),
    )
}

/// `text` with each table's block (markers included) replaced by the table's Markdown; a table
/// whose markers are missing is an error naming it.
pub fn splice(text: &str, tables: &[Table]) -> Result<String, String> {
    let mut out = text.to_string();
    for t in tables {
        let begin = format!("<!-- reproduce:{}:begin -->", t.name);
        let end = format!("<!-- reproduce:{}:end -->", t.name);
        let a = out
            .find(&begin)
            .ok_or_else(|| format!("no `{begin}` marker"))?;
        let b = a
            + out[a..]
                .find(&end)
                .ok_or_else(|| format!("no `{end}` marker after `{begin}`"))?
            + end.len();
        let md = t.markdown();
        out.replace_range(a..b, md.trim_end_matches('\n'));
    }
    Ok(out)
}

/// Every difference between the rows of `tables` and the README `text`, one line each: a
/// missing block, a different header, a row whose key is not in the README, or a cell that
/// differs as printed. Rows of the README that `tables` does not have (the full run's rows, when
/// `tables` come from the fast one) are not compared, nor are the [`NOT_RUN`] cells of a row it
/// has.
pub fn differences(text: &str, tables: &[Table]) -> Vec<String> {
    let mut diffs = Vec::new();
    for t in tables {
        let Some(lines) = block(text, t.name) else {
            diffs.push(format!("table {}: no markers in the README", t.name));
            continue;
        };
        let parsed: Vec<Vec<String>> = lines.iter().map(|l| cells(l)).collect();
        if parsed.first() != Some(&t.header) {
            diffs.push(format!(
                "table {}: header differs: README {:?}, code {:?}",
                t.name,
                parsed.first(),
                t.header
            ));
            continue;
        }
        let body = parsed.get(2..).unwrap_or_default();
        for row in &t.rows {
            let key = &row[..t.key_cells];
            match body
                .iter()
                .find(|r| r.len() >= t.key_cells && &r[..t.key_cells] == key)
            {
                None => diffs.push(format!(
                    "table {}: row {:?} is not in the README",
                    t.name,
                    key.join(" | ")
                )),
                Some(readme) => {
                    for (i, (ours, theirs)) in row.iter().zip(readme.iter()).enumerate() {
                        if ours != theirs && ours != NOT_RUN {
                            diffs.push(format!(
                                "table {}, row {:?}, column {:?}: README {theirs}, code {ours}",
                                t.name,
                                key.join(" | "),
                                t.header[i]
                            ));
                        }
                    }
                    if readme.len() != row.len() {
                        diffs.push(format!(
                            "table {}, row {:?}: README has {} cells, code {}",
                            t.name,
                            key.join(" | "),
                            readme.len(),
                            row.len()
                        ));
                    }
                }
            }
        }
    }
    diffs
}

/// Every difference between `tables` (a full run's) and the README `text`, one line each,
/// naming the table, the row and the column: a table without markers, a README table that
/// `tables` lacks, a different header, a row missing on either side or out of order, a cell
/// that differs as printed, and any [`NOT_RUN`] cell (a full run has none). Where
/// [`differences`] checks the rows a fast run produces, this checks every generated cell.
pub fn every_difference(text: &str, tables: &[Table]) -> Vec<String> {
    let mut diffs = Vec::new();
    for name in marker_names(text) {
        if !tables.iter().any(|t| t.name == name) {
            diffs.push(format!("table {name}: in the README, not generated"));
        }
    }
    for t in tables {
        let Some(lines) = block(text, t.name) else {
            diffs.push(format!("table {}: no markers in the README", t.name));
            continue;
        };
        let parsed: Vec<Vec<String>> = lines.iter().map(|l| cells(l)).collect();
        if parsed.first() != Some(&t.header) {
            diffs.push(format!(
                "table {}: header differs: README {:?}, code {:?}",
                t.name,
                parsed.first(),
                t.header
            ));
            continue;
        }
        let body = parsed.get(2..).unwrap_or_default();
        for i in 0..body.len().max(t.rows.len()) {
            let key = |row: &[String]| row[..t.key_cells.min(row.len())].join(" | ");
            match (t.rows.get(i), body.get(i)) {
                (Some(row), Some(readme)) if key(row) != key(readme) => diffs.push(format!(
                    "table {}, row {}: README {:?}, code {:?}",
                    t.name,
                    i + 1,
                    key(readme),
                    key(row)
                )),
                (Some(row), Some(readme)) => {
                    for (j, column) in t.header.iter().enumerate() {
                        let (ours, theirs) = (row.get(j), readme.get(j));
                        if ours != theirs || ours.is_some_and(|c| c == NOT_RUN) {
                            diffs.push(format!(
                                "table {}, row {:?}, column {column:?}: README {}, code {}",
                                t.name,
                                key(row),
                                theirs.map_or("(none)", String::as_str),
                                ours.map_or("(none)", String::as_str)
                            ));
                        }
                    }
                }
                (Some(row), None) => diffs.push(format!(
                    "table {}, row {:?}: generated, not in the README",
                    t.name,
                    key(row)
                )),
                (None, Some(readme)) => diffs.push(format!(
                    "table {}, row {:?}: in the README, not generated",
                    t.name,
                    key(readme)
                )),
                (None, None) => {}
            }
        }
    }
    diffs
}

/// The names of every `<!-- reproduce:NAME:begin -->` marker in `text`, in order.
pub fn marker_names(text: &str) -> Vec<&str> {
    text.match_indices("<!-- reproduce:")
        .filter_map(|(at, m)| text[at + m.len()..].split_once(" -->"))
        .filter_map(|(inner, _)| inner.strip_suffix(":begin"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_at_the_printed_precision() {
        assert_eq!(sci(4.2449e-7, 2), "4.24e-7");
        assert_eq!(sci(1.0e-3, 1), "1.0e-3");
        assert_eq!(contrast(5.58e-16), "< 1e-12");
        assert_eq!(contrast(9.61e-5), "9.61e-5");
        assert_eq!(fixed(-0.0004, 3), "0.000");
        assert_eq!(fixed(-1.23456, 3), "-1.235");
    }

    #[test]
    fn splice_then_compare_finds_no_difference_and_a_moved_cell() {
        let mut t = Table::new("demo", "case | value", 1);
        t.push(vec!["a".into(), "1.00e-3".into()]);
        t.push(vec!["b \\| c".into(), "2.00e-3".into()]);
        let readme =
            "intro\n<!-- reproduce:demo:begin -->\nold\n<!-- reproduce:demo:end -->\nend\n";
        let new = splice(readme, std::slice::from_ref(&t)).unwrap();
        assert!(new.starts_with("intro\n<!-- reproduce:demo:begin -->\n| case | value |"));
        assert!(new.ends_with("<!-- reproduce:demo:end -->\nend\n"));
        assert!(differences(&new, std::slice::from_ref(&t)).is_empty());
        // A subset of the rows compares clean; a moved cell does not.
        let mut fast = Table::new("demo", "case | value", 1);
        fast.push(vec!["a".into(), "1.01e-3".into()]);
        let d = differences(&new, &[fast]);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].contains("README 1.00e-3, code 1.01e-3"), "{}", d[0]);
    }

    #[test]
    fn a_not_run_cell_is_not_compared_and_the_others_are() {
        let mut full = Table::new("demo", "case | mean | seed 1", 1);
        full.push(vec!["a".into(), "4.00e-7".into(), "3.00e-7".into()]);
        let readme = splice(
            "<!-- reproduce:demo:begin -->\n<!-- reproduce:demo:end -->\n",
            std::slice::from_ref(&full),
        )
        .unwrap();
        let mut fast = Table::new("demo", "case | mean | seed 1", 1);
        fast.push(vec!["a".into(), NOT_RUN.into(), "3.00e-7".into()]);
        assert!(differences(&readme, std::slice::from_ref(&fast)).is_empty());
        fast.rows[0][2] = "3.01e-7".into();
        let d = differences(&readme, &[fast]);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].contains("column \"seed 1\""), "{}", d[0]);
    }

    #[test]
    fn missing_markers_are_reported() {
        let t = Table::new("absent", "x", 1);
        assert!(splice("no markers", std::slice::from_ref(&t)).is_err());
        assert_eq!(differences("no markers", &[t]).len(), 1);
    }

    #[test]
    fn every_difference_finds_each_kind_of_mismatch_and_none_on_a_splice() {
        let mut t = Table::new("demo", "case | value", 1);
        t.push(vec!["a".into(), "1.00e-3".into()]);
        t.push(vec!["b".into(), "2.00e-3".into()]);
        let readme = "<!-- reproduce:demo:begin -->\n<!-- reproduce:demo:end -->\n\
                      <!-- reproduce:other:begin -->\n<!-- reproduce:other:end -->\n";
        let new = splice(readme, std::slice::from_ref(&t)).unwrap();
        assert_eq!(marker_names(&new), ["demo", "other"]);
        // The README's `other` table is not generated.
        assert_eq!(every_difference(&new, std::slice::from_ref(&t)).len(), 1);
        let only = splice(
            "<!-- reproduce:demo:begin -->\n<!-- reproduce:demo:end -->\n",
            std::slice::from_ref(&t),
        )
        .unwrap();
        assert!(every_difference(&only, std::slice::from_ref(&t)).is_empty());
        // A moved cell, a missing row, a NOT_RUN cell.
        let mut moved = t.clone();
        moved.rows[1][1] = "2.01e-3".into();
        let d = every_difference(&only, &[moved]);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].contains("row \"b\", column \"value\""), "{}", d[0]);
        let mut short = t.clone();
        short.rows.pop();
        let d = every_difference(&only, &[short]);
        assert!(d.len() == 1 && d[0].contains("not generated"), "{d:?}");
        let mut not_run = t.clone();
        not_run.rows[0][1] = NOT_RUN.into();
        let readme = splice(&only, std::slice::from_ref(&not_run)).unwrap();
        assert_eq!(every_difference(&readme, &[not_run]).len(), 1);
    }
}
