//! [`crate::readable`] as a `Display`, without allocation: the same text, written from a
//! stack buffer, so that builds without `std` print the same messages.

use core::fmt;

/// `x` with at most six significant digits, exactly as `readable(x)` writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Six(pub f64);

/// Room for `{:.5e}` of any `f64` (`-1.23457e-308` is 13 bytes).
struct Buffer {
    bytes: [u8; 32],
    len: usize,
}

impl Buffer {
    fn as_str(&self) -> &str {
        let bytes = self.bytes.get(..self.len).unwrap_or(&[]);
        core::str::from_utf8(bytes).unwrap_or("")
    }
}

impl fmt::Write for Buffer {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len.checked_add(s.len()).ok_or(fmt::Error)?;
        let room = self.bytes.get_mut(self.len..end).ok_or(fmt::Error)?;
        room.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

impl fmt::Display for Six {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 {
            return f.write_str("0");
        }
        if !x.is_finite() {
            return write!(f, "{x}");
        }
        let mut scientific = Buffer {
            bytes: [0; 32],
            len: 0,
        };
        fmt::Write::write_fmt(&mut scientific, format_args!("{x:.5e}"))?;
        let text = scientific.as_str();
        let rounded: f64 = text.parse().unwrap_or(x);
        if (1e-4..1e6).contains(&rounded.abs()) {
            return write!(f, "{rounded}");
        }
        let (mantissa, exponent) = text.split_once('e').unwrap_or((text, "0"));
        let mantissa = if mantissa.contains('.') {
            mantissa.trim_end_matches('0').trim_end_matches('.')
        } else {
            mantissa
        };
        write!(f, "{mantissa}e{exponent}")
    }
}
