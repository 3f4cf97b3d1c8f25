//! Theorem 4 on random systems: a solved design always passes verification, an infeasible
//! one names the condition; user gains are verified the same way.

use boundwatch::design::{design, spectral_radius, DesignMethod, Gain, HinfSettings};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model, NetworkInput};
use boundwatch::Error;
use nalgebra::DMatrix;

fn model(a: DMatrix<f64>, c: DMatrix<f64>) -> Model {
    let (n, p) = (a.nrows(), c.nrows());
    let net = Network::new(vec![Layer::new(vec![0.1; p], vec![0.0], p, Activation::Tanh, "l").unwrap()]).unwrap();
    let coupling = Coupling {
        network: net,
        input_from_y: DMatrix::identity(p, p),
        input_from_u: DMatrix::zeros(p, 0),
        input_offset: vec![0.0; p],
        output_matrix: DMatrix::from_element(n, 1, 0.05),
        output_clip: None,
        source: NetworkInput::Measurement,
    };
    let bounds = Bounds {
        x0: BoxBounds::symmetric(1.0, n),
        u: BoxBounds::symmetric(0.0, 0),
        w: BoxBounds::symmetric(0.01, n),
        v: BoxBounds::symmetric(0.01, p),
        d: BoxBounds::symmetric(0.0, 0),
    };
    Model::new(a, c, DMatrix::zeros(n, 0), 1.0, coupling, bounds).unwrap()
}

#[test]
fn random_designs_are_verified_or_explained() {
    let mut rng = Rng::new(42);
    let (mut solved, mut failed) = (0, 0);
    for _ in 0..40 {
        let n = 2 + (rng.next_u64() % 4) as usize;
        let p = 1 + (rng.next_u64() % n as u64) as usize;
        let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
        a *= rng.uniform(0.3, 1.2) / spectral_radius(&a).max(1e-9);
        let full = rng.next_u64().is_multiple_of(2);
        let p = if full { n } else { p };
        let c = DMatrix::from_fn(p, n, |i, j| {
            if i == j {
                1.0
            } else if !full && rng.next_u64().is_multiple_of(3) {
                rng.uniform(-1.0, 1.0)
            } else {
                0.0
            }
        });
        if boundwatch::system::observability_rank(&a, &c) < n {
            continue;
        }
        let m = model(a, c);
        match design(&m, &DesignMethod::Hinf(HinfSettings::default())) {
            Ok(g) => {
                solved += 1;
                assert!(g.min_ao >= -1e-9 * m.a.amax().max(1.0));
                assert!(g.spectral_radius < 1.0);
                assert!(g.rho.unwrap() > 0.0);
                // L⁺ − L⁻ = L and both non-negative
                assert_eq!(&g.l_pos - &g.l_neg, g.l);
                assert!(g.l_pos.min() >= 0.0 && g.l_neg.min() >= 0.0);
            }
            Err(Error::Design { condition }) => {
                failed += 1;
                println!("infeasible: {condition}");
                assert!(
                    condition.contains("(9b)") || condition.contains("(9c)") || condition.contains("status"),
                    "{condition}"
                );
            }
            Err(other) => panic!("unexpected error {other}"),
        }
    }
    println!("{solved} solved, {failed} infeasible");
    assert!(solved >= 10);
}

#[test]
fn six_state_design_solves() {
    let mut rng = Rng::new(6);
    let mut a = DMatrix::from_fn(6, 6, |_, _| rng.uniform(0.0, 1.0));
    a *= 0.95 / spectral_radius(&a);
    let g = design(&model(a, DMatrix::identity(6, 6)), &DesignMethod::default()).unwrap();
    assert!(g.rho.unwrap() > 2.0);
}

#[test]
fn infeasible_nonnegativity_is_named() {
    // y = x1 only; A has a negative entry in a column C cannot touch: (9b) is impossible.
    let a = DMatrix::from_row_slice(2, 2, &[0.5, -0.3, 0.4, 0.2]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let err = design(&model(a, c), &DesignMethod::default()).unwrap_err().to_string();
    assert!(err.contains("(9b)"), "{err}");
}

#[test]
fn user_gains_are_checked() {
    let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.05, 0.15, 0.75]);
    let m = model(a.clone(), DMatrix::identity(2, 2));
    let err = Gain::verify(&m, DMatrix::from_element(2, 2, 0.5)).unwrap_err().to_string();
    assert!(err.contains("non-negative") && err.contains("entry (0, 1)"), "{err}");
    let err = Gain::verify(&m, DMatrix::zeros(3, 2)).unwrap_err().to_string();
    assert!(err.contains("must be 2×2"), "{err}");
    let unstable = model(DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]), DMatrix::identity(2, 2));
    let err = Gain::verify(&unstable, DMatrix::zeros(2, 2)).unwrap_err().to_string();
    assert!(err.contains("spectral radius") && err.contains("≥ 1"), "{err}");
    let mut nan = DMatrix::zeros(2, 2);
    nan[(1, 0)] = f64::NAN;
    assert!(Gain::verify(&m, nan).unwrap_err().to_string().contains("gain[1][0]"));
    // an exact deadbeat gain is accepted with Ao = 0
    let g = Gain::verify(&m, a).unwrap();
    assert_eq!(g.ao.amax(), 0.0);
}
