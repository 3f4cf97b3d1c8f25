//! Decimal text for bounds, rounded in the safe direction.
//!
//! A lower bound is written as a decimal d ≤ v and an upper bound as d ≥ v, exactly (as real
//! numbers), with 16 significant digits. So the text itself is a sound bound, whether it is read
//! back into f64 (rounding to nearest is monotone, so it gives ≤ v, resp. ≥ v) or into decimal
//! arithmetic. The scaling v·10^s is done exactly in 128-bit integers; for magnitudes outside
//! about [1e-7, 4.5e15] the text is the shortest round-trip form of the neighbouring f64 on the
//! safe side (next_down for a lower bound): that decimal lies within half an ulp of the
//! neighbour, so strictly on the safe side of v.

/// Which way to round.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Down,
    Up,
}

const DIGITS: i32 = 16;

/// 10^0 … 10^22.
const POW10: [u128; 23] = {
    let mut t = [1u128; 23];
    let mut i = 1;
    while i < 23 {
        t[i] = t[i - 1] * 10;
        i += 1;
    }
    t
};

/// Appends v rounded in `direction` to `out`. `v` must be finite.
pub fn push_bound(out: &mut String, v: f64, direction: Direction) {
    if v == 0.0 {
        out.push_str("0.0");
        return;
    }
    let bits = v.to_bits();
    let negative = bits >> 63 == 1;
    let exp_bits = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    // |v| = m · 2^q exactly
    let (m, q) = if exp_bits == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp_bits - 1075) };
    // decimal exponent of |v| (may be one too small; then N has one digit more, still exact)
    // floor((q + 52) · log10 2) by the integer approximation 78913 / 2^18 (exact for |x| < 1650)
    let e10 = ((q + 52) * 78913) >> 18;
    let s = DIGITS - 1 - e10;
    if q >= 0 || !(0..=22).contains(&s) || -q > 127 {
        let neighbour = match direction {
            Direction::Down => v.next_down(),
            Direction::Up => v.next_up(),
        };
        let mut buf = zmij::Buffer::new();
        out.push_str(buf.format_finite(if neighbour.is_finite() { neighbour } else { v }));
        return;
    }
    // N = |v| · 10^s, rounded down or up (for a negative v, rounding |v| up rounds v down)
    let product = (m as u128) * POW10[s as usize];
    let shift = (-q) as u32;
    let floor = product >> shift;
    let exact = floor << shift == product;
    let away = !exact && ((direction == Direction::Up) != negative);
    let n = (floor + away as u128) as u64;
    if negative {
        out.push('-');
    }
    let mut buf = itoa::Buffer::new();
    let digits = buf.format(n);
    // value = digits · 10^(−s); drop trailing zeros of the fraction
    let len = digits.len() as i32;
    let point = len - s;
    let significant = digits.trim_end_matches('0');
    if point > 0 {
        let p = point as usize;
        if significant.len() <= p {
            out.push_str(&digits[..p]);
            out.push_str(".0");
        } else {
            out.push_str(&significant[..p]);
            out.push('.');
            out.push_str(&significant[p..]);
        }
    } else {
        out.push_str("0.");
        for _ in 0..-point {
            out.push('0');
        }
        out.push_str(significant);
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

    /// The decimal text is on the safe side of v exactly (v's exact expansion from `{:.1100}`),
    /// reads back on the safe side, and is close.
    fn check(v: f64) {
        let exact = format!("{v:.1100}");
        for dir in [Direction::Down, Direction::Up] {
            let mut s = String::new();
            push_bound(&mut s, v, dir);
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
        let mut s = String::new();
        push_bound(&mut s, 0.5, Direction::Down);
        assert_eq!(s, "0.5");
        s.clear();
        push_bound(&mut s, 20.0, Direction::Up);
        assert_eq!(s, "20.0");
        s.clear();
        push_bound(&mut s, 0.1, Direction::Down);
        assert_eq!(s, "0.1");
        s.clear();
        push_bound(&mut s, 0.1, Direction::Up);
        assert_eq!(s, "0.10000000000000001");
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
