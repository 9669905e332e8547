//! How many digits a figure prints with: those its spread supports, so
//! that a spread of small times does not print as `[0.0002 – 0.0002 s]`
//! and a headline is not shown to digits its runs do not agree on.

use super::Range;

/// A time in seconds with the digits its spread `r` supports: enough that
/// the spread's two ends differ, and at least three significant ones.
pub fn seconds(x: f64, r: Range) -> String {
    if x.is_nan() {
        return "—".into();
    }
    format!("{x:.*}", decimals(x, r))
}

/// Decimals that show `x` to three significant digits, and more where
/// the ends of `r` would otherwise print the same (up to 9).
pub fn decimals(x: f64, r: Range) -> usize {
    let sig = |v: f64| {
        if v == 0.0 || !v.is_finite() {
            0
        } else {
            (2 - v.abs().log10().floor() as i64).max(0) as usize
        }
    };
    let mut d = sig(x).min(9);
    if r.0.is_finite() && r.1.is_finite() && r.0 != r.1 {
        while d < 9 && format!("{:.*}", d, r.0) == format!("{:.*}", d, r.1) {
            d += 1;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ends_of_a_spread_print_apart() {
        assert_eq!(seconds(0.000_213, (0.000_211, 0.000_219)), "0.000213");
        assert_eq!(seconds(0.000_213, (0.000_213_1, 0.000_213_4)), "0.0002130");
        assert_eq!(seconds(1.234_56, (1.2, 1.3)), "1.23");
        assert_eq!(seconds(12.5, (12.0, 13.0)), "12.5");
        assert_eq!(seconds(0.5, (0.5, 0.5)), "0.500");
        assert_eq!(seconds(f64::NAN, (0.1, 0.2)), "—");
        let (lo, hi) = (0.004_000_1, 0.004_000_3);
        let d = decimals(0.004, (lo, hi));
        assert_ne!(format!("{lo:.d$}"), format!("{hi:.d$}"));
    }
}
