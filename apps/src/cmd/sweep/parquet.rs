//! The results table as Apache Parquet, through the `parquet` crate's low-level column writer
//! (no Arrow, no compression codecs: `default-features = false`). One row group; each column
//! is OPTIONAL (a summary key a case lacks is null) and typed from its cells: INT64 when every
//! value is an integer, DOUBLE when every value is a number, BOOLEAN, else a UTF-8 string
//! (`pandas.read_parquet` / `pyarrow.parquet.read_table` read it as the CSV's columns). The
//! bytes depend only on the table (same table, same bytes).

use super::table::{Cell, Table};
use anyhow::Result;
use parquet::basic::{LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::sync::Arc;

/// The physical type a column's cells take.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Int,
    Float,
    Bool,
    Text,
}

fn kind(cells: &[&Cell]) -> Kind {
    let present = || cells.iter().filter(|c| !matches!(c, Cell::Missing));
    if present().all(|c| matches!(c, Cell::Int(_))) {
        Kind::Int
    } else if present().all(|c| matches!(c, Cell::Int(_) | Cell::Float(_))) {
        Kind::Float
    } else if present().all(|c| matches!(c, Cell::Bool(_))) {
        Kind::Bool
    } else {
        Kind::Text
    }
}

/// The Parquet file of `t`, in memory.
pub fn bytes(t: &Table) -> Result<Vec<u8>> {
    let columns: Vec<Vec<&Cell>> = (0..t.columns.len())
        .map(|j| t.rows.iter().map(|r| &r[j]).collect())
        .collect();
    let kinds: Vec<Kind> = columns.iter().map(|c| kind(c)).collect();
    let mut fields = Vec::new();
    for (name, k) in t.columns.iter().zip(&kinds) {
        let physical = match k {
            Kind::Int => Physical::INT64,
            Kind::Float => Physical::DOUBLE,
            Kind::Bool => Physical::BOOLEAN,
            Kind::Text => Physical::BYTE_ARRAY,
        };
        let mut b =
            Type::primitive_type_builder(name, physical).with_repetition(Repetition::OPTIONAL);
        if *k == Kind::Text {
            b = b.with_logical_type(Some(LogicalType::String));
        }
        fields.push(Arc::new(b.build()?));
    }
    let schema = Arc::new(
        Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()?,
    );
    let props = Arc::new(WriterProperties::builder().build());
    let mut buf = Vec::new();
    let mut writer = SerializedFileWriter::new(&mut buf, schema, props)?;
    let mut group = writer.next_row_group()?;
    let mut j = 0;
    while let Some(mut col) = group.next_column()? {
        let cells = &columns[j];
        let def: Vec<i16> = cells
            .iter()
            .map(|c| i16::from(!matches!(c, Cell::Missing)))
            .collect();
        match kinds[j] {
            Kind::Int => {
                let v: Vec<i64> = cells
                    .iter()
                    .filter_map(|c| match c {
                        Cell::Int(i) => Some(*i),
                        _ => None,
                    })
                    .collect();
                col.typed::<Int64Type>().write_batch(&v, Some(&def), None)?;
            }
            Kind::Float => {
                let v: Vec<f64> = cells.iter().filter_map(|c| c.as_f64()).collect();
                col.typed::<DoubleType>()
                    .write_batch(&v, Some(&def), None)?;
            }
            Kind::Bool => {
                let v: Vec<bool> = cells
                    .iter()
                    .filter_map(|c| match c {
                        Cell::Bool(b) => Some(*b),
                        _ => None,
                    })
                    .collect();
                col.typed::<BoolType>().write_batch(&v, Some(&def), None)?;
            }
            Kind::Text => {
                let v: Vec<ByteArray> = cells
                    .iter()
                    .filter(|c| !matches!(c, Cell::Missing))
                    .map(|c| ByteArray::from(c.label().as_str()))
                    .collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&v, Some(&def), None)?;
            }
        }
        col.close()?;
        j += 1;
    }
    group.close()?;
    writer.close()?;
    Ok(buf)
}
