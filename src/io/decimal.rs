//! A decimal-to-double parser for the numbers event files hold: an optional
//! sign, at most 19 significant digits with an optional decimal point, an
//! optional exponent (`1.7082627760934968e-13`, `868.1918463931057`, `-3`).
//! Those are nearly all the numbers of HepMC and LHE files, and this path is
//! about twice as fast as a general parser. Anything else (more digits,
//! `inf`, `nan`, hex, subnormal or overflowing results, the rare cases where
//! the fast method cannot decide the rounding) goes to `fast_float2`, so the
//! result is always the correctly rounded double, as `str::parse` gives.
//!
//! The conversion of w x 10^q (w < 2^64) is exact where w < 2^53 and
//! |q| <= 22 (both are exact doubles, one IEEE operation rounds once), and
//! otherwise the method of Eisel and Lemire (D. Lemire, "Number parsing at a
//! gigabyte per second", Software: Practice and Experience 51 (2021)): w
//! times a 128-bit truncation of 10^q ([`super::pow10_table`]), with the
//! checks that the truncation cannot change the rounding.

use super::pow10_table::{POW10, POW10_MAX, POW10_MIN};

/// Exact powers of ten as doubles (10^0 .. 10^22).
const EXACT: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parse the number at the start of `s`: its value and the bytes it takes,
/// or `None` when `s` does not start with a number. Like
/// `fast_float2::parse_partial` (which it falls back to), the number ends at
/// the first byte that cannot continue it.
#[inline]
pub fn parse_partial(s: &[u8]) -> Option<(f64, usize)> {
    match fast_path(s) {
        Some(r) => Some(r),
        None => fast_float2::parse_partial::<f64, _>(s).ok(),
    }
}

/// Parse all of `tok` as one number (`None` if anything is left over), as
/// `fast_float2::parse` does.
#[inline]
pub fn parse(tok: &[u8]) -> Option<f64> {
    match fast_path(tok) {
        Some((v, n)) if n == tok.len() => Some(v),
        _ => fast_float2::parse::<f64, _>(tok).ok(),
    }
}

#[inline(always)]
fn fast_path(s: &[u8]) -> Option<(f64, usize)> {
    // the sign without a branch: signs of momenta are random, a mispredicted
    // branch here cost 13% of the time of a HepMC2 number
    let b0 = *s.first()?;
    let neg = b0 == b'-';
    let mut i = (neg | (b0 == b'+')) as usize;
    let mut w: u64 = 0;
    // integer parts are short (1-4 digits): byte by byte, unless long
    let mut int_digits = 0usize;
    while let Some(&b) = s.get(i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        w = w.wrapping_mul(10).wrapping_add(d as u64);
        i += 1;
        int_digits += 1;
        if int_digits == 4 {
            int_digits += take_digits(s, &mut i, &mut w);
            break;
        }
    }
    let mut frac_digits = 0usize;
    if s.get(i) == Some(&b'.') {
        i += 1;
        frac_digits = take_digits(s, &mut i, &mut w);
    }
    // (leading zeros count: a rare long `0.000...` goes to the general parser)
    let digits = int_digits + frac_digits;
    if digits == 0 || digits > 19 {
        return None; // not a number here (or inf/nan), or too many digits for w
    }
    let mut q = -(frac_digits as i64);
    if let Some(b'e' | b'E') = s.get(i) {
        let mut j = i + 1;
        let eneg = match s.get(j) {
            Some(b'-') => {
                j += 1;
                true
            }
            Some(b'+') => {
                j += 1;
                false
            }
            _ => false,
        };
        let estart = j;
        let mut e: i64 = 0;
        while let Some(&b) = s.get(j) {
            let d = b.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            if j - estart >= 6 {
                return None; // absurd exponents: the general parser decides
            }
            e = e * 10 + d as i64;
            j += 1;
        }
        if j > estart {
            q += if eneg { -e } else { e };
            i = j;
        }
        // `1e` or `1e+`: the number is `1`, the exponent marker not part of it
    }
    let v = if w == 0 {
        0.0
    } else if w <= (1u64 << 53) && (-22..=22).contains(&q) {
        let x = w as f64;
        if q < 0 {
            x / EXACT[(-q) as usize]
        } else {
            x * EXACT[q as usize]
        }
    } else {
        eisel_lemire(w, q)?
    };
    Some((f64::from_bits(v.to_bits() | ((neg as u64) << 63)), i))
}

/// 10^k for k = 0..8.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// The high bit of every byte of `v` (little-endian) that is not an ASCII
/// digit, and possibly of bytes after one; never of a digit before the first.
#[inline(always)]
fn non_digits(v: u64) -> u64 {
    let a = v.wrapping_add(0x4646_4646_4646_4646);
    let b = v.wrapping_sub(0x3030_3030_3030_3030);
    (a | b) & 0x8080_8080_8080_8080
}

/// True when the eight bytes of `v` (little-endian) are all ASCII digits.
#[cfg(test)]
fn eight_digits(v: u64) -> bool {
    non_digits(v) == 0
}

/// Take the digits at `s[*i..]` into `w` (w = 10 w + d each, wrapping: the
/// caller refuses more than 19), eight at a time; returns how many.
#[inline(always)]
fn take_digits(s: &[u8], i: &mut usize, w: &mut u64) -> usize {
    let start = *i;
    while let Some(chunk) = s.get(*i..*i + 8) {
        let v = u64::from_le_bytes(chunk.try_into().unwrap());
        let m = non_digits(v);
        if m == 0 {
            *w = w.wrapping_mul(100_000_000).wrapping_add(parse_eight(v));
            *i += 8;
            // `%.16e` fractions end exactly here: look at one byte before reading eight
            if s.get(*i).is_none_or(|b| !b.is_ascii_digit()) {
                return *i - start;
            }
            continue;
        }
        let k = (m.trailing_zeros() / 8) as usize;
        if k > 0 {
            // the k digits to the top bytes, '0's below: same value
            let v = (v << (8 * (8 - k))) | (0x3030_3030_3030_3030u64 >> (8 * k));
            *w = w.wrapping_mul(POW10_U64[k]).wrapping_add(parse_eight(v));
            *i += k;
        }
        return *i - start;
    }
    while let Some(&b) = s.get(*i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *w = w.wrapping_mul(10).wrapping_add(d as u64);
        *i += 1;
    }
    *i - start
}

/// The value of eight ASCII digits (first digit in the lowest byte).
#[inline(always)]
fn parse_eight(v: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let mut v = v - 0x3030_3030_3030_3030;
    v = v * 10 + (v >> 8); // pairs of digits
    let hi = (v & MASK).wrapping_mul(MUL1);
    let lo = ((v >> 16) & MASK).wrapping_mul(MUL2);
    (hi.wrapping_add(lo)) >> 32
}

/// w x 10^q correctly rounded, or `None` when the 128-bit product cannot
/// decide it (or the result is subnormal, infinite or out of the table).
#[inline]
fn eisel_lemire(w: u64, q: i64) -> Option<f64> {
    if q < POW10_MIN as i64 || q > POW10_MAX as i64 {
        return None;
    }
    let (hi, lo) = POW10[(q - POW10_MIN as i64) as usize];
    let clz = w.leading_zeros();
    let m = w << clz;
    // floor(q log2(10)) + 64 + 1023 - clz: the biased exponent before normalising
    let mut exp2 = (((217706 * q) >> 16) + 64 + 1023) as u64;
    exp2 = exp2.wrapping_sub(clz as u64);
    let prod = (m as u128) * (hi as u128);
    let (mut x_hi, mut x_lo) = ((prod >> 64) as u64, prod as u64);
    if x_hi & 0x1FF == 0x1FF && x_lo.wrapping_add(m) < m {
        // the truncated low half of 10^q may carry into the bits that round
        let prod2 = (m as u128) * (lo as u128);
        let (y_hi, y_lo) = ((prod2 >> 64) as u64, prod2 as u64);
        let mut merged_hi = x_hi;
        let merged_lo = x_lo.wrapping_add(y_hi);
        if merged_lo < x_lo {
            merged_hi += 1;
        }
        if merged_hi & 0x1FF == 0x1FF && merged_lo.wrapping_add(1) == 0 && y_lo.wrapping_add(m) < m
        {
            return None;
        }
        x_hi = merged_hi;
        x_lo = merged_lo;
    }
    let msb = x_hi >> 63;
    let mut mantissa = x_hi >> (msb + 9);
    exp2 = exp2.wrapping_sub(1 ^ msb);
    if x_lo == 0 && x_hi & 0x1FF == 0 && mantissa & 3 == 1 {
        return None; // exactly half-way as far as 128 bits tell
    }
    mantissa += mantissa & 1;
    mantissa >>= 1;
    if mantissa >> 53 > 0 {
        mantissa >>= 1;
        exp2 = exp2.wrapping_add(1);
    }
    if exp2.wrapping_sub(1) >= 0x7FF - 1 {
        return None; // subnormal, zero or infinite: the general parser
    }
    Some(f64::from_bits(
        (exp2 << 52) | (mantissa & ((1u64 << 52) - 1)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `s` alone, and followed by more fields (so that whole 8-byte words are read).
    fn check(s: &str) {
        let want: f64 = s.parse().unwrap();
        let (got, n) = parse_partial(s.as_bytes()).unwrap();
        assert_eq!(n, s.len(), "{s}: length");
        assert_eq!(got.to_bits(), want.to_bits(), "{s}: {got:e} != {want:e}");
        let line = format!("{s} 21 0.5 1e3 -7");
        let (got, n) = parse_partial(line.as_bytes()).unwrap();
        assert_eq!(n, s.len(), "{line}: length");
        assert_eq!(got.to_bits(), want.to_bits(), "{line}: {got:e} != {want:e}");
        assert_eq!(parse(s.as_bytes()).map(f64::to_bits), Some(want.to_bits()));
    }

    #[test]
    fn typical_numbers() {
        for s in [
            "0",
            "-0",
            "0.0",
            "1",
            "-3",
            "868.1918463931057",
            "1.7082627760934968e-13",
            "2002.3800871093847",
            "0.08928081861436632",
            "9007199254740993",
            "9007199254740992.5",
            "1e22",
            "1e23",
            "4.9406564584124654e-324",
            "2.2250738585072014e-308",
            "1.7976931348623157e308",
            "1.7976931348623159e308",
            "123456789012345678",
            "1234567890123456789",
            "0.1",
            ".5",
            "5.",
            "+7.25E+02",
            "1e-400",
            "1e400",
        ] {
            check(s);
        }
    }

    #[test]
    fn eight_digits_at_once() {
        for k in 0..100_000u64 {
            let n = (k * 7_919_993) % 100_000_000;
            let text = format!("{n:08}");
            let v = u64::from_le_bytes(text.as_bytes().try_into().unwrap());
            assert!(eight_digits(v), "{text}");
            assert_eq!(parse_eight(v), n, "{text}");
        }
        for bad in [
            *b"1234567.",
            *b"/1234567",
            *b"12:45678",
            *b"1234 678",
            *b"\x001234567",
        ] {
            let v = u64::from_le_bytes(bad[..8].try_into().unwrap());
            assert!(!eight_digits(v), "{bad:?}");
        }
    }

    #[test]
    fn where_the_number_ends() {
        assert_eq!(parse_partial(b"1.5 2"), Some((1.5, 3)));
        assert_eq!(parse_partial(b"1e"), Some((1.0, 1)));
        assert_eq!(parse_partial(b"1e+x"), Some((1.0, 1)));
        assert_eq!(parse_partial(b"-"), None);
        assert_eq!(parse_partial(b"."), None);
        assert_eq!(parse_partial(b"x"), None);
        let (v, n) = parse_partial(b"nan ").unwrap();
        assert!(v.is_nan() && n == 3);
    }

    /// Random doubles in their shortest form and as %.16e, random digit
    /// strings with random exponents: every one as `str::parse` reads it.
    #[test]
    fn agrees_with_the_standard_library() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200_000 {
            let x = f64::from_bits(rng.random::<u64>());
            if !x.is_finite() {
                continue;
            }
            check(&format!("{x:?}"));
            check(&format!("{x:.16e}"));
            let y: f64 = rng.random_range(-5000.0..5000.0);
            check(&format!("{y}"));
            check(&format!("{y:.16e}"));
            let digits = rng.random_range(1..=19);
            let mut s = String::new();
            for _ in 0..digits {
                s.push(char::from(b'0' + rng.random_range(0..10u8)));
            }
            let point = rng.random_range(0..=digits);
            s.insert(point, '.');
            if s == "." {
                continue;
            }
            check(&format!("{s}e{}", rng.random_range(-330..310)));
        }
    }
}
