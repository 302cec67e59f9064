//! Fast formatting of f64 in the layout of Rust's `Display` (`format!("{v}")`): the shortest
//! digits that round-trip, in plain positional notation (no exponent), `-0` for negative zero,
//! `NaN`, `inf`, `-inf`.
//!
//! The digits come from `zmij` (Schubfach), several times faster than the standard library's
//! formatting; zmij switches to `1e+16` / `1e-7` notation, so its output is re-laid out here.
//! The digits are the standard library's except where the value lies exactly halfway between
//! the two shortest candidates (about 1 in 4000 random bit patterns, all needing 17 digits):
//! zmij rounds half to even, `{}` may take the other one. Both read back to the same bits, so
//! a run file still reads back exactly, and the same seed still gives the same bytes; a file
//! written before this change may differ from a new one in such a last digit.

/// Append `v` to `out` as `format!("{v}")` would (up to the tie rule in the module docs).
///
/// Bytes straight into the caller's buffer: no `str` (and so no UTF-8 check) on the way.
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    let len = s.len();
    // zmij writes an exponent as `e±d` to `e±ddd` at the end; everything else
    // (|v| in about [1e-5, 1e16)) is positional already, as `{}` writes it but for the `.0`
    // that zmij puts after an integer. That is nearly every value of a run.
    let e_at = |k: usize| len >= k && s[len - k] == b'e';
    let exponent = e_at(3) || e_at(4) || e_at(5);
    if !exponent {
        let keep = if s.ends_with(b".0") { len - 2 } else { len };
        out.extend_from_slice(&s[..keep]);
        return;
    }
    push_exponent_form(out, s);
}

/// Re-lay out zmij's `[-]d[.ddd]e±x` in positional notation.
#[cold]
fn push_exponent_form(out: &mut Vec<u8>, s: &[u8]) {
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let (mant, exp) = match s.iter().position(|&c| c == b'e') {
        Some(i) => (&s[..i], parse_exp(&s[i + 1..])),
        None => (s, 0),
    };
    // Digits of the mantissa without the point; value = digits × 10^e.
    let mut digits = [0u8; 24];
    let mut len = 0;
    let mut e = exp;
    let mut after_point = false;
    for &c in mant {
        if c == b'.' {
            after_point = true;
            continue;
        }
        if len == 0 && c == b'0' {
            if after_point {
                e -= 1;
            }
            continue;
        }
        digits[len] = c;
        len += 1;
        if after_point {
            e -= 1;
        }
    }
    while len > 0 && digits[len - 1] == b'0' {
        len -= 1;
        e += 1;
    }
    if neg {
        out.push(b'-');
    }
    if len == 0 {
        out.push(b'0');
        return;
    }
    let d = &digits[..len];
    if e >= 0 {
        out.extend_from_slice(d);
        push_zeros(out, e as usize);
    } else {
        let point = len as i32 + e;
        if point > 0 {
            out.extend_from_slice(&d[..point as usize]);
            out.push(b'.');
            out.extend_from_slice(&d[point as usize..]);
        } else {
            out.extend_from_slice(b"0.");
            push_zeros(out, (-point) as usize);
            out.extend_from_slice(d);
        }
    }
}

/// Append `v` in decimal, as `{}` writes a `u32`.
pub fn push_u32(out: &mut Vec<u8>, v: u32) {
    let mut buf = [0u8; 10];
    let mut i = buf.len();
    let mut v = v;
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

fn push_zeros(out: &mut Vec<u8>, n: usize) {
    out.resize(out.len() + n, b'0');
}

/// `+16`, `-7`, `308` → the exponent.
fn parse_exp(s: &[u8]) -> i32 {
    let (sign, digits) = match s.split_first() {
        Some((b'-', r)) => (-1, r),
        Some((b'+', r)) => (1, r),
        _ => (1, s),
    };
    sign * digits
        .iter()
        .fold(0i32, |acc, &c| acc * 10 + i32::from(c - b'0'))
}

#[cfg(test)]
mod tests {
    use super::{push_f64, push_u32};

    /// The layout and digits of `{}`, except that at an exact tie either shortest candidate
    /// may be chosen; always an exact round trip.
    fn same(v: f64) {
        let mut b = Vec::new();
        push_f64(&mut b, v);
        let s = String::from_utf8(b).expect("ASCII");
        let std = format!("{v}");
        if v.is_nan() {
            assert_eq!(s, "NaN");
            return;
        }
        assert_eq!(
            s.parse::<f64>().map(f64::to_bits),
            Ok(v.to_bits()),
            "{s} does not read back to {std}"
        );
        if s != std {
            // Same length, same digits but the last: the other shortest candidate.
            let (a, b) = (s.as_bytes(), std.as_bytes());
            let n = a.len();
            assert!(
                n == b.len() && a[..n - 1] == b[..n - 1],
                "bits {:#018x}: {s} vs {std}",
                v.to_bits()
            );
        }
    }

    #[test]
    fn special_and_edge_values_match_display() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            0.1,
            1e-7,
            1e-6,
            1e-5,
            -1e-5,
            9.999999999999999e-6,
            f64::from_bits(1e-5f64.to_bits() + 1),
            0.00012345,
            100.0,
            -2.5e3,
            9999999999999998.0,
            1.5e-5,
            123456.0,
            1e15,
            1e16,
            1.2345e21,
            1e22,
            123456789012345680.0,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.3 - 0.1,
            2.0f64.sqrt(),
        ] {
            same(v);
        }
    }

    #[test]
    fn u32_matches_display() {
        for v in [0, 1, 9, 10, 99, 100, 4_294_967_295, 1_000_000_007] {
            let mut b = Vec::new();
            push_u32(&mut b, v);
            assert_eq!(b, v.to_string().into_bytes());
        }
    }

    #[test]
    fn random_bit_patterns_and_run_like_values_match_display() {
        // xorshift64*: every exponent and mantissa, and values like a run's (k·10⁻ʲ, noise).
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            x.wrapping_mul(0x2545_f491_4f6c_dd1d)
        };
        for _ in 0..200_000 {
            same(f64::from_bits(next()));
            let r = next();
            same((r % 100_000) as f64 * 10f64.powi(-(((r >> 40) % 12) as i32)));
            same((next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0);
        }
    }
}
