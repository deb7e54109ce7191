//! The fuzzer's bytes as edits of a small preset config: each edit names one field (a "knob")
//! and gives it a value read from the bytes, so that every input is a config of the right
//! shape whose numbers are anything (NaN, infinities, subnormals, 1e300, the bounds' edges),
//! while every size stays within the knob's small range.

use toml::{Table, Value};

/// Reads values from the fuzzer's bytes (zeros past the end).
pub struct Input<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Input<'a> {
    /// The reader at the first byte.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, at: 0 }
    }

    /// Whether bytes are left.
    pub fn is_empty(&self) -> bool {
        self.at >= self.data.len()
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        let value = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        value
    }

    /// Any f64, weighted towards the extremes: raw bits (NaN payloads included), the special
    /// values, huge and tiny magnitudes, and ordinary decimals `m 10^e` with `e` in [-20, 20].
    pub fn real(&mut self) -> f64 {
        match self.byte() % 16 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => f64::MAX,
            6 => f64::MIN_POSITIVE,
            7 => 5e-324 * f64::from(self.byte()),
            8 => f64::from(self.byte()) / 16.0,
            9 => -f64::from(self.byte()) / 16.0,
            10 => 1.0 - f64::EPSILON * f64::from(self.byte()),
            11 => 1e300 * f64::from(self.byte()),
            12 | 13 => {
                let mantissa = f64::from(u16::from_le_bytes([self.byte(), self.byte()]));
                let exponent = i32::from(self.byte() % 41) - 20;
                mantissa / 1000.0 * 10f64.powi(exponent)
            }
            _ => {
                let mut bits = [0u8; 8];
                for value in &mut bits {
                    *value = self.byte();
                }
                f64::from_le_bytes(bits)
            }
        }
    }

    /// An integer in `[low, high]`.
    pub fn int(&mut self, low: i64, high: i64) -> i64 {
        let span = (high - low + 1).max(1) as u64;
        let raw = u64::from(u16::from_le_bytes([self.byte(), self.byte()]));
        low + (raw % span) as i64
    }
}

/// How one field is edited.
#[derive(Clone, Copy)]
pub enum Knob {
    /// Any f64 ([`Input::real`]), or one of these values (the preset's and the bounds' edges).
    Real(&'static [f64]),
    /// An integer in the closed range.
    Int(i64, i64),
    /// A seed: any non-negative i64.
    Seed,
    /// A boolean.
    Bool,
    /// One of these spellings (unknown ones are for the parser's error path).
    Choice(&'static [&'static str]),
    /// Sine waves of eq. 5 (`[[sine_waves]]`), up to this many.
    Waves(usize),
    /// A `[bandpass]` of at most this many samples, or none.
    Band(i64),
    /// The field removed (its default).
    Remove,
}

impl Knob {
    fn value(self, input: &mut Input) -> Option<Value> {
        Some(match self {
            Knob::Real(typical) => {
                let choice = input.byte() as usize;
                if choice % 2 == 0 && !typical.is_empty() {
                    Value::Float(typical[(choice / 2) % typical.len()])
                } else {
                    Value::Float(input.real())
                }
            }
            Knob::Int(low, high) => Value::Integer(input.int(low, high)),
            Knob::Seed => Value::Integer(
                (u64::from(u16::from_le_bytes([input.byte(), input.byte()])) << 8) as i64,
            ),
            Knob::Bool => Value::Boolean(input.byte() % 2 == 1),
            Knob::Choice(names) => {
                Value::String(names[input.byte() as usize % names.len()].to_string())
            }
            Knob::Waves(most) => {
                let count = input.byte() as usize % (most + 1);
                Value::Array((0..count).map(|_| Value::Table(wave(input))).collect())
            }
            Knob::Band(most) => {
                if input.byte() % 4 == 0 {
                    return None;
                }
                Value::Table(band(input, most))
            }
            Knob::Remove => return None,
        })
    }
}

/// One `[[sine_waves]]` entry (or a `spot` / `speckle` table) of extreme values.
pub fn wave(input: &mut Input) -> Table {
    let mut table = Table::new();
    for key in ["amplitude_rad", "angle_deg", "cpa", "phase_rad"] {
        let value = match input.byte() % 4 {
            0 => input.real(),
            1 => f64::from(input.byte()) / 32.0,
            2 => f64::from(input.byte()) * 1e6,
            _ => -f64::from(input.byte()) / 8.0,
        };
        table.insert(key.into(), Value::Float(value));
    }
    table
}

/// A `[bandpass]` table of at most `most` samples: a fractional width and optional weights,
/// or an explicit list of wavelengths.
fn band(input: &mut Input, most: i64) -> Table {
    let mut table = Table::new();
    let samples = input.int(1, most);
    let reals = |input: &mut Input| -> Value {
        Value::Array((0..samples).map(|_| Value::Float(input.real())).collect())
    };
    match input.byte() % 3 {
        0 => {
            table.insert("fractional_width".into(), Value::Float(input.real()));
            table.insert("samples".into(), Value::Integer(samples));
        }
        1 => {
            let width = f64::from(input.byte()) / 128.0;
            table.insert("fractional_width".into(), Value::Float(width));
            table.insert("samples".into(), Value::Integer(samples));
            table.insert("weights".into(), reals(input));
        }
        _ => {
            table.insert("wavelengths_m".into(), reals(input));
            if input.byte() % 2 == 0 {
                table.insert("weights".into(), reals(input));
            }
        }
    }
    table
}

/// The preset `base` with the edits the bytes describe (at most 48): each edit is a byte
/// naming a knob of `knobs` (a dotted path and how it is edited), then the knob's value.
pub fn edited(base: &str, knobs: &[(&str, Knob)], data: &[u8]) -> Table {
    let mut table: Table = base.parse().expect("the preset parses");
    let mut input = Input::new(data);
    for _ in 0..48 {
        if input.is_empty() {
            break;
        }
        let (path, knob) = knobs[input.byte() as usize % knobs.len()];
        let value = knob.value(&mut input);
        set(&mut table, path, value);
    }
    table
}

/// Sets (or, with `None`, removes) the dotted `path` in `table`, making the tables on the way.
fn set(table: &mut Table, path: &str, value: Option<Value>) {
    let mut keys = path.split('.').peekable();
    let mut here = table;
    while let Some(key) = keys.next() {
        if keys.peek().is_none() {
            match value {
                Some(value) => here.insert(key.into(), value),
                None => here.remove(key),
            };
            return;
        }
        let entry = here
            .entry(key)
            .or_insert_with(|| Value::Table(Table::new()));
        if !entry.is_table() {
            *entry = Value::Table(Table::new());
        }
        here = entry.as_table_mut().expect("a table");
    }
}
