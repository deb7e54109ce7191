//! FITS encoding (FITS standard 4.0): a primary HDU of 64-bit IEEE floats, an image
//! (`NAXIS = 2`) or a cube (`NAXIS = 3`), with the header of [`super::header::Header`] and the
//! `DATASUM` / `CHECKSUM` cards of the checksum convention (the standard's appendix J: the
//! 32-bit ones' complement sum of the HDU, its complement encoded in 16 ASCII characters so
//! that the whole HDU sums to -0), computed by `fitsio-pure`.

use super::header::{HeaderCard, HeaderValue};
use anyhow::{bail, Result};
use fitsio_pure::checksum::{checksum_blocks, encode_checksum};
use fitsio_pure::header::{header_byte_len, parse_header_blocks, serialize_header, Card};
use fitsio_pure::image_writer::ImageWriter;
use fitsio_pure::io::Cursor;
use fitsio_pure::value::Value;
use ndarray::{ArrayBase, Data, Dimension};
use std::path::Path;

fn card(c: &HeaderCard) -> Result<Card> {
    let value = match &c.value {
        HeaderValue::Float(v) => {
            if !v.is_finite() {
                bail!("FITS card {} is not finite ({v})", c.keyword);
            }
            Value::Float(*v)
        }
        HeaderValue::Int(v) => Value::Integer(*v),
        HeaderValue::Text(s) => Value::String(s.clone()),
        HeaderValue::Bool(b) => Value::Logical(*b),
    };
    let mut card = Card::new(&c.keyword, value)
        .map_err(|e| anyhow::anyhow!("FITS keyword {}: {e:?}", c.keyword))?;
    if !c.comment.is_empty() {
        card.comment = Some(c.comment.clone());
    }
    Ok(card)
}

/// Encodes `data` (an image `[row, col]` or a cube `[plane, row, col]`; row 0 written first,
/// i.e. shown at the bottom by DS9; `NAXIS1` is the last array axis) as a FITS primary HDU of
/// 64-bit floats with the given header cards, then `DATASUM` and `CHECKSUM`.
pub fn fits_bytes<S, D>(data: &ArrayBase<S, D>, cards: &[HeaderCard]) -> Result<Vec<u8>>
where
    S: Data<Elem = f64>,
    D: Dimension,
{
    if !(1..=3).contains(&data.ndim()) || data.is_empty() {
        bail!(
            "a FITS image has 1 to 3 non-empty axes, not {:?}",
            data.shape()
        );
    }
    if data.iter().any(|v| !v.is_finite()) {
        bail!("refusing to write a FITS image with NaN or infinite pixels");
    }
    let mut extra = cards.iter().map(card).collect::<Result<Vec<_>>>()?;
    // Placeholders, so that the stamped header has the same length and replaces the written
    // one in place (no second copy of the data).
    for keyword in ["DATASUM", "CHECKSUM"] {
        extra.push(
            Card::new(keyword, Value::String("0000000000000000".into()))
                .map_err(|e| anyhow::anyhow!("FITS keyword {keyword}: {e:?}"))?,
        );
    }
    let naxes: Vec<usize> = data.shape().iter().rev().copied().collect();
    // The file's final size, reserved once: the extra cards as serialized (long strings take
    // continuation cards), a block for the mandatory cards and `END`, the data padded to whole
    // blocks. A short guess grows the buffer by doubling mid-write (a 41 MB cube peaked at
    // 82 MB).
    let extra_len = serialize_header(&extra).map_or(80 * extra.len(), |h| h.len());
    let data_len = (8 * data.len()).div_ceil(2880) * 2880;
    let sink = Cursor::new(Vec::with_capacity(extra_len + 2880 + data_len));
    let mut w = ImageWriter::primary(sink, -64, &naxes, &extra)
        .map_err(|e| anyhow::anyhow!("FITS header: {e:?}"))?;
    let std_layout = data.as_standard_layout();
    let samples = std_layout.as_slice().expect("standard layout");
    w.write_samples(samples)
        .map_err(|e| anyhow::anyhow!("FITS data: {e:?}"))?;
    let mut bytes = w
        .finish()
        .map_err(|e| anyhow::anyhow!("FITS: {e:?}"))?
        .into_inner();
    // The checksums cover the header as written, so they are stamped on the written cards.
    let header_len = header_byte_len(&bytes).map_err(|e| anyhow::anyhow!("FITS: {e:?}"))?;
    let cards = parse_header_blocks(&bytes[..header_len])
        .map_err(|e| anyhow::anyhow!("FITS header: {e:?}"))?;
    let mut cards: Vec<Card> = cards.into_iter().filter(|c| !c.is_end()).collect();
    // DATASUM: the ones' complement sum of the data blocks (zero-padded by the writer);
    // CHECKSUM: the complement of the sum of the header (CHECKSUM all '0') and the data.
    let datasum = checksum_blocks(&bytes[header_len..]);
    set_text(&mut cards, "DATASUM", datasum.to_string());
    let header_sum =
        checksum_blocks(&serialize_header(&cards).map_err(|e| anyhow::anyhow!("FITS: {e:?}"))?);
    let encoded = encode_checksum(ones_complement_add(header_sum, datasum), true);
    set_text(
        &mut cards,
        "CHECKSUM",
        String::from_utf8_lossy(&encoded).into_owned(),
    );
    let header = serialize_header(&cards).map_err(|e| anyhow::anyhow!("FITS: {e:?}"))?;
    if header.len() != header_len {
        bail!("FITS: the stamped header changed length");
    }
    bytes[..header_len].copy_from_slice(&header);
    Ok(bytes)
}

fn set_text(cards: &mut [Card], keyword: &str, value: String) {
    if let Some(c) = cards.iter_mut().find(|c| c.keyword_str() == keyword) {
        c.value = Some(Value::String(value));
    }
}

/// The 32-bit ones' complement sum of `a` and `b` (end-around carry, per 16-bit half as the
/// checksum convention's reference code adds).
fn ones_complement_add(a: u32, b: u32) -> u32 {
    let sum = u64::from(a) + u64::from(b);
    let folded = (sum & 0xFFFF_FFFF) + (sum >> 32);
    ((folded & 0xFFFF_FFFF) + (folded >> 32)) as u32
}

/// Writes a FITS image or cube atomically.
pub fn write_fits<S, D>(path: &Path, data: &ArrayBase<S, D>, cards: &[HeaderCard]) -> Result<()>
where
    S: Data<Elem = f64>,
    D: Dimension,
{
    super::write_atomic(path, &fits_bytes(data, cards)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{Array2, Array3};

    #[test]
    fn fits_round_trips_through_fitsio_pure() {
        let img = Array2::from_shape_fn((3, 5), |(r, c)| r as f64 * 10.0 + c as f64);
        let bytes = fits_bytes(
            &img,
            &[HeaderCard::float("BEAMRAT", 4.0, "pixels per lambda/D")],
        )
        .unwrap();
        assert_eq!(bytes.len() % 2880, 0);
        let parsed = fitsio_pure::hdu::parse_fits(&bytes).unwrap();
        let hdu = &parsed.hdus[0];
        let data = fitsio_pure::image::read_image_physical(&bytes, hdu).unwrap();
        assert_eq!(data, img.iter().cloned().collect::<Vec<_>>());
        assert!(fitsio_pure::checksum::verify_checksum(&bytes, hdu));
        assert!(fitsio_pure::checksum::verify_datasum(&bytes, hdu));
        let text = String::from_utf8_lossy(&bytes[..2880]).to_string();
        assert!(text.contains("NAXIS1  =                    5"));
        assert!(text.contains("BEAMRAT"));
    }

    #[test]
    fn cubes_have_three_axes_last_array_axis_first() {
        let cube = Array3::from_shape_fn((2, 3, 4), |(p, r, c)| (p * 100 + r * 10 + c) as f64);
        let bytes = fits_bytes(&cube, &[]).unwrap();
        let text = String::from_utf8_lossy(&bytes[..2880]).to_string();
        assert!(text.contains("NAXIS   =                    3"));
        assert!(text.contains("NAXIS1  =                    4"));
        assert!(text.contains("NAXIS3  =                    2"));
    }

    #[test]
    fn non_finite_images_are_refused() {
        let mut img = Array2::zeros((2, 2));
        img[[0, 1]] = f64::NAN;
        assert!(fits_bytes(&img, &[]).is_err());
    }
}
