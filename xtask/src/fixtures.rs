//! Fixture text: JSON with floats rounded on purpose (so that a last-bit difference of a
//! platform's `exp` cannot make a fixture stale), and a readable line diff for `--check`.

use serde::Serialize;
use serde_json::Value;

/// Significant digits kept in fixtures.
pub const DIGITS: i32 = 9;

/// Rounds a float to [`DIGITS`] significant digits.
pub fn round(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let magnitude = v.abs().log10().floor() as i32;
    let scale = 10f64.powi(DIGITS - 1 - magnitude);
    let r = (v * scale).round() / scale;
    // Print-and-parse gives the shortest representation of the rounded value.
    format!("{r:.*e}", (DIGITS - 1) as usize)
        .parse()
        .unwrap_or(r)
}

fn round_value(v: &mut Value) {
    match v {
        Value::Number(n) if n.is_f64() => {
            if let Some(f) = n.as_f64() {
                *v = serde_json::json!(round(f));
            }
        }
        Value::Array(a) => a.iter_mut().for_each(round_value),
        Value::Object(o) => o.values_mut().for_each(round_value),
        _ => {}
    }
}

/// The fixture text of a value: pretty JSON with rounded floats and a final newline.
pub fn fixture_text<T: Serialize>(value: &T) -> String {
    let mut v = serde_json::to_value(value).expect("figures serialise");
    round_value(&mut v);
    let mut text = serde_json::to_string_pretty(&v).expect("JSON values serialise");
    text.push('\n');
    text
}

/// A line diff of two texts: the first `max` differing lines with their numbers, or `None`
/// when they are equal.
pub fn diff(expected: &str, actual: &str, max: usize) -> Option<String> {
    if expected == actual {
        return None;
    }
    let (e, a): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    let mut out = String::new();
    let mut shown = 0;
    for i in 0..e.len().max(a.len()) {
        let (l, r) = (e.get(i), a.get(i));
        if l != r {
            if shown == max {
                out.push_str("  ...\n");
                break;
            }
            out.push_str(&format!("  line {}:\n", i + 1));
            if let Some(l) = l {
                out.push_str(&format!("    - {l}\n"));
            }
            if let Some(r) = r {
                out.push_str(&format!("    + {r}\n"));
            }
            shown += 1;
        }
    }
    Some(out)
}
