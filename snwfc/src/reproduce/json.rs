//! Reading `reproduction.json` back exactly: a JSON reader whose numbers are parsed by the
//! standard library (`str::parse::<f64>`, correctly rounded), so that every float the
//! reproduction wrote (shortest round-trip form) reads back as the same bits. The default
//! `serde_json` reader is best-effort on floats (a 17-digit mantissa or an exponent beyond
//! 1e±22 can land one ulp away), which would make the full-precision comparison of the fast
//! run with the committed full run (`tests/tests/readme_pins.rs`) fail for no physical reason.
//! Strings are decoded by `serde_json` itself.

use serde_json::{Map, Number, Value};

/// `text` as a [`Value`], every number read exactly (integers as integers, anything with a
/// fraction or an exponent as the nearest `f64`); an error names the byte offset.
pub fn parse(text: &str) -> Result<Value, String> {
    let mut reader = Reader {
        bytes: text.as_bytes(),
        text,
        at: 0,
    };
    let value = reader.value()?;
    reader.skip_space();
    if reader.at != reader.bytes.len() {
        return Err(format!("trailing text at byte {}", reader.at));
    }
    Ok(value)
}

/// The reader's position in the text.
struct Reader<'a> {
    bytes: &'a [u8],
    text: &'a str,
    at: usize,
}

impl Reader<'_> {
    fn skip_space(&mut self) {
        while self.bytes.get(self.at).is_some_and(u8::is_ascii_whitespace) {
            self.at += 1;
        }
    }

    fn error(&self, what: &str) -> String {
        format!("{what} at byte {}", self.at)
    }

    /// Consumes `byte` (after white space) or fails.
    fn expect(&mut self, byte: u8) -> Result<(), String> {
        self.skip_space();
        if self.bytes.get(self.at) == Some(&byte) {
            self.at += 1;
            Ok(())
        } else {
            Err(self.error(&format!("expected `{}`", byte as char)))
        }
    }

    fn value(&mut self) -> Result<Value, String> {
        self.skip_space();
        match self.bytes.get(self.at) {
            Some(b'{') => self.object(),
            Some(b'[') => self.array(),
            Some(b'"') => self.string().map(Value::String),
            Some(b't') => self.word("true", Value::Bool(true)),
            Some(b'f') => self.word("false", Value::Bool(false)),
            Some(b'n') => self.word("null", Value::Null),
            Some(_) => self.number(),
            None => Err(self.error("unexpected end")),
        }
    }

    fn word(&mut self, word: &str, value: Value) -> Result<Value, String> {
        if self.text[self.at..].starts_with(word) {
            self.at += word.len();
            Ok(value)
        } else {
            Err(self.error("unknown word"))
        }
    }

    fn object(&mut self) -> Result<Value, String> {
        self.expect(b'{')?;
        let mut map = Map::new();
        self.skip_space();
        if self.bytes.get(self.at) == Some(&b'}') {
            self.at += 1;
            return Ok(Value::Object(map));
        }
        loop {
            self.skip_space();
            let key = self.string()?;
            self.expect(b':')?;
            map.insert(key, self.value()?);
            self.skip_space();
            match self.bytes.get(self.at) {
                Some(b',') => self.at += 1,
                Some(b'}') => {
                    self.at += 1;
                    return Ok(Value::Object(map));
                }
                _ => return Err(self.error("expected `,` or `}`")),
            }
        }
    }

    fn array(&mut self) -> Result<Value, String> {
        self.expect(b'[')?;
        let mut items = Vec::new();
        self.skip_space();
        if self.bytes.get(self.at) == Some(&b']') {
            self.at += 1;
            return Ok(Value::Array(items));
        }
        loop {
            items.push(self.value()?);
            self.skip_space();
            match self.bytes.get(self.at) {
                Some(b',') => self.at += 1,
                Some(b']') => {
                    self.at += 1;
                    return Ok(Value::Array(items));
                }
                _ => return Err(self.error("expected `,` or `]`")),
            }
        }
    }

    /// A string token, decoded by `serde_json` (escapes included).
    fn string(&mut self) -> Result<String, String> {
        let start = self.at;
        if self.bytes.get(self.at) != Some(&b'"') {
            return Err(self.error("expected a string"));
        }
        self.at += 1;
        loop {
            match self.bytes.get(self.at) {
                Some(b'\\') => self.at += 2,
                Some(b'"') => break,
                Some(_) => self.at += 1,
                None => return Err(self.error("unterminated string")),
            }
        }
        self.at += 1;
        serde_json::from_str(&self.text[start..self.at]).map_err(|e| self.error(&e.to_string()))
    }

    /// A number token: an integer when it has no fraction nor exponent (and fits), else the
    /// correctly rounded `f64`.
    fn number(&mut self) -> Result<Value, String> {
        let start = self.at;
        while self
            .bytes
            .get(self.at)
            .is_some_and(|b| b.is_ascii_digit() || b"+-.eE".contains(b))
        {
            self.at += 1;
        }
        let token = &self.text[start..self.at];
        if !token.contains(['.', 'e', 'E']) {
            if let Ok(u) = token.parse::<u64>() {
                return Ok(Value::Number(u.into()));
            }
            if let Ok(i) = token.parse::<i64>() {
                return Ok(Value::Number(i.into()));
            }
        }
        let x: f64 = token
            .parse()
            .map_err(|_| self.error(&format!("bad number `{token}`")))?;
        Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| self.error("non-finite number"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_serde_json_writes_with_every_float_bit_for_bit() {
        // Floats whose 17-digit mantissa or small exponent the best-effort reader may round
        // one ulp away; the standard library's parse is correctly rounded.
        let floats: [f64; 7] = [
            1e-10 / 3.0,
            2f64.sqrt() * 1e-7,
            1e-30 / 7.0,
            0.1 + 0.2,
            -std::f64::consts::PI,
            1e300,
            5e-324,
        ];
        let value = serde_json::json!({
            "floats": floats,
            "int": 944u64,
            "neg": -3i64,
            "text": "a \"quoted\" \\ ± string",
            "nested": [{"a": null, "b": true, "c": false}, []],
            "empty": {},
        });
        for text in [
            serde_json::to_string(&value).unwrap(),
            serde_json::to_string_pretty(&value).unwrap(),
        ] {
            let back = parse(&text).unwrap();
            assert_eq!(back, value);
            let got: Vec<u64> = back["floats"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap().to_bits())
                .collect();
            let want: Vec<u64> = floats.iter().map(|x| x.to_bits()).collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn malformed_text_is_an_error_naming_its_offset() {
        for bad in ["{", "[1,]", "{\"a\" 1}", "[1] x", "\"open", "nul"] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains("at byte"), "{bad}: {e}");
        }
    }
}
