//! Decimal numbers as RS274 writes them: optional sign, digits, optional
//! point, digits; no exponent. Parsed by hand because this is the hottest loop
//! of the interpreter; the result is the correctly rounded `f64`, like `strtod`.

use super::Cur;

/// Powers of ten exactly representable in an `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parses a decimal number at the start of `b`: returns the value and the
/// byte count, or `None` when there is no digit.
pub fn parse_decimal(b: &[u8]) -> Option<(f64, usize)> {
    let mut i = 0;
    let neg = match b.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut mant: u64 = 0;
    let mut digits = 0u32; // significant digits accumulated into `mant`
    let mut frac = 0u32; // digits after the point
    let mut any = false;
    let mut overflow = false;
    while let Some(&c) = b.get(i) {
        if c.is_ascii_digit() {
            any = true;
            if digits < 19 {
                mant = mant * 10 + u64::from(c - b'0');
                if mant != 0 {
                    digits += 1;
                }
            } else {
                overflow = true;
            }
            i += 1;
        } else {
            break;
        }
    }
    if b.get(i) == Some(&b'.') {
        i += 1;
        while let Some(&c) = b.get(i) {
            if c.is_ascii_digit() {
                any = true;
                if digits < 19 {
                    mant = mant * 10 + u64::from(c - b'0');
                    if mant != 0 {
                        digits += 1;
                    }
                    frac += 1;
                } else if !overflow && c != b'0' {
                    overflow = true;
                }
                i += 1;
            } else {
                break;
            }
        }
    }
    if !any {
        return None;
    }
    let v = if !overflow && mant < (1u64 << 53) && (frac as usize) < POW10.len() {
        // Both operands exact, so the IEEE division is correctly rounded.
        mant as f64 / POW10[frac as usize]
    } else {
        // Rare: long digit strings. Let the standard library round them.
        let s = std::str::from_utf8(&b[..i]).ok()?;
        s.trim_start_matches('+').parse::<f64>().ok()?.abs()
    };
    Some((if neg { -v } else { v }, i))
}

/// A plain number at the cursor when it is not followed by anything that
/// would make it part of a larger value; `None` leaves the cursor alone.
#[inline]
pub(crate) fn fast_number(cur: &mut Cur) -> Option<f64> {
    let (v, n) = parse_decimal(&cur.b[cur.i..])?;
    cur.i += n;
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std() {
        for s in [
            "0",
            "1",
            "-1.5",
            "+.5",
            "5.",
            "123.456789",
            "0.1",
            "-0.0001",
            "12345678901234567890.5",
            "3.14159265358979323846",
        ] {
            let (v, n) = parse_decimal(s.as_bytes()).unwrap();
            assert_eq!(n, s.len(), "{s}");
            assert_eq!(v, s.trim_start_matches('+').parse::<f64>().unwrap(), "{s}");
        }
        assert_eq!(parse_decimal(b"-x"), None);
        assert_eq!(parse_decimal(b"."), None);
        assert_eq!(parse_decimal(b"1.5x"), Some((1.5, 3)));
    }

    proptest::proptest! {
        #[test]
        fn any_decimal_rounds_like_std(int in 0u64..10_000_000, frac in "[0-9]{0,12}", neg: bool) {
            let s = format!("{}{int}.{frac}", if neg { "-" } else { "" });
            let (v, n) = parse_decimal(s.as_bytes()).unwrap();
            proptest::prop_assert_eq!(n, s.len());
            proptest::prop_assert_eq!(v, s.parse::<f64>().unwrap());
        }
    }
}
