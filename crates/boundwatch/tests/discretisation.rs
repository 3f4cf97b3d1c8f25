//! The zero-order-hold discretisation against an exact reference (issue 12 items 3 and 8).
//!
//! The reference encloses e^{M}, M = [A_c B_c; 0 0]·ts, by scaling and squaring of its Taylor series summed in
//! big-integer fixed point at 2⁻¹²⁰⁰ (every product rounded outward, the series' tail bounded
//! by its norm, squarings rounded outward): an independent computation at 1200 bits whose
//! enclosure is far narrower than any f64 step, so it stands in for the exact value. Every f64 is converted to that scale
//! exactly (2⁻¹⁰⁷⁴ is the smallest f64 step), so every comparison is exact.
//!
//! Properties: [`zoh`]'s enclosure contains the reference for random stiff plants, for
//! repeated and defective eigenvalues and for badly scaled A; and the observer, run on a true
//! plant simulated in that exact arithmetic (disturbances at the vertices of their boxes, a
//! clipped network driving the plant through the sampled B), reports intervals containing the
//! true state and flags no fault; the run-time monitor, fed rows at irregular times (intervals
//! anywhere in a stated range, its ends included, and rows missing), contains the state the
//! exact plant reaches over each actual interval.

// reference computations index several matrices in step
#![allow(clippy::needless_range_loop)]

use boundwatch::config::SystemFile;
use boundwatch::design::Gain;
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::observer::{Observer, ObserverOptions};
use boundwatch::runtime::Runtime;
use boundwatch::scenario::Rng;
use boundwatch::system::zoh;
use dashu_int::IBig;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Fixed-point scale: a value v is the integer v · 2^SCALE.
const SCALE: u32 = 1200;

/// The exact value of an f64 at the fixed-point scale.
fn exact(v: f64) -> IBig {
    assert!(v.is_finite());
    if v == 0.0 {
        return IBig::from(0);
    }
    let bits = v.to_bits();
    let sign = if bits >> 63 == 1 { -1 } else { 1 };
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (mant, e) = if exp == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp - 1075) };
    IBig::from(sign) * (IBig::from(mant) << (e + SCALE as i64) as usize)
}

/// An f64 near a fixed-point value (not rounded in any direction; only for making data).
fn approx(v: &IBig) -> f64 {
    let shifted: IBig = v >> (SCALE as usize - 1000);
    shifted.to_f64().value() * 2f64.powi(-1000)
}

/// |x|.
fn abs(x: &IBig) -> IBig {
    if *x < IBig::ZERO {
        -x
    } else {
        x.clone()
    }
}

/// ⌊x / 2^SCALE⌋ and ⌈x / 2^SCALE⌉ (IBig's shift is a floor).
fn floor_scale(x: &IBig) -> IBig {
    x >> SCALE as usize
}

fn ceil_scale(x: &IBig) -> IBig {
    -((-x) >> SCALE as usize)
}

/// A closed interval of fixed-point values.
#[derive(Clone, Debug)]
struct Ref {
    lo: IBig,
    hi: IBig,
}

impl Ref {
    fn point(v: IBig) -> Ref {
        Ref { lo: v.clone(), hi: v }
    }

    fn add(&self, o: &Ref) -> Ref {
        Ref { lo: &self.lo + &o.lo, hi: &self.hi + &o.hi }
    }

    fn mul(&self, o: &Ref) -> Ref {
        let p = [&self.lo * &o.lo, &self.lo * &o.hi, &self.hi * &o.lo, &self.hi * &o.hi];
        let lo = p.iter().min().unwrap();
        let hi = p.iter().max().unwrap();
        Ref { lo: floor_scale(lo), hi: ceil_scale(hi) }
    }

    /// Division by a positive integer, rounded outward.
    fn div(&self, k: u64) -> Ref {
        let k = IBig::from(k);
        let floor = |x: &IBig| {
            let q = x / &k;
            if &q * &k > *x {
                q - 1
            } else {
                q
            }
        };
        let ceil = |x: &IBig| -floor(&-x);
        Ref { lo: floor(&self.lo), hi: ceil(&self.hi) }
    }

    fn magnitude(&self) -> IBig {
        abs(&self.lo).max(abs(&self.hi))
    }

    /// True when [mid − rad, mid + rad] (exact f64 values) contains this interval.
    fn inside(&self, mid: f64, rad: f64) -> bool {
        let (m, r) = (exact(mid), exact(rad));
        &m - &r <= self.lo && self.hi <= &m + &r
    }
}

type RefMatrix = Vec<Vec<Ref>>;

fn ref_product(a: &RefMatrix, b: &RefMatrix) -> RefMatrix {
    let (r, m, c) = (a.len(), b.len(), b[0].len());
    (0..r)
        .map(|i| (0..c).map(|j| (0..m).fold(Ref::point(IBig::from(0)), |s, k| s.add(&a[i][k].mul(&b[k][j])))).collect())
        .collect()
}

/// An enclosure of e^{M}, M = [A_c B_c; 0 0] · ts, by its plain Taylor series.
fn reference_exp(ac: &DMatrix<f64>, bc: &DMatrix<f64>, ts: f64) -> RefMatrix {
    let (n, m) = (ac.nrows(), bc.ncols());
    let size = n + m;
    let t = Ref::point(exact(ts));
    let zero = Ref::point(IBig::from(0));
    let mut big_m: RefMatrix = vec![vec![zero.clone(); size]; size];
    for i in 0..n {
        for j in 0..n {
            big_m[i][j] = Ref::point(exact(ac[(i, j)])).mul(&t);
        }
        for j in 0..m {
            big_m[i][n + j] = Ref::point(exact(bc[(i, j)])).mul(&t);
        }
    }
    // scaling and squaring: e^M = (e^{M / 2^s})^{2^s} with ‖M‖∞ / 2^s ≤ ½, so the series
    // converges fast even for stiff or badly scaled plants; squarings are outward rounded
    let norm_of = |m: &RefMatrix| -> IBig {
        m.iter().map(|row| row.iter().map(|x| x.magnitude()).sum::<IBig>()).max().unwrap_or_default()
    };
    let one = IBig::from(1) << SCALE as usize;
    let mut squarings = 0u32;
    while norm_of(&big_m) * 2 > one && squarings < 62 {
        big_m = big_m.iter().map(|row| row.iter().map(|x| x.div(2)).collect()).collect();
        squarings += 1;
    }
    let mut e = series_exp(&big_m);
    for _ in 0..squarings {
        e = ref_product(&e, &e);
    }
    e
}

/// e^M by its Taylor series with a rigorous tail bound (M small: ‖M‖∞ ≤ ½ after scaling).
fn series_exp(big_m: &RefMatrix) -> RefMatrix {
    let size = big_m.len();
    let zero = Ref::point(IBig::from(0));
    // ‖M‖∞, rounded up (at scale)
    let norm: IBig = big_m.iter().map(|row| row.iter().map(|x| x.magnitude()).sum::<IBig>()).max().unwrap_or_default();
    let one = IBig::from(1) << SCALE as usize;
    let mut sum: RefMatrix = (0..size)
        .map(|i| (0..size).map(|j| if i == j { Ref::point(one.clone()) } else { zero.clone() }).collect())
        .collect();
    let mut term = sum.clone();
    // t_k ≥ ‖M‖^k / k!, at scale
    let mut t_k = one.clone();
    let tiny = IBig::from(1) << (SCALE as usize / 4);
    let mut k: u64 = 0;
    loop {
        k += 1;
        term = ref_product(&term, big_m).iter().map(|row| row.iter().map(|x| x.div(k)).collect()).collect();
        sum = sum.iter().zip(&term).map(|(a, b)| a.iter().zip(b).map(|(x, y)| x.add(y)).collect()).collect();
        t_k = ceil_scale(&(&t_k * &norm)) / IBig::from(k) + 1;
        // tail Σ_{j > k} ‖M‖^j / j! ≤ 2 t_k ‖M‖ / (k + 1) once ‖M‖ / (k + 2) ≤ ½
        let tail = ceil_scale(&(&t_k * &norm)) * 2 / IBig::from(k + 1) + 1;
        if IBig::from(2 * (k + 2)) * &one >= &norm * 4 && tail < tiny {
            // the tail Σ_{j > k} M^j / j! vanishes where no path of M's graph leads from i to j
            let mut reach: Vec<Vec<bool>> = (0..size)
                .map(|i| (0..size).map(|j| i == j || big_m[i][j].magnitude() != IBig::from(0)).collect())
                .collect();
            for _ in 0..size {
                reach = (0..size)
                    .map(|i| (0..size).map(|j| (0..size).any(|l| reach[i][l] && reach[l][j])).collect())
                    .collect();
            }
            return sum
                .into_iter()
                .enumerate()
                .map(|(i, row)| {
                    row.into_iter()
                        .enumerate()
                        .map(|(j, x)| if reach[i][j] { Ref { lo: x.lo - &tail, hi: x.hi + &tail } } else { x })
                        .collect()
                })
                .collect();
        }
        assert!(k < 2000, "reference series did not converge");
    }
}

/// Checks zoh's enclosure against the reference, entry by entry.
fn check_zoh(ac: &DMatrix<f64>, bc: &DMatrix<f64>, ts: f64) -> Result<RefMatrix, TestCaseError> {
    let z = zoh(ac, bc, ts).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let r = reference_exp(ac, bc, ts);
    let n = ac.nrows();
    for i in 0..n {
        for j in 0..n {
            prop_assert!(
                r[i][j].inside(z.a[(i, j)], z.a_error[(i, j)]),
                "A[{i}][{j}] = {:e} ± {:e} misses the exact value (ts = {ts}, A_c = {ac})",
                z.a[(i, j)],
                z.a_error[(i, j)]
            );
        }
        for j in 0..bc.ncols() {
            prop_assert!(
                r[i][n + j].inside(z.b[(i, j)], z.b_error[(i, j)]),
                "B[{i}][{j}] = {:e} ± {:e} misses the exact value",
                z.b[(i, j)],
                z.b_error[(i, j)]
            );
        }
    }
    Ok(r)
}

fn matrix_toml(m: &DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| format!("[{}]", (0..m.ncols()).map(|j| format!("{:?}", m[(i, j)])).collect::<Vec<_>>().join(", ")))
        .collect();
    format!("[{}]", rows.join(", "))
}

fn vec_toml(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "))
}

#[test]
fn stiff_scalar_plant_of_the_issue() {
    // a = −20, ts = 2 s, C = 1, zero network, w = 0, v ∈ ±1e−30, x[0] = 1, L = 0
    let text = r#"
[plant]
c = [[1.0]]
ts = 2.0
[plant.continuous]
a = [[-20.0]]
b = [[0.0]]
[network]
[bounds]
x0 = { lower = [1.0], upper = [1.0] }
v = { lower = [-1e-30], upper = [1e-30] }
[design]
method = "fixed"
gain = [[0.0]]
"#;
    let zero = Network::new(vec![Layer::new(vec![0.0], vec![0.0], 1, Activation::Linear, "l").unwrap()]).unwrap();
    let spec = SystemFile::from_parts(text, "stiff.toml", zero).unwrap();
    assert!(spec.model.a_error[(0, 0)] > 0.0);
    let gain = Gain::verify(&spec.model, DMatrix::zeros(1, 1)).unwrap();
    let mut observer = Observer::new(&spec.model, &gain, ObserverOptions::default()).unwrap();
    let e40 = &reference_exp(&DMatrix::from_element(1, 1, -20.0), &DMatrix::zeros(1, 0), 2.0)[0][0];
    // x[t] = e^{−40 t}: the reference power, y the nearest-ish f64, |y − x| ≤ 1e−30 exactly
    let mut x = Ref::point(IBig::from(1) << SCALE as usize);
    let v_bound = exact(1e-30);
    for t in 0..4 {
        let y = approx(&x.lo);
        assert!(abs(&(exact(y) - &x.lo)) <= abs(&v_bound) && abs(&(exact(y) - &x.hi)) <= abs(&v_bound));
        let step = observer.step(&[y], &[], &[]).unwrap();
        assert!(!step.faults()[0], "false fault alarm at t = {t}");
        assert!(
            x.lo >= exact(step.x().lower()[0]) && x.hi <= exact(step.x().upper()[0]),
            "x[{t}] outside [{:e}, {:e}]",
            step.x().lower()[0],
            step.x().upper()[0]
        );
        let next = x.mul(e40);
        assert!(
            next.lo >= exact(step.x_pred().lower()[0]) && next.hi <= exact(step.x_pred().upper()[0]),
            "x[{}] outside the prediction [{:e}, {:e}]",
            t + 1,
            step.x_pred().lower()[0],
            step.x_pred().upper()[0]
        );
        x = next;
    }
    // the interval reported for x[1] before (from nalgebra's exponential) missed the truth
    assert!(e40.hi < exact(4.248354255291609e-18));
}

/// A lower bound lies at or below the exact value `x` (−∞, the bound of an overflow, always does).
fn below(bound: f64, x: &IBig) -> bool {
    assert!(!bound.is_nan(), "a NaN bound");
    bound == f64::NEG_INFINITY || (bound.is_finite() && exact(bound) <= *x)
}

/// An upper bound lies at or above the exact value `x` (+∞ always does).
fn above(bound: f64, x: &IBig) -> bool {
    assert!(!bound.is_nan(), "a NaN bound");
    bound == f64::INFINITY || (bound.is_finite() && exact(bound) >= *x)
}

/// A random stable Metzler A_c (non-negative off-diagonal, diagonally dominant negative
/// diagonal), so that e^{A_c ts} ≥ 0 is Schur and L = 0 is a valid gain. `kind` picks a
/// stiff spread of rates, a repeated/defective eigenvalue (λI + nilpotent) or bad scaling.
fn random_plant(rng: &mut Rng, n: usize, kind: u64) -> DMatrix<f64> {
    match kind {
        0 => {
            // stiff: rates from 0.1 to 60 per second
            let mut a = DMatrix::from_fn(n, n, |i, j| if i == j { 0.0 } else { rng.uniform(0.0, 3.0) });
            for i in 0..n {
                let off: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)]).sum();
                a[(i, i)] = -off - 10f64.powf(rng.uniform(-1.0, 1.8));
            }
            a
        }
        1 => {
            // a repeated eigenvalue λ with a Jordan chain (defective) of random length
            let lambda = -10f64.powf(rng.uniform(-1.0, 1.5));
            DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    lambda
                } else if j == i + 1 && !rng.next_u64().is_multiple_of(3) {
                    rng.uniform(0.1, 5.0)
                } else {
                    0.0
                }
            })
        }
        _ => {
            // badly scaled: D A D⁻¹ with D = diag(10^k), k up to ±4
            let base = random_plant(rng, n, 0);
            let d: Vec<f64> = (0..n).map(|_| 10f64.powi((rng.next_u64() % 9) as i32 - 4)).collect();
            DMatrix::from_fn(n, n, |i, j| base[(i, j)] * d[i] / d[j])
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, .. ProptestConfig::default() })]

    #[test]
    fn zoh_encloses_the_exact_exponential(seed in any::<u64>(), n in 1usize..=3, kind in 0u64..3) {
        let mut rng = Rng::new(seed);
        let ac = random_plant(&mut rng, n, kind);
        let bc = DMatrix::from_fn(n, 1 + (seed % 2) as usize, |_, _| rng.uniform(-2.0, 2.0));
        let ts = 10f64.powf(rng.uniform(-2.0, 0.4));
        check_zoh(&ac, &bc, ts)?;
    }

    #[test]
    fn observer_on_sampled_plant_contains_the_exact_state(seed in any::<u64>(), n in 1usize..=3, kind in 0u64..3) {
        let mut rng = Rng::new(seed);
        let ac = random_plant(&mut rng, n, kind);
        // one network output through B_c, one disturbance through E_c
        let bc = DMatrix::from_fn(n, 1, |_, _| rng.uniform(-1.0, 1.0));
        let ec = DMatrix::from_fn(n, 1, |_, _| rng.uniform(-1.0, 1.0));
        let ts = 10f64.powf(rng.uniform(-1.5, 0.3));
        let mut both = DMatrix::zeros(n, 2);
        both.set_column(0, &bc.column(0));
        both.set_column(1, &ec.column(0));
        let r = check_zoh(&ac, &both, ts)?;
        let c = DMatrix::identity(n, n);
        // the network reads y: f = clip(w·y + b, −1, 1)
        let w: Vec<f64> = (0..n).map(|_| rng.uniform(-0.5, 0.5)).collect();
        let b0 = rng.uniform(-0.5, 0.5);
        let net = Network::new(vec![Layer::new(w.clone(), vec![b0], n, Activation::Linear, "l").unwrap()]).unwrap();
        let x0: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let v_radius = 1e-9;
        let text = format!(
            r#"
[plant]
c = {c}
ts = {ts:?}
[plant.continuous]
a = {a}
b = {b}
e = {e}
[network]
source = "measurement"
clip = [-1.0, 1.0]
[bounds]
x0 = {{ lower = {x0l}, upper = {x0u} }}
v = {{ lower = {vl}, upper = {vu} }}
d = {{ lower = [-0.5], upper = [0.5] }}
"#,
            c = matrix_toml(&c),
            a = matrix_toml(&ac),
            b = matrix_toml(&bc),
            e = matrix_toml(&ec),
            x0l = vec_toml(&x0.iter().map(|v| v - 0.25).collect::<Vec<_>>()),
            x0u = vec_toml(&x0.iter().map(|v| v + 0.25).collect::<Vec<_>>()),
            vl = vec_toml(&vec![-v_radius; n]),
            vu = vec_toml(&vec![v_radius; n]),
        );
        let spec = SystemFile::from_parts(&text, "sampled.toml", net).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let Ok(gain) = Gain::verify(&spec.model, DMatrix::zeros(n, n)) else {
            // |A| not Schur for this draw (not expected for Metzler plants, but not the point here)
            return Ok(());
        };
        let mut observer = Observer::new(&spec.model, &gain, ObserverOptions::default()).unwrap();
        // the truth at a vertex of x0's box, in exact arithmetic
        let mut x: Vec<Ref> = x0.iter().enumerate()
            .map(|(i, v)| Ref::point(exact(if (seed >> i) & 1 == 0 { v - 0.25 } else { v + 0.25 })))
            .collect();
        let v_bound = exact(v_radius);
        for t in 0..25 {
            let y: Vec<f64> = x.iter().map(|xi| approx(&xi.lo)).collect();
            // a draw whose true state leaves the f64 range is not a test of the observer
            prop_assume!(y.iter().all(|v| v.is_finite()));
            for i in 0..n {
                let (dl, dh) = (exact(y[i]) - &x[i].lo, exact(y[i]) - &x[i].hi);
                prop_assume!(abs(&dl) <= abs(&v_bound) && abs(&dh) <= abs(&v_bound));
            }
            let step = observer.step(&y, &[], &[]).unwrap();
            for i in 0..n {
                prop_assert!(!step.faults()[i], "false fault alarm on y{i} at t = {t}");
                prop_assert!(below(step.x().lower()[i], &x[i].lo) && above(step.x().upper()[i], &x[i].hi),
                    "x{i}[{t}] outside [{:e}, {:e}]", step.x().lower()[i], step.x().upper()[i]);
            }
            // the exact network output at the measured y, clipped
            let z = w.iter().zip(&y).fold(Ref::point(exact(b0)), |s, (wi, yi)| {
                s.add(&Ref::point(exact(*wi)).mul(&Ref::point(exact(*yi))))
            });
            let (lo1, hi1) = (exact(-1.0), exact(1.0));
            let clip = |v: &IBig| v.clone().max(lo1.clone()).min(hi1.clone());
            let f = Ref { lo: clip(&z.lo), hi: clip(&z.hi) };
            // d at a vertex
            let d = Ref::point(exact(if rng.next_u64().is_multiple_of(2) { -0.5 } else { 0.5 }));
            let next: Vec<Ref> = (0..n).map(|i| {
                let ax = (0..n).fold(Ref::point(IBig::from(0)), |s, j| s.add(&r[i][j].mul(&x[j])));
                ax.add(&r[i][n].mul(&f)).add(&r[i][n + 1].mul(&d))
            }).collect();
            for i in 0..n {
                prop_assert!(below(step.x_pred().lower()[i], &next[i].lo) && above(step.x_pred().upper()[i], &next[i].hi),
                    "x{i}[{}] outside the prediction [{:e}, {:e}]", t + 1, step.x_pred().lower()[i], step.x_pred().upper()[i]);
            }
            x = next;
        }
    }
}

/// One case of [`irregular_sampling_keeps_the_exact_state_inside`]: Some(rows after a gap) when
/// it ran to the end, None when the draw is not a test (|A| not Schur for L = 0).
fn irregular_case(seed: u64, n: usize, kind: u64) -> Result<Option<usize>, TestCaseError> {
    let mut rng = Rng::new(seed);
    let ac = random_plant(&mut rng, n, kind);
    let bc = DMatrix::from_fn(n, 1, |_, _| rng.uniform(-1.0, 1.0));
    let ec = DMatrix::from_fn(n, 1, |_, _| rng.uniform(-1.0, 1.0));
    let ts = 10f64.powf(rng.uniform(-1.5, -0.5));
    // the stated range of intervals: from ts·[0.6, 1] to ts·[1, 1.5]; every interval and time
    // on the grid of 2⁻²⁰ s, so that a time plus an interval is exact and each end of the range
    // is one interval (one exact exponential)
    let grid = |v: f64| (v * 1_048_576.0).round() / 1_048_576.0;
    let (shortest, longest) = (grid(ts * rng.uniform(0.6, 1.0)), grid(ts * rng.uniform(1.0, 1.5)));
    let mut both = DMatrix::zeros(n, 2);
    both.set_column(0, &bc.column(0));
    both.set_column(1, &ec.column(0));
    let w: Vec<f64> = (0..n).map(|_| rng.uniform(-0.5, 0.5)).collect();
    let b0 = rng.uniform(-0.5, 0.5);
    let net = Network::new(vec![Layer::new(w.clone(), vec![b0], n, Activation::Linear, "l").unwrap()]).unwrap();
    let x0: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
    let v_radius = 1e-9;
    let text = format!(
        r#"
[plant]
c = {c}
ts = {ts:?}
[plant.continuous]
a = {a}
b = {b}
e = {e}
[network]
source = "measurement"
clip = [-1.0, 1.0]
[bounds]
x0 = {{ lower = {x0l}, upper = {x0u} }}
v = {{ lower = {vl}, upper = {vu} }}
d = {{ lower = [-0.5], upper = [0.5] }}
[stream]
interval = [{shortest:?}, {longest:?}]
"#,
        c = matrix_toml(&DMatrix::identity(n, n)),
        a = matrix_toml(&ac),
        b = matrix_toml(&bc),
        e = matrix_toml(&ec),
        x0l = vec_toml(&x0.iter().map(|v| v - 0.25).collect::<Vec<_>>()),
        x0u = vec_toml(&x0.iter().map(|v| v + 0.25).collect::<Vec<_>>()),
        vl = vec_toml(&vec![-v_radius; n]),
        vu = vec_toml(&vec![v_radius; n]),
    );
    let spec = SystemFile::from_parts(&text, "irregular.toml", net).map_err(|e| TestCaseError::fail(e.to_string()))?;
    // L = 0 (the observer is sound without stability; the wider radii of a range of intervals
    // may take |A| + ΔA past Schur)
    let Ok(gain) = Gain::verify_nonnegative(&spec.model, DMatrix::zeros(n, n)) else { return Ok(None) };
    let mut runtime = Runtime::from_system_file(&spec, &gain).unwrap();
    let mut x: Vec<Ref> = x0
        .iter()
        .enumerate()
        .map(|(i, v)| Ref::point(exact(if (seed >> i) & 1 == 0 { v - 0.25 } else { v + 0.25 })))
        .collect();
    let v_bound = exact(v_radius);
    let (mut t, mut gaps, mut missed) = (0.0f64, 0, false);
    // the exact exponentials already computed, by interval (the ends of the range recur)
    let mut exps: Vec<(f64, RefMatrix)> = Vec::new();
    let exp_at = |cache: &mut Vec<(f64, RefMatrix)>, tau: f64| -> RefMatrix {
        if let Some((_, r)) = cache.iter().find(|(t, _)| t.to_bits() == tau.to_bits()) {
            return r.clone();
        }
        let r = reference_exp(&ac, &both, tau);
        cache.push((tau, r.clone()));
        r
    };
    for k in 0..20 {
        let y: Vec<f64> = x.iter().map(|xi| approx(&xi.lo)).collect();
        prop_assume!(y.iter().all(|v| v.is_finite()));
        for i in 0..n {
            let (dl, dh) = (exact(y[i]) - &x[i].lo, exact(y[i]) - &x[i].hi);
            prop_assume!(abs(&dl) <= abs(&v_bound) && abs(&dh) <= abs(&v_bound));
        }
        // one row in five is missing from the stream (never the first)
        let logged = k == 0 || !rng.next_u64().is_multiple_of(5);
        if logged {
            let r = runtime.update(t, &y, None).map_err(|e| TestCaseError::fail(format!("t = {t}: {e}")))?;
            if missed {
                gaps += 1;
                missed = false;
            }
            for i in 0..n {
                prop_assert!(r.faults().next().is_none(), "false fault alarm at t = {t}");
                prop_assert!(
                    below(r.x().lower()[i], &x[i].lo) && above(r.x().upper()[i], &x[i].hi),
                    "x{i}({t}) outside [{:e}, {:e}]",
                    r.x().lower()[i],
                    r.x().upper()[i]
                );
            }
        } else {
            missed = true;
        }
        // the next interval: an end of the range or anywhere inside it; the exact plant over it
        let tau = match rng.next_u64() % 4 {
            0 => shortest,
            1 => longest,
            _ => grid(rng.uniform(shortest, longest)),
        };
        let next_t = t + tau;
        // the interval the stream will see (exact on the grid) stays in the range
        prop_assume!(next_t - t >= shortest && next_t - t <= longest);
        let r = exp_at(&mut exps, next_t - t);
        let z = w
            .iter()
            .zip(&y)
            .fold(Ref::point(exact(b0)), |s, (wi, yi)| s.add(&Ref::point(exact(*wi)).mul(&Ref::point(exact(*yi)))));
        let (lo1, hi1) = (exact(-1.0), exact(1.0));
        let clip = |v: &IBig| v.clone().max(lo1.clone()).min(hi1.clone());
        let f = Ref { lo: clip(&z.lo), hi: clip(&z.hi) };
        let d = Ref::point(exact(if rng.next_u64().is_multiple_of(2) { -0.5 } else { 0.5 }));
        let next: Vec<Ref> = (0..n)
            .map(|i| {
                let ax = (0..n).fold(Ref::point(IBig::from(0)), |s, j| s.add(&r[i][j].mul(&x[j])));
                ax.add(&r[i][n].mul(&f)).add(&r[i][n + 1].mul(&d))
            })
            .collect();
        if logged {
            // the prediction holds for any next interval in the range, so for this one
            let r = runtime.record();
            for i in 0..n {
                prop_assert!(
                    below(r.x_pred().lower()[i], &next[i].lo) && above(r.x_pred().upper()[i], &next[i].hi),
                    "x{i}({next_t}) outside the prediction [{:e}, {:e}]",
                    r.x_pred().lower()[i],
                    r.x_pred().upper()[i]
                );
            }
        }
        x = next;
        t = next_t;
    }
    Ok(Some(gaps))
}

/// Random continuous plants, rows at irregular times (intervals at the ends of the stated range
/// or anywhere inside it, one row in five missing), the truth in exact arithmetic over each
/// actual interval with the disturbance at the vertices of its box: every record contains the
/// true state, every prediction the next one, and no fault is flagged.
#[test]
fn irregular_sampling_keeps_the_exact_state_inside() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig { cases: 32, ..ProptestConfig::default() });
    let (ran, gaps) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&(any::<u64>(), 1usize..=3, 0u64..2), |(seed, n, kind)| {
            if let Some(g) = irregular_case(seed, n, kind)? {
                ran.set(ran.get() + 1);
                gaps.set(gaps.get() + g);
            }
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= 26, "only {} of 32 cases ran", ran.get());
    assert!(gaps.get() >= 60, "only {} rows after a gap", gaps.get());
}
