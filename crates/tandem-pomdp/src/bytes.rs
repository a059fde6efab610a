//! Byte counts in messages.

/// A byte count for people, in powers of 1000 as `--max-memory` reads them: `512 B`,
/// `1.5 MB`, `16.0 TB`, or `more than 18.4 EB` when it saturated. Every message of the
/// workspace that names a size writes it with this.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bytes(pub u64);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const UNITS: [&str; 7] = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
        if self.0 == u64::MAX {
            return f.write_str("more than 18.4 EB");
        }
        let mut v = self.0 as f64;
        let mut u = 0;
        while v >= 1000.0 && u + 1 < UNITS.len() {
            v /= 1000.0;
            u += 1;
        }
        if u == 0 {
            write!(f, "{} B", self.0)
        } else {
            write!(f, "{v:.1} {}", UNITS[u])
        }
    }
}

/// Reads a size as the command line's `--max-memory` and Python's `max_memory` take it:
/// bytes with an optional unit (`500M`, `8G`, `2GiB`; K, M, G and T are powers of 1000,
/// KiB, MiB and GiB of 1024). The error is a sentence naming the text.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a size (try 500M or 8G)"))?;
    let scale: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" => 1e3,
        "kib" => 1024.0,
        "m" | "mb" => 1e6,
        "mib" => 1024.0 * 1024.0,
        "g" | "gb" => 1e9,
        "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" => 1e12,
        _ => return Err(format!("`{s}` has an unknown unit (use K, M, G or T)")),
    };
    let bytes = value * scale;
    if !bytes.is_finite() || bytes < 1.0 {
        return Err(format!("`{s}` is not a positive size"));
    }
    // 2^64 itself rounds to the first f64 that `as u64` would silently saturate.
    if bytes >= u64::MAX as f64 {
        return Err(format!(
            "`{s}` is too large: a size must be below 16 EiB (2^64 bytes)"
        ));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::{Bytes, parse_bytes};

    #[test]
    fn bytes_read_in_powers_of_1000_with_one_decimal() {
        assert_eq!(Bytes(512).to_string(), "512 B");
        assert_eq!(Bytes(1_500_000).to_string(), "1.5 MB");
        assert_eq!(Bytes(20_320_000).to_string(), "20.3 MB");
        assert_eq!(Bytes(u64::MAX).to_string(), "more than 18.4 EB");
    }

    #[test]
    fn sizes_read_with_their_units() {
        assert_eq!(parse_bytes("8G"), Ok(8_000_000_000));
        assert_eq!(parse_bytes("2GiB"), Ok(2 << 30));
        assert_eq!(parse_bytes(" 1.5m "), Ok(1_500_000));
        assert_eq!(parse_bytes("512"), Ok(512));
        assert!(
            parse_bytes("0")
                .unwrap_err()
                .contains("not a positive size")
        );
        assert!(parse_bytes("5X").unwrap_err().contains("unknown unit"));
        assert!(parse_bytes("20000000T").unwrap_err().contains("too large"));
        assert!(parse_bytes("lots").unwrap_err().contains("not a size"));
    }
}
