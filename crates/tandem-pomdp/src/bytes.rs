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

#[cfg(test)]
mod tests {
    use super::Bytes;

    #[test]
    fn bytes_read_in_powers_of_1000_with_one_decimal() {
        assert_eq!(Bytes(512).to_string(), "512 B");
        assert_eq!(Bytes(1_500_000).to_string(), "1.5 MB");
        assert_eq!(Bytes(20_320_000).to_string(), "20.3 MB");
        assert_eq!(Bytes(u64::MAX).to_string(), "more than 18.4 EB");
    }
}
