//! A small plant for the design tests (design.rs, design_presolve.rs): the given A and C, a
//! one-neuron tanh network reading the measurement, and fixed boxes.

use boundwatch::network::{Activation, Layer, Network};
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model};
use nalgebra::DMatrix;

/// The model of (A, C) with w, v ∈ ±0.01, x0 ∈ ±1, no u and no d.
pub fn model(a: DMatrix<f64>, c: DMatrix<f64>) -> Model {
    let (n, p) = (a.nrows(), c.nrows());
    let net = Network::new(vec![Layer::new(vec![0.1; p], vec![0.0], p, Activation::Tanh, "l").unwrap()]).unwrap();
    let coupling = Coupling::reading_measurement(net, DMatrix::from_element(n, 1, 0.05));
    let bounds = Bounds {
        x0: BoxBounds::symmetric(1.0, n),
        u: BoxBounds::symmetric(0.0, 0),
        w: BoxBounds::symmetric(0.01, n),
        v: BoxBounds::symmetric(0.01, p),
        d: BoxBounds::symmetric(0.0, 0),
    };
    Model::new(a, c, DMatrix::zeros(n, 0), 1.0, coupling, bounds).unwrap()
}
