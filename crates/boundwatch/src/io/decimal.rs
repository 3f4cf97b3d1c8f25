//! Decimal text for bounds, rounded in the safe direction.
//!
//! A lower bound is written as a decimal d ≤ v and an upper bound as d ≥ v, exactly (as real
//! numbers), with 16 significant digits (17 when the leading digit is 1 or 2 and the
//! magnitude estimate is one decade low). So the text itself is a sound bound, whether it is
//! read back into f64 (rounding to nearest is monotone, so it gives ≤ v, resp. ≥ v) or into
//! decimal arithmetic. The scaling |v| · 10^s = m · 5^s / 2^k is done exactly in 128-bit
//! integers; for magnitudes outside about [1e-7, 4.5e15] the text is the shortest round-trip
//! form of the neighbouring f64 on the safe side (next_down for a lower bound): that decimal
//! lies within half an ulp of the neighbour, so strictly on the safe side of v.
//!
//! The writer is on the monitor's hot path (36 bounds per ACC record): digits are made in
//! registers and stored with fixed-size writes straight into the output.

/// Which way to round.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Down,
    Up,
}

const DIGITS: i32 = 16;

/// 5^0 … 5^22 (all below 2^53).
const POW5: [u64; 23] = {
    let mut t = [1u64; 23];
    let mut i = 1;
    while i < 23 {
        t[i] = t[i - 1] * 5;
        i += 1;
    }
    t
};

const E8: u64 = 100_000_000;
/// Eight ASCII '0'.
const ZEROS: u64 = 0x3030_3030_3030_3030;

/// Fixed-point scale of the digit extraction: 2^57.
const SCALE: u32 = 57;
const FRACTION: u64 = (1 << SCALE) - 1;

/// "00" … "99" as little-endian pairs of ASCII bytes (indices up to 127, so that an index
/// taken from the top 7 bits of a u64 needs no check).
const PAIRS: [u16; 128] = {
    let mut t = [0u16; 128];
    let mut i = 0;
    while i < 100 {
        t[i] = (b'0' + (i / 10) as u8) as u16 | ((b'0' + (i % 10) as u8) as u16) << 8;
        i += 1;
    }
    t
};

/// Four digit pairs from a fixed-point fraction y / 2^57 (first pair from y's integer part
/// times 100), as eight ASCII bytes, most significant first in memory (little-endian).
#[inline]
fn pairs4(y: u64) -> u64 {
    let y1 = (y & FRACTION) * 100;
    let y2 = (y1 & FRACTION) * 100;
    let y3 = (y2 & FRACTION) * 100;
    let pair = |y: u64| PAIRS[(y >> SCALE) as usize] as u64;
    pair(y) | pair(y1) << 16 | pair(y2) << 32 | pair(y3) << 48
}

/// The eight decimal digits of x < 10^8 (zero-padded) as ASCII bytes, most significant first
/// in memory (little-endian). y = x · ⌈2^57 / 10^6⌉ holds x / 10^6 in its top bits and the
/// rest as a fraction, each multiplication by 100 brings the next pair up; the rounding-up
/// of the constant is too small to reach the next integer at any step (checked for every x).
#[inline]
fn digits8(x: u64) -> u64 {
    pairs4(x * ((1 << SCALE) / 1_000_000 + 1))
}

/// x < 10^9 as its leading digit and the eight digits after it (as [`digits8`]).
#[inline]
fn digits9(x: u64) -> (u64, u64) {
    let y = x * ((1 << SCALE) / 100_000_000 + 1);
    (y >> SCALE, pairs4((y & FRACTION) * 100))
}

/// `word` (8 digits) with a '.' inserted after its first `r` < 8 bytes; the byte pushed out
/// at the end is not kept (the caller stores the shifted copy that holds it).
#[inline]
fn insert_point(word: u64, r: u32) -> u64 {
    let below = (1u64 << (8 * r)) - 1;
    let above = (!0u64 << (8 * r)) << 8;
    (word & below) | (b'.' as u64) << (8 * r) | (word << 8) & above
}

#[inline]
fn store(text: &mut [u8; MAX_LEN], at: usize, word: u64) {
    if let Some(dst) = text.get_mut(at..at + 8) {
        dst.copy_from_slice(&word.to_le_bytes());
    }
}

/// The longest text [`write_bound`] writes.
pub const MAX_LEN: usize = 32;

/// Appends v rounded in `direction` to `out`. `v` must be finite.
pub fn push_bound(out: &mut Vec<u8>, v: f64, direction: Direction) {
    push_bounds(out, &[v], direction);
}

/// Appends `values`, each rounded in `direction`, separated by commas. All must be finite.
pub fn push_bounds(out: &mut Vec<u8>, values: &[f64], direction: Direction) {
    let start = out.len();
    out.resize(start + values.len() * (MAX_LEN + 1), 0);
    let mut at = start;
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            out[at] = b',';
            at += 1;
        }
        let Some(slot) = out.get_mut(at..at + MAX_LEN).and_then(|s| <&mut [u8; MAX_LEN]>::try_from(s).ok()) else {
            break;
        };
        at += write_bound(slot, v, direction);
    }
    out.truncate(at);
}

/// Writes v rounded in `direction` to the start of `text`; returns the length written.
#[inline]
pub fn write_bound(text: &mut [u8; MAX_LEN], v: f64, direction: Direction) -> usize {
    Digits::of(v, direction).write(text, v, direction)
}

/// What a value's text is made from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Form {
    #[default]
    Zero,
    /// Magnitude outside the exact range: the shortest form of the safe-side neighbour.
    Neighbour,
    /// The digits D of N = |v| · 10^s, N rounded in the safe direction.
    Plain,
}

/// The digits of a bound: D[0..8] in `w0`, D[8..16] in `w1` (ASCII, little-endian) and D[16]
/// in `last` ('0' when N has 16 digits); value = ±D · 10^(point − len D).
#[derive(Debug, Clone, Copy, Default)]
struct Digits {
    form: Form,
    negative: bool,
    w0: u64,
    w1: u64,
    last: u8,
    /// Digits before the decimal point (≤ 0: that many zeros after "0.").
    point: i32,
    /// One past the last non-zero digit.
    significant: usize,
}

impl Digits {
    #[inline]
    fn of(v: f64, direction: Direction) -> Digits {
        if v == 0.0 {
            return Digits::default();
        }
        let bits = v.to_bits();
        let negative = bits >> 63 == 1;
        let exp_bits = ((bits >> 52) & 0x7ff) as i32;
        let frac = bits & ((1u64 << 52) - 1);
        // |v| = m · 2^q exactly
        let (m, q) = if exp_bits == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp_bits - 1075) };
        // e10 = floor((q + 52) · log10 2) by the integer approximation 78913 / 2^18 (exact
        // for |x| < 1650), so 10^e10 ≤ |v| < 2 · 10^(e10 + 1) for a normal v
        let e10 = ((q + 52) * 78913) >> 18;
        let s = DIGITS - 1 - e10;
        // N = |v| · 10^s = m · 5^s / 2^k
        let k = -q - s;
        if exp_bits == 0 || !(0..=22).contains(&s) || !(0..64).contains(&k) {
            return Digits { form: Form::Neighbour, ..Digits::default() };
        }
        // N ∈ [10^15, 2 · 10^16], rounded down or up (for a negative v, rounding |v| up
        // rounds v down); the product is below 2^106 and 0 ≤ k < 64
        let product = (m as u128) * (POW5[s as usize] as u128);
        let (lo, hi) = (product as u64, (product >> 64) as u64);
        let k = k as u32;
        let floor = (lo >> k) | ((hi << 1) << (63 - k));
        let exact = lo & ((1u64 << k) - 1) == 0;
        let away = !exact && ((direction == Direction::Up) != negative);
        let n = floor + away as u64;
        let ((top, a), b) = (digits9(n / E8), digits8(n % E8));
        let (w0, w1, last, count) = if top > 0 {
            ((0x30 + top) | (a << 8), (a >> 56) | (b << 8), (b >> 56) as u8, 17)
        } else {
            (a, b, b'0', 16)
        };
        let significant = if last != b'0' {
            17
        } else if w1 != ZEROS {
            16 - ((w1 ^ ZEROS).leading_zeros() / 8) as usize
        } else {
            8 - ((w0 ^ ZEROS).leading_zeros() / 8) as usize
        };
        Digits { form: Form::Plain, negative, w0, w1, last, point: count - s, significant }
    }

    /// Lays the text out at the start of `text` over a '0' fill, with stores of fixed size and
    /// nothing read back; returns its length.
    #[inline]
    fn write(&self, text: &mut [u8; MAX_LEN], v: f64, direction: Direction) -> usize {
        text.fill(b'0');
        match self.form {
            Form::Zero => {
                text[1] = b'.';
                return 3;
            }
            Form::Neighbour => {
                let neighbour = match direction {
                    Direction::Down => v.next_down(),
                    Direction::Up => v.next_up(),
                };
                let mut buf = zmij::Buffer::new();
                let shortest = buf.format_finite(if neighbour.is_finite() { neighbour } else { v }).as_bytes();
                let len = shortest.len().min(MAX_LEN);
                text[..len].copy_from_slice(&shortest[..len]);
                return len;
            }
            Form::Plain => {}
        }
        let Digits { w0, w1, last, point, significant, .. } = *self;
        text[0] = b'-';
        let at = self.negative as usize;
        if point > 0 {
            // D shifted right by one place, then the word holding the point rewritten
            let p = (point as usize).min(17);
            store(text, at + 1, w0);
            store(text, at + 9, w1);
            text[at + 17] = last;
            match p {
                1..=7 => store(text, at, insert_point(w0, p as u32)),
                8..=15 => {
                    store(text, at, w0);
                    store(text, at + 8, insert_point(w1, p as u32 - 8));
                }
                _ => {
                    // 16, or 17 (which the range test leaves out)
                    store(text, at, w0);
                    store(text, at + 8, w1);
                    text[at + p] = b'.';
                    text[at + 33 - p] = last;
                }
            }
            at + p + 1 + significant.saturating_sub(p).max(1)
        } else {
            // "0." and −point zeros, then D
            let z = ((-point) as usize).min(6); // the range test keeps point ≥ −6
            store(text, at, u64::from_le_bytes(*b"0.000000"));
            store(text, at + 2 + z, w0);
            store(text, at + 10 + z, w1);
            text[at + 18 + z] = last;
            at + 2 + z + significant
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// "1.5e-7" → "0.00000015" (plain decimal notation).
    fn plain(x: &str) -> String {
        let Some((mantissa, exp)) = x.split_once(['e', 'E']) else { return x.to_string() };
        let exp: i64 = exp.parse().unwrap();
        let (neg, mantissa) = if let Some(r) = mantissa.strip_prefix('-') { ("-", r) } else { ("", mantissa) };
        let (i, f) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let digits = format!("{i}{f}");
        let point = i.len() as i64 + exp;
        if point <= 0 {
            format!("{neg}0.{}{digits}", "0".repeat((-point) as usize))
        } else if point as usize >= digits.len() {
            format!("{neg}{digits}{}.0", "0".repeat(point as usize - digits.len()))
        } else {
            format!("{neg}{}.{}", &digits[..point as usize], &digits[point as usize..])
        }
    }

    /// Compares two plain decimal strings exactly: −1, 0, 1.
    fn compare_decimal(a: &str, b: &str) -> i32 {
        let (a, b) = (plain(a), plain(b));
        let (a, b) = (a.as_str(), b.as_str());
        let parse = |x: &str| {
            let (neg, x) = if let Some(r) = x.strip_prefix('-') { (true, r) } else { (false, x) };
            let (i, f) = x.split_once('.').unwrap_or((x, ""));
            let i = i.trim_start_matches('0').to_string();
            let f = f.trim_end_matches('0').to_string();
            (neg && !(i.is_empty() && f.is_empty()), i, f)
        };
        let (na, ia, fa) = parse(a);
        let (nb, ib, fb) = parse(b);
        let magnitude = |ia: &str, fa: &str, ib: &str, fb: &str| -> i32 {
            if ia.len() != ib.len() {
                return if ia.len() > ib.len() { 1 } else { -1 };
            }
            match ia.cmp(ib) {
                std::cmp::Ordering::Greater => return 1,
                std::cmp::Ordering::Less => return -1,
                _ => {}
            }
            let n = fa.len().max(fb.len());
            let (pa, pb) = (format!("{fa:0<n$}"), format!("{fb:0<n$}"));
            match pa.cmp(&pb) {
                std::cmp::Ordering::Greater => 1,
                std::cmp::Ordering::Less => -1,
                _ => 0,
            }
        };
        match (na, nb) {
            (false, true) => 1,
            (true, false) => -1,
            (false, false) => magnitude(&ia, &fa, &ib, &fb),
            (true, true) => -magnitude(&ia, &fa, &ib, &fb),
        }
    }

    fn text(v: f64, direction: Direction) -> String {
        let mut out = Vec::new();
        push_bound(&mut out, v, direction);
        String::from_utf8(out).unwrap()
    }

    /// The decimal text is on the safe side of v exactly (v's exact expansion from `{:.1100}`),
    /// reads back on the safe side, and is close.
    fn check(v: f64) {
        let exact = format!("{v:.1100}");
        for dir in [Direction::Down, Direction::Up] {
            let s = text(v, dir);
            let cmp = compare_decimal(&s, &exact);
            match dir {
                Direction::Down => assert!(cmp <= 0, "{v:e}: down gave {s}, above the exact value"),
                Direction::Up => assert!(cmp >= 0, "{v:e}: up gave {s}, below the exact value"),
            }
            let back: f64 = s.parse().unwrap_or_else(|_| panic!("'{s}' does not parse"));
            match dir {
                Direction::Down => assert!(back <= v, "{v:e}: down gave {s}"),
                Direction::Up => assert!(back >= v, "{v:e}: up gave {s}"),
            }
            let rel = ((back - v) / v).abs();
            assert!(v == 0.0 || rel <= 3e-15 || v.abs() < 1e-300, "{v:e}: {s} is {rel:e} away");
            assert!(serde_json::from_str::<f64>(&s).is_ok(), "'{s}' is not a JSON number");
        }
    }

    #[test]
    fn typical_values() {
        for v in [
            50.998823034911936,
            -0.28639380718380614,
            1.0,
            0.1,
            1e-7,
            9.99e-8,
            123456.0,
            -3.0,
            2.0,
            5e15,
            1e300,
            -1e-300,
            0.0,
        ] {
            check(v);
        }
        assert_eq!(text(0.5, Direction::Down), "0.5");
        assert_eq!(text(20.0, Direction::Up), "20.0");
        assert_eq!(text(-20.0, Direction::Down), "-20.0");
        assert_eq!(text(0.1, Direction::Down), "0.1");
        assert_eq!(text(0.1, Direction::Up), "0.10000000000000001");
        assert_eq!(text(0.001, Direction::Down), "0.001");
        assert_eq!(text(0.001, Direction::Up), "0.0010000000000000001");
        assert_eq!(text(-1234.5, Direction::Up), "-1234.5");
    }

    /// The eight digits of x, by repeated division.
    fn reference8(mut x: u64) -> u64 {
        let mut word = 0;
        for k in (0..8).rev() {
            word |= (b'0' as u64 + x % 10) << (8 * k);
            x /= 10;
        }
        word
    }

    #[test]
    fn digit_extraction_is_exact_for_every_input() {
        for x in 0..E8 {
            assert_eq!(digits8(x), reference8(x), "{x}");
        }
        // N < 2 · 10^16 + 1, so the leading part N / 10^8 is at most 2 · 10^8
        for x in 0..=2 * E8 {
            let (top, rest) = digits9(x);
            assert!(top == x / E8 && rest == reference8(x % E8), "{x}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        #[test]
        fn decimal_text_is_on_the_safe_side(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            if v.is_finite() {
                check(v);
            }
        }

        #[test]
        fn decimal_text_is_on_the_safe_side_in_range(v in -1e6f64..1e6) {
            check(v);
        }
    }
}
