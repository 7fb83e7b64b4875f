//! The LM-63 reader: bytes in, [`IesFile`] or [`IesError`] out.
//!
//! Consumes the raw bytes of a file (any encoding: non-UTF-8 bytes only matter inside keyword
//! text, which is decoded lossily) and an origin string for error messages. Produces a checked
//! [`IesFile`]. The header before `TILT=` is line-based; everything after it is a stream of
//! numbers separated by whitespace, commas or line breaks, and values may wrap lines anywhere.
//!
//! Robustness rules, so that no input can panic or exhaust memory:
//! - every count is capped (≤ [`MAX_ANGLES`] per axis, ≤ [`MAX_VALUES`] candela values) and
//!   checked against the numbers actually present *before* anything is allocated for it;
//! - numbers must be finite (Rust's parser accepts `inf`/`NaN`, we do not); candela and tilt
//!   factors must be ≥ 0; angles strictly increasing within their range;
//! - numbers after the candela table are an error (the counts in the header would be wrong).

use super::ies::*;

/// Most angles accepted on each axis (and tilt pairs). Real files have at most a few hundred.
pub const MAX_ANGLES: usize = 10_000;
/// Most candela values (vertical × horizontal) accepted.
pub const MAX_VALUES: usize = 100_000_000;
/// Largest candela value accepted after all multipliers (searchlights reach ~1e9 cd); keeps
/// every value, sum and f32 conversion finite.
pub const MAX_CANDELA: f64 = 1e12;

impl IesFile {
    /// Parses the bytes of an LM-63 file. `origin` (a path or any label) is put in every error.
    pub fn parse(bytes: &[u8], origin: &str) -> Result<IesFile, IesError> {
        let text = String::from_utf8_lossy(bytes);
        Parser {
            origin,
            text: &text,
        }
        .parse()
    }
}

struct Parser<'a> {
    origin: &'a str,
    text: &'a str,
}

/// Iterator over numbers after the `TILT=` line, tracking 1-based line numbers.
#[derive(Clone)]
struct Tokens<'a> {
    rest: &'a str,
    line: usize,
}

fn is_separator(c: char) -> bool {
    // 0x1A is the DOS end-of-file mark some old tools append.
    c.is_whitespace() || c == ',' || c == '\u{1a}'
}

impl<'a> Iterator for Tokens<'a> {
    type Item = (usize, &'a str);
    fn next(&mut self) -> Option<(usize, &'a str)> {
        let mut chars = self.rest.char_indices().peekable();
        // Skip separators, counting \n, \r\n and lone \r as one line break each.
        let start = loop {
            match chars.next() {
                None => {
                    self.rest = "";
                    return None;
                }
                Some((_, '\n')) => self.line += 1,
                Some((_, '\r')) => {
                    if chars.peek().map(|&(_, c)| c) != Some('\n') {
                        self.line += 1;
                    }
                }
                Some((_, c)) if is_separator(c) => {}
                Some((i, _)) => break i,
            }
        };
        let tail = &self.rest[start..];
        let len = tail.find(is_separator).unwrap_or(tail.len());
        self.rest = &tail[len..];
        Some((self.line, &tail[..len]))
    }
}

/// Splits off the first line (without its terminator); returns (line, rest).
fn split_line(s: &str) -> (&str, &str) {
    match s.find(['\n', '\r']) {
        None => (s, ""),
        Some(i) => {
            let skip = if s[i..].starts_with("\r\n") { 2 } else { 1 };
            (&s[..i], &s[i + skip..])
        }
    }
}

impl<'a> Parser<'a> {
    fn err(&self, line: Option<usize>, kind: IesErrorKind) -> IesError {
        IesError {
            origin: self.origin.to_string(),
            line,
            kind,
        }
    }

    fn invalid(&self, line: usize, what: &str, reason: String) -> IesError {
        let what = what.to_string();
        self.err(Some(line), IesErrorKind::Invalid { what, reason })
    }

    fn parse(&self) -> Result<IesFile, IesError> {
        let text = self.text.strip_prefix('\u{feff}').unwrap_or(self.text);
        let (format, keywords, tilt_value, tilt_line, rest) = self.header(text)?;
        // The number stream starts on the line after TILT=.
        let mut toks = Tokens {
            rest,
            line: tilt_line + 1,
        };

        let tilt = match tilt_value.to_ascii_uppercase().as_str() {
            "NONE" => Tilt::None,
            "INCLUDE" => Tilt::Include(self.tilt_table(&mut toks)?),
            "" => {
                let reason = "expected NONE, INCLUDE or a file name".to_string();
                return Err(self.invalid(tilt_line, "TILT=", reason));
            }
            _ => {
                let kind = IesErrorKind::ExternalTilt(tilt_value.to_string());
                return Err(self.err(Some(tilt_line), kind));
            }
        };

        let (_, lamps) = self.integer(&mut toks, "number of lamps", 1, 1_000_000)?;
        let (l, lumens) = self.number(&mut toks, "lumens per lamp")?;
        let lumens_per_lamp = if lumens == -1.0 {
            None
        } else if lumens > 0.0 {
            Some(lumens)
        } else {
            let reason = format!("must be > 0, or −1 for absolute photometry, got {lumens}");
            return Err(self.invalid(l, "lumens per lamp", reason));
        };
        let candela_multiplier = self.positive(&mut toks, "candela multiplier")?;
        let (lv, n_v) = self.integer(&mut toks, "number of vertical angles", 0, u64::MAX)?;
        let (lh, n_h) = self.integer(&mut toks, "number of horizontal angles", 0, u64::MAX)?;
        for (line, n, what) in [(lv, n_v, "vertical"), (lh, n_h, "horizontal")] {
            if n > MAX_ANGLES as u64 {
                let what = format!("number of {what} angles");
                let kind = IesErrorKind::TooLarge {
                    what,
                    count: n as f64,
                    limit: MAX_ANGLES as u64,
                };
                return Err(self.err(Some(line), kind));
            }
        }
        let (n_v, n_h) = (n_v as usize, n_h as usize);
        if n_v < 2 {
            let reason = format!("must be at least 2 to span a range, got {n_v}");
            return Err(self.invalid(lv, "number of vertical angles", reason));
        }
        if n_h < 1 {
            return Err(self.invalid(lh, "number of horizontal angles", "must be ≥ 1".into()));
        }
        if n_v * n_h > MAX_VALUES {
            let kind = IesErrorKind::TooLarge {
                what: "number of candela values".into(),
                count: (n_v * n_h) as f64,
                limit: MAX_VALUES as u64,
            };
            return Err(self.err(Some(lh), kind));
        }
        let (l, ptype) = self.integer(&mut toks, "photometric type", 1, 3)?;
        let photometric_type = match ptype {
            1 => PhotometricType::C,
            2 => PhotometricType::B,
            _ => PhotometricType::A,
        };
        if photometric_type != PhotometricType::C {
            let name = if ptype == 2 { "B" } else { "A" };
            let msg = format!("photometric type {name} ({ptype}); only type C (1) is read");
            return Err(self.err(Some(l), IesErrorKind::Unsupported(msg)));
        }
        let (_, utype) = self.integer(&mut toks, "units type (1 feet, 2 metres)", 1, 2)?;
        let units = if utype == 1 {
            UnitsType::Feet
        } else {
            UnitsType::Metres
        };
        let width = self.number(&mut toks, "width")?.1;
        let length = self.number(&mut toks, "length")?.1;
        let height = self.number(&mut toks, "height")?.1;
        let ballast_factor = self.positive(&mut toks, "ballast factor")?;
        let second_factor = self
            .number(&mut toks, "future use / ballast-lamp factor")?
            .1;
        let input_watts = self.number(&mut toks, "input watts")?.1;

        // Check the table's size against what is really there before allocating for it.
        let expected = n_v + n_h + n_v * n_h;
        let found = toks.clone().count();
        if found < expected {
            let kind = IesErrorKind::CountMismatch {
                expected,
                found,
                vertical: n_v,
                horizontal: n_h,
            };
            let last_line = toks.clone().last().map(|(l, _)| l).unwrap_or(toks.line);
            return Err(self.err(Some(last_line), kind));
        }
        let data_line = toks.line;
        let vertical_deg = self.angles(&mut toks, n_v, "vertical angles", 180.0)?;
        let horizontal_deg = self.angles(&mut toks, n_h, "horizontal angles", 360.0)?;
        let mut candela = Vec::with_capacity(n_v * n_h);
        for _ in 0..n_v * n_h {
            let (l, v) = self.number(&mut toks, "candela value")?;
            if v < 0.0 {
                let reason = format!("must be ≥ 0, got {v}");
                return Err(self.invalid(l, "candela value", reason));
            }
            candela.push(v);
        }
        if let Some((l, _)) = toks.clone().next() {
            let extra = toks.count();
            return Err(self.err(Some(l), IesErrorKind::TrailingData(extra)));
        }
        let symmetry = HorizontalSymmetry::classify(&horizontal_deg);
        let file = IesFile {
            origin: self.origin.to_string(),
            format,
            keywords,
            tilt,
            lamp_count: lamps as u32,
            lumens_per_lamp,
            candela_multiplier,
            photometric_type,
            units,
            width,
            length,
            height,
            ballast_factor,
            second_factor,
            input_watts,
            vertical_deg,
            horizontal_deg,
            candela,
            symmetry,
        };
        let peak = file.candela.iter().copied().fold(0.0, f64::max) * file.candela_scale();
        if peak.is_nan() || peak > MAX_CANDELA {
            let reason = format!("peak {peak} cd after multipliers exceeds {MAX_CANDELA:e} cd");
            return Err(self.invalid(data_line, "candela values", reason));
        }
        Ok(file)
    }

    /// Version line and keyword lines up to `TILT=`. Returns the format, keywords, the text
    /// after `TILT=`, its line number and the rest of the file after that line.
    fn header(
        &self,
        text: &'a str,
    ) -> Result<(IesFormat, Vec<IesKeyword>, &'a str, usize, &'a str), IesError> {
        let mut rest = text;
        let mut line_no = 0;
        let mut format = None;
        let mut keywords = Vec::new();
        while !rest.is_empty() {
            let (line, next) = split_line(rest);
            rest = next;
            line_no += 1;
            let trimmed = line.trim();
            if line_no == 1 {
                format = self.version(trimmed)?;
                if format.is_some() {
                    continue;
                }
            }
            if let Some(v) = tilt_value(trimmed) {
                let format = format.unwrap_or(IesFormat::Lm63_1986);
                return Ok((format, keywords, v, line_no, rest));
            }
            if trimmed.is_empty() {
                continue;
            }
            let (key, value) = match trimmed.strip_prefix('[').and_then(|s| s.split_once(']')) {
                Some((k, v)) => (k.trim().to_string(), v.trim().to_string()),
                None => (String::new(), trimmed.to_string()),
            };
            keywords.push(IesKeyword {
                key,
                value,
                line: line_no,
            });
        }
        Err(self.err(None, IesErrorKind::MissingTilt))
    }

    /// `None` for a first line that is not a version line (an LM-63-1986 file).
    fn version(&self, line: &str) -> Result<Option<IesFormat>, IesError> {
        let upper: String = line.to_ascii_uppercase().split_whitespace().collect();
        if upper == "IESNA91" {
            return Ok(Some(IesFormat::Lm63_1991));
        }
        if !(upper.starts_with("IESNA:") || upper.starts_with("IES:")) {
            return Ok(None);
        }
        let year = upper.split_once(':').map(|(_, v)| v).unwrap_or("");
        match year {
            "LM-63-1995" => Ok(Some(IesFormat::Lm63_1995)),
            "LM-63-2002" => Ok(Some(IesFormat::Lm63_2002)),
            "LM-63-2019" => Ok(Some(IesFormat::Lm63_2019)),
            _ => Err(self.err(Some(1), IesErrorKind::UnsupportedVersion(line.into()))),
        }
    }

    fn tilt_table(&self, toks: &mut Tokens<'a>) -> Result<TiltTable, IesError> {
        let (_, geometry) = self.integer(toks, "tilt lamp-to-luminaire geometry", 1, 3)?;
        let (l, n) = self.integer(toks, "number of tilt angles", 0, u64::MAX)?;
        if n > MAX_ANGLES as u64 {
            let kind = IesErrorKind::TooLarge {
                what: "number of tilt angles".into(),
                count: n as f64,
                limit: MAX_ANGLES as u64,
            };
            return Err(self.err(Some(l), kind));
        }
        let n = n as usize;
        if toks.clone().take(2 * n).count() < 2 * n {
            let kind = IesErrorKind::UnexpectedEof("the tilt table".into());
            return Err(self.err(Some(toks.line), kind));
        }
        let angles_deg = self.angles(toks, n, "tilt angles", f64::INFINITY)?;
        let mut factors = Vec::with_capacity(n);
        for _ in 0..n {
            let (l, f) = self.number(toks, "tilt multiplying factor")?;
            if f < 0.0 {
                let reason = format!("must be ≥ 0, got {f}");
                return Err(self.invalid(l, "tilt multiplying factor", reason));
            }
            factors.push(f);
        }
        Ok(TiltTable {
            lamp_to_luminaire_geometry: geometry as u8,
            angles_deg,
            factors,
        })
    }

    /// `n` strictly increasing angles; vertical/horizontal ones must lie in [0, `max`].
    fn angles(
        &self,
        toks: &mut Tokens<'a>,
        n: usize,
        what: &str,
        max: f64,
    ) -> Result<Vec<f64>, IesError> {
        let mut out: Vec<f64> = Vec::with_capacity(n);
        for index in 0..n {
            let (l, a) = self.number(toks, what)?;
            if max.is_finite() && !(0.0..=max).contains(&a) {
                let reason = format!("{a}° is outside 0°…{max}°");
                return Err(self.invalid(l, what, reason));
            }
            if let Some(&prev) = out.last()
                && a <= prev
            {
                let what = what.to_string();
                let kind = IesErrorKind::NotMonotonic {
                    what,
                    index,
                    prev,
                    next: a,
                };
                return Err(self.err(Some(l), kind));
            }
            out.push(a);
        }
        Ok(out)
    }

    /// The next number, finite; with its line.
    fn number(&self, toks: &mut Tokens<'a>, what: &str) -> Result<(usize, f64), IesError> {
        let Some((line, tok)) = toks.next() else {
            let kind = IesErrorKind::UnexpectedEof(what.to_string());
            return Err(self.err(Some(toks.line), kind));
        };
        match tok.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((line, v)),
            _ => {
                let kind = IesErrorKind::NotANumber {
                    what: what.to_string(),
                    token: tok.chars().take(40).collect(),
                };
                Err(self.err(Some(line), kind))
            }
        }
    }

    fn positive(&self, toks: &mut Tokens<'a>, what: &str) -> Result<f64, IesError> {
        let (l, v) = self.number(toks, what)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(l, what, format!("must be > 0, got {v}")))
        }
    }

    /// An integral number in [lo, hi] (written as `3` or `3.0`).
    fn integer(
        &self,
        toks: &mut Tokens<'a>,
        what: &str,
        lo: u64,
        hi: u64,
    ) -> Result<(usize, u64), IesError> {
        let (l, v) = self.number(toks, what)?;
        // Compare in f64 before converting so that huge values cannot wrap.
        if v.fract() != 0.0 || v < lo as f64 || v > hi as f64 || v > 1e15 {
            let range = if hi == u64::MAX {
                format!("an integer ≥ {lo}")
            } else {
                format!("an integer in {lo}…{hi}")
            };
            return Err(self.invalid(l, what, format!("must be {range}, got {v}")));
        }
        Ok((l, v as u64))
    }
}

/// `Some(value)` when the line is `TILT=value` (spaces around `=` tolerated).
fn tilt_value(line: &str) -> Option<&str> {
    let rest = line.get(..4)?;
    if !rest.eq_ignore_ascii_case("TILT") {
        return None;
    }
    line[4..].trim_start().strip_prefix('=').map(str::trim)
}
