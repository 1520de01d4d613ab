//! Fast number output for the CSV files, character for character what `f64`'s `Display`
//! writes.
//!
//! `Display` finds the shortest decimal that reads back to the same `f64` (Grisu with a
//! Dragon fallback); formatting was 22 % of a long `sepiida simulate` run. `zmij` (Schubfach,
//! the fastest shortest-round-trip formatter for Rust, already in the tree through
//! serde_json) finds the same shortest digits several times faster, but writes them in its
//! own layout (`100.0`, `1e-7`, `1e+16`). [`push_f64`] rewrites that layout into Display's
//! (`100`, `0.0000001`, `10000000000000000`), so files stay byte-identical to what
//! `format!("{x}")` gave; tests compare the two on
//! random values of every magnitude and on exact ties. The one case where
//! the digits themselves differ, an exact tie between two 17-digit decimals (zmij rounds it
//! to even, Display away from zero), is detected and left to Display.

use std::io::{self, Write};

/// Append `x` to `out` exactly as `write!(out, "{x}")` would.
#[inline]
pub fn push_f64(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        out.extend_from_slice(if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let mut buffer = zmij::Buffer::new();
    let s = buffer.format_finite(x).as_bytes();
    if exact_digits(x) == Some(significant_digits(s) + 1) {
        // The value may lie exactly half-way between two decimals of the printed length:
        // zmij rounds such a tie to even, Display away from zero. Rare (values with few
        // fractional bits); Display decides.
        let _ = write!(out, "{x}");
        return;
    }
    match s.iter().position(|&c| c == b'e') {
        // "123.45" stays; "100.0" loses its ".0", as Display writes integers.
        None => match s.strip_suffix(b".0") {
            Some(int) => out.extend_from_slice(int),
            None => out.extend_from_slice(s),
        },
        Some(e) => expand_exponent(out, &s[..e], &s[e + 1..]),
    }
}

/// Significant digits of zmij's output (sign, point, exponent and leading zeros not
/// counted).
#[inline]
fn significant_digits(s: &[u8]) -> usize {
    let mantissa = s.split(|&c| c == b'e').next().unwrap_or(s);
    let digits = mantissa.iter().filter(|c| c.is_ascii_digit());
    let mut n = 0;
    let mut leading = true;
    for &d in digits {
        if leading && d == b'0' {
            continue;
        }
        leading = false;
        n += 1;
    }
    n
}

/// Significant digits of the exact decimal value of `x`, when it fits 60 bits (`None` when
/// more: then it has more than 18 digits, one more than any shortest output, so no tie).
fn exact_digits(x: f64) -> Option<usize> {
    let bits = x.abs().to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return None;
    }
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i32;
    // x = m·2^e exactly, m odd. m·2^-k = m·5^k / 10^k has as many significant digits as
    // m·5^k; an integer m·2^e as many as itself (trailing zeros included).
    // A tie needs at most 18 exact digits (the shortest output has at most 17), so anything
    // above 2^60 > 10^18 is out; for most values this bit count alone says so.
    let m_bits = 64 - m.leading_zeros() as i32;
    let exact: u64 = if e >= 0 {
        if m_bits + e > 60 {
            return None;
        }
        m << e
    } else {
        let k = -e;
        // log2(5) < 2.33: 5^k needs more than 2.32·k bits.
        if m_bits as f64 + 2.32 * k as f64 > 61.0 {
            return None;
        }
        let p = 5u64.checked_pow(k as u32)?;
        m.checked_mul(p)?
    };
    Some(exact.ilog10() as usize + 1)
}

/// Write the mantissa `d[.ddd]` times 10^`exp` as a plain decimal (Display never uses an
/// exponent).
#[cold]
fn expand_exponent(out: &mut Vec<u8>, mantissa: &[u8], exp: &[u8]) {
    let (negative, mantissa) = match mantissa.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, mantissa),
    };
    let digits: Vec<u8> = mantissa.iter().copied().filter(|&c| c != b'.').collect();
    let exp: i32 = std::str::from_utf8(exp)
        .ok()
        .and_then(|e| e.parse().ok())
        .expect("zmij writes a decimal exponent");
    if negative {
        out.push(b'-');
    }
    // The value is 0.d1d2…dn × 10^(exp + 1): the point goes after `point` digits.
    let point = exp + 1;
    let n = digits.len() as i32;
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-point) as usize));
        out.extend_from_slice(&digits);
    } else if point >= n {
        out.extend_from_slice(&digits);
        out.extend(std::iter::repeat_n(b'0', (point - n) as usize));
    } else {
        out.extend_from_slice(&digits[..point as usize]);
        out.push(b'.');
        out.extend_from_slice(&digits[point as usize..]);
    }
}

/// A CSV file written one row at a time: the header first, then rows of numbers, so that a
/// run of any length needs memory for one row only.
pub struct CsvWriter<W: Write> {
    out: W,
    line: Vec<u8>,
    columns: usize,
}

impl<W: Write> CsvWriter<W> {
    /// Start a file with the header `headers` (already in identifier form, see
    /// [`csv_identifier`](crate::csv_identifier)). Wrap unbuffered writers in a
    /// `BufWriter`: each row is one `write_all`.
    pub fn new(mut out: W, headers: &[String]) -> io::Result<Self> {
        out.write_all(headers.join(",").as_bytes())?;
        out.write_all(b"\n")?;
        Ok(Self {
            out,
            line: Vec::with_capacity(32 * headers.len()),
            columns: headers.len(),
        })
    }

    /// Write one row; it must have one value per header.
    pub fn write_row(&mut self, values: &[f64]) -> io::Result<()> {
        if values.len() != self.columns {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "a row of {} values for {} columns",
                    values.len(),
                    self.columns
                ),
            ));
        }
        self.line.clear();
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            push_f64(&mut self.line, *v);
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }

    /// Flush and hand back the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(x: f64) {
        let mut out = Vec::new();
        push_f64(&mut out, x);
        assert_eq!(
            std::str::from_utf8(&out).unwrap(),
            x.to_string(),
            "bits {:#x}",
            x.to_bits()
        );
    }

    #[test]
    fn same_text_as_display_on_special_and_edge_values() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            100.0,
            0.1,
            0.30000000000000004,
            1e-7,
            1.5e-7,
            1e15,
            1e16,
            1.2345e20,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            123456.789,
            1e-5,
            1e23,
            // Exact ties between two decimals of the shortest length (…290.625 and
            // -…396.25), where zmij and Display round differently.
            f64::from_bits(0x42ee_7717_8229_0d54),
            f64::from_bits(0xc302_0a19_a02f_6f22),
            0.5,
            1.125,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            check(x);
        }
    }

    #[test]
    fn same_text_as_display_on_random_values() {
        // SplitMix64: every bit pattern class (subnormals, huge, tiny), plus values of the
        // magnitudes a run writes.
        let mut s = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        for _ in 0..150_000 {
            check(f64::from_bits(next()));
        }
        for _ in 0..150_000 {
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
            let scale = 10f64.powi((next() % 24) as i32 - 12);
            check((u - 0.5) * scale);
        }
        // Values with few fractional bits, where ties live: m / 2^k for small k.
        for _ in 0..150_000 {
            let m = (next() >> (11 + next() % 40)) as f64;
            check(m / 2f64.powi((next() % 30) as i32));
        }
    }

    #[test]
    fn rows_are_checked_against_the_header() {
        let mut w = CsvWriter::new(Vec::new(), &["time_s".into(), "depth_m".into()]).unwrap();
        w.write_row(&[0.5, 3.0]).unwrap();
        assert_eq!(
            w.write_row(&[1.0]).unwrap_err().kind(),
            io::ErrorKind::InvalidInput
        );
        let out = w.finish().unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "time_s,depth_m\n0.5,3\n");
    }
}
