//! Decimal text for bounds, rounded in the safe direction.
//!
//! Invariant: a lower bound v is written as a decimal d ≤ v and an upper bound as d ≥ v,
//! exactly (as real numbers), so the text itself is a sound bound whether it is read back into
//! f64 (rounding to nearest is monotone, so it gives ≤ v, resp. ≥ v) or into decimal
//! arithmetic. How:
//!
//! - An integer with |v| < 2⁵³ is written exactly, by `itoa`, with ".0" appended.
//! - Any other finite v is written as the shortest round-trip text (`zmij`) of its neighbour on
//!   the safe side, next_down(v) for a lower bound, next_up(v) for an upper one. The shortest
//!   text of a float n reads back to n, so it lies within half the gap from n to either
//!   neighbour; for n = next_down(v) the upper neighbour is v itself, so the text lies at or
//!   below the midpoint of n and v: strictly below v. Likewise above v for next_up.
//! - An unbounded side is written as JSON `null`, which every JSON reader accepts and which
//!   means "no bound": a lower bound −∞ (and −MAX, whose safe neighbour is −∞), an upper bound
//!   +∞ (and +MAX). A NaN or a bound infinite on its wrong side carries no information and is
//!   written as `null` as well — the safe reading. The library's intervals never hold NaN.
//!
//! The text is at most [`MAX_LEN`] bytes long and always a JSON number or `null`.

use crate::interval::{lower_is_bounded, upper_is_bounded};

/// Which way to round.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// A lower bound: the text is ≤ the value.
    Down,
    /// An upper bound: the text is ≥ the value.
    Up,
}

/// The text written for a side without a bound (an infinite value, or ±MAX rounded outward).
pub const UNBOUNDED: &[u8] = b"null";

/// The longest text [`push_bound`] writes ("-2.2250738585072014e-308" has 24 bytes).
pub const MAX_LEN: usize = 32;

/// Integers below this magnitude are written exactly by `itoa` (every one is an f64).
const EXACT_INTEGER: f64 = 9_007_199_254_740_992.0; // 2^53

/// Whether `v` is written as a number (false: it is written as [`UNBOUNDED`]) when rounded in
/// `direction`: whether it bounds its side ([`lower_is_bounded`] for a lower bound,
/// [`upper_is_bounded`] for an upper one), the notion a record's "unbounded" flag uses.
#[inline]
fn is_bounded(v: f64, direction: Direction) -> bool {
    match direction {
        Direction::Down => lower_is_bounded(v),
        Direction::Up => upper_is_bounded(v),
    }
}

/// Appends v rounded in `direction` to `out` (a JSON number or `null`); returns whether it
/// was written as a number ([`lower_is_bounded`] or [`upper_is_bounded`], by `direction`).
#[inline]
pub fn push_bound(out: &mut Vec<u8>, v: f64, direction: Direction) -> bool {
    match direction {
        Direction::Down => push_directed::<false>(out, v),
        Direction::Up => push_directed::<true>(out, v),
    }
}

/// Appends `values`, each rounded in `direction`, separated by commas; returns true when
/// every one was written as a number (none as [`UNBOUNDED`]).
///
/// The text goes from the formatter into `out` by two fixed-size copies per number; this is
/// the monitor's hot path.
pub fn push_bounds(out: &mut Vec<u8>, values: &[f64], direction: Direction) -> bool {
    match direction {
        Direction::Down => push_all::<false>(out, values),
        Direction::Up => push_all::<true>(out, values),
    }
}

/// [`push_bounds`] for upper bounds (`UP`) or lower ones.
fn push_all<const UP: bool>(out: &mut Vec<u8>, values: &[f64]) -> bool {
    out.reserve(values.len() * (MAX_LEN + 1));
    let mut bounded = true;
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        bounded &= push_directed::<UP>(out, v);
    }
    bounded
}

/// [`push_bound`] for upper bounds (`UP`) or lower ones.
#[inline(always)]
fn push_directed<const UP: bool>(out: &mut Vec<u8>, v: f64) -> bool {
    if is_exact_integer(v) {
        // exact: the integer and ".0" (−0.0 is written as 0.0)
        push_text(out, itoa::Buffer::new().format(v as i64).as_bytes());
        out.extend_from_slice(b".0");
        return true;
    }
    if !is_bounded(v, if UP { Direction::Up } else { Direction::Down }) {
        out.extend_from_slice(UNBOUNDED);
        return false;
    }
    push_text(out, zmij::Buffer::new().format_finite(safe_neighbour::<UP>(v)).as_bytes());
    true
}

/// Appends `text` to `out`: for 8 to 32 bytes (every number's text) by two overlapping copies of
/// a fixed size into room made by one fixed-size extension, which the compiler does inline (a
/// copy of variable length is a library call).
#[inline(always)]
fn push_text(out: &mut Vec<u8>, text: &[u8]) {
    const ROOM: usize = 32;
    let (start, len) = (out.len(), text.len());
    if !(8..=ROOM).contains(&len) {
        out.extend_from_slice(text);
        return;
    }
    out.extend_from_slice(&[0; ROOM]);
    let room = &mut out[start..start + ROOM];
    if len >= 16 {
        room[..16].copy_from_slice(&text[..16]);
        room[len - 16..len].copy_from_slice(&text[len - 16..]);
    } else {
        room[..8].copy_from_slice(&text[..8]);
        room[len - 8..len].copy_from_slice(&text[len - 8..]);
    }
    out.truncate(start + len);
}

/// True for an integer of magnitude below 2⁵³ (written exactly). The conversion to i64
/// truncates toward zero, so it round-trips exactly for integers only; it is one instruction,
/// where `f64::trunc` is a library call on the baseline x86-64 target.
#[inline]
fn is_exact_integer(v: f64) -> bool {
    v.abs() < EXACT_INTEGER && (v as i64) as f64 == v
}

/// The float whose shortest text is v's text on the safe side: next_down(v) for a lower bound,
/// next_up(v) for an upper one (`UP`), for v finite and not zero (zeros are written exactly):
/// one step of the bit pattern, away from zero on the safe side and toward it on the other (a
/// positive lower bound steps to its next smaller magnitude, possibly 0.0; a bound that is
/// not ±MAX on its unbounded side never steps to an infinity).
#[inline(always)]
fn safe_neighbour<const UP: bool>(v: f64) -> f64 {
    debug_assert!(v.is_finite() && v != 0.0);
    let bits = v.to_bits();
    let negative = bits >> 63 == 1;
    f64::from_bits(if negative != UP { bits + 1 } else { bits - 1 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dashu_int::IBig;
    use proptest::prelude::*;
    use std::cmp::Ordering;

    /// v = m · 2^q exactly, m a signed integer.
    fn binary(v: f64) -> (IBig, i64) {
        let bits = v.to_bits();
        let exp_bits = ((bits >> 52) & 0x7ff) as i64;
        let frac = bits & ((1u64 << 52) - 1);
        let (m, q) = if exp_bits == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp_bits - 1075) };
        let m = IBig::from(m);
        (if bits >> 63 == 1 { -m } else { m }, q)
    }

    /// How a JSON number's text ("-1.25e-3") compares with v, exactly (both as rationals:
    /// D · 10^k against m · 2^q, cross-multiplied into integers); None for `null`.
    fn compare_exact(text: &str, v: f64) -> Option<Ordering> {
        if text == "null" {
            return None;
        }
        let (mantissa, exp) = match text.split_once(['e', 'E']) {
            Some((m, e)) => (m, e.parse::<i64>().expect("exponent")),
            None => (text, 0),
        };
        let (negative, mantissa) = match mantissa.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, mantissa),
        };
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        assert!(!int.is_empty() && int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()), "'{text}'");
        let digits = IBig::from_str_radix(&format!("{int}{frac}"), 10).expect("digits");
        let digits = if negative { -digits } else { digits };
        let k = exp - frac.len() as i64;
        let (m, q) = binary(v);
        let ten = |e: i64| IBig::from(10u8).pow(e.max(0) as usize);
        let two = |e: i64| IBig::ONE << (e.max(0) as usize);
        let lhs = digits * ten(k) * two(-q);
        let rhs = m * two(q) * ten(-k);
        Some(lhs.cmp(&rhs))
    }

    fn text(v: f64, direction: Direction) -> String {
        let mut out = Vec::new();
        push_bound(&mut out, v, direction);
        String::from_utf8(out).expect("ASCII")
    }

    /// The text is on the safe side of v exactly (compared as rationals), `null` only for an
    /// unbounded side, a JSON value, reads back on the safe side, and is close.
    fn check(v: f64) {
        for direction in [Direction::Down, Direction::Up] {
            let s = text(v, direction);
            assert!(s.len() <= MAX_LEN, "{s}");
            assert_eq!(push_bound(&mut Vec::new(), v, direction), is_bounded(v, direction), "{v:e} {direction:?}");
            assert!(serde_json::from_str::<serde_json::Value>(&s).is_ok(), "'{s}' is not JSON");
            let Some(order) = compare_exact(&s, v) else {
                assert!(!is_bounded(v, direction), "{v:e} {direction:?} written as null");
                continue;
            };
            assert!(is_bounded(v, direction), "{v:e} {direction:?} gave {s}");
            match direction {
                Direction::Down => assert!(order != Ordering::Greater, "{v:e}: down gave {s}, above the exact value"),
                Direction::Up => assert!(order != Ordering::Less, "{v:e}: up gave {s}, below the exact value"),
            }
            let back: f64 = s.parse().expect("parses");
            match direction {
                Direction::Down => assert!(back <= v && back >= v.next_down(), "{v:e}: down gave {s}"),
                Direction::Up => assert!(back >= v && back <= v.next_up(), "{v:e}: up gave {s}"),
            }
        }
    }

    /// Edge values: zeros, subnormals, powers of two and ten around every binade boundary,
    /// integers at and beyond 2⁵³, ±MAX, ±MIN_POSITIVE and the infinities.
    fn edge_values() -> Vec<f64> {
        let mut values = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE.next_down(),
            f64::from_bits(1),
            f64::from_bits(2),
            f64::from_bits(0x000f_ffff_ffff_ffff),
            f64::MAX,
            f64::MAX.next_down(),
            1e22,
            1e23,
            9_007_199_254_740_992.0,
            9_007_199_254_740_991.0,
            9_007_199_254_740_994.0,
            4_503_599_627_370_495.5,
            0.1,
            0.5,
            2.5,
            123_456.0,
            f64::EPSILON,
            1.0 + f64::EPSILON,
        ];
        for k in -1074..=1023 {
            let p = 2f64.powi(k);
            values.extend([p, p.next_down(), p.next_up(), 3.0 * p]);
        }
        for k in -323..=308 {
            let p: f64 = format!("1e{k}").parse().expect("power of ten");
            values.extend([p, p.next_down(), p.next_up()]);
        }
        let negatives: Vec<f64> = values.iter().map(|v| -v).collect();
        values.extend(negatives);
        values
    }

    #[test]
    fn edge_values_are_on_the_safe_side() {
        for v in edge_values() {
            check(v);
        }
    }

    #[test]
    fn texts_of_every_length_are_appended_whole() {
        let source: Vec<u8> = (0..40u8).map(|i| b'a' + i % 26).collect();
        for prefix in [0, 3, 17] {
            for len in 0..=source.len() {
                let mut out = vec![b'#'; prefix];
                push_text(&mut out, &source[..len]);
                assert_eq!(out.len(), prefix + len);
                assert!(out[..prefix].iter().all(|&c| c == b'#'));
                assert_eq!(&out[prefix..], &source[..len], "length {len} after {prefix}");
            }
        }
        for v in [5e-324, -5e-324, f64::MIN_POSITIVE, -f64::MAX, f64::MAX] {
            check(v);
        }
    }

    #[test]
    fn typical_texts() {
        assert_eq!(text(0.5, Direction::Down), "0.49999999999999994");
        assert_eq!(text(20.0, Direction::Up), "20.0");
        assert_eq!(text(-20.0, Direction::Down), "-20.0");
        assert_eq!(text(-0.0, Direction::Down), "0.0");
        assert_eq!(text(0.1, Direction::Down), "0.09999999999999999");
        assert_eq!(text(0.1, Direction::Up), "0.10000000000000002");
        assert_eq!(text(-1234.5, Direction::Up), "-1234.4999999999998");
        assert_eq!(text(1e300, Direction::Up), "1.0000000000000002e+300");
    }

    #[test]
    fn unbounded_sides_are_null() {
        // ±MAX rounded outward has no finite safe neighbour
        assert_eq!(text(f64::MAX, Direction::Up), "null");
        assert_eq!(text(f64::MIN, Direction::Down), "null");
        assert_eq!(text(f64::MAX, Direction::Down), "1.7976931348623155e+308");
        assert_eq!(text(f64::MIN, Direction::Up), "-1.7976931348623155e+308");
        assert_eq!(text(f64::INFINITY, Direction::Up), "null");
        assert_eq!(text(f64::NEG_INFINITY, Direction::Down), "null");
        // no information: written as unbounded
        assert_eq!(text(f64::NAN, Direction::Down), "null");
        assert_eq!(text(f64::NAN, Direction::Up), "null");
        assert_eq!(text(f64::INFINITY, Direction::Down), "null");
        assert_eq!(text(f64::NEG_INFINITY, Direction::Up), "null");
        let mut out = Vec::new();
        push_bounds(&mut out, &[1.0, f64::INFINITY, -2.0], Direction::Up);
        assert_eq!(out, b"1.0,null,-2.0");
        let parsed: Vec<Option<f64>> = serde_json::from_slice(&[b"[", &out[..], b"]"].concat()).expect("JSON");
        assert_eq!(parsed, [Some(1.0), None, Some(-2.0)]);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        #[test]
        fn any_f64_is_written_on_the_safe_side(bits in any::<u64>()) {
            check(f64::from_bits(bits));
        }

        #[test]
        fn values_in_range_are_written_on_the_safe_side(v in -1e6f64..1e6) {
            check(v);
        }

        #[test]
        fn the_safe_neighbour_is_next_down_or_next_up(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            if v.is_finite() && v != 0.0 {
                prop_assert_eq!(safe_neighbour::<false>(v).to_bits(), v.next_down().to_bits());
                prop_assert_eq!(safe_neighbour::<true>(v).to_bits(), v.next_up().to_bits());
            }
        }

        #[test]
        fn integers_are_written_exactly(k in -(1i64 << 53) + 1..(1i64 << 53)) {
            let v = k as f64;
            prop_assert_eq!(text(v, Direction::Down), format!("{k}.0"));
            prop_assert_eq!(text(v, Direction::Up), format!("{k}.0"));
        }
    }
}
