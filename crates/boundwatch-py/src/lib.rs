//! The `boundwatch` Python package: a thin PyO3 layer over the boundwatch library.
//!
//! No method logic lives here: each class wraps one library type (`SystemFile`, `Gain`,
//! `Observer`, `Monitor`, `Runtime`, `Network`, the containment campaign), converts numpy arrays in and out ([`array`]) and turns
//! the library's errors into Python exceptions ([`error`]). Every interval returned is the
//! library's, so its soundness guarantee carries over unchanged.

mod array;
mod campaign;
mod error;
mod monitor;
mod network;
mod observer;
mod runtime;
mod system;

use pyo3::prelude::*;

/// Sound run-time bounds for control systems with a neural network in the loop.
#[pymodule]
fn _boundwatch(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<system::System>()?;
    m.add_class::<system::Gain>()?;
    m.add_class::<system::Simulation>()?;
    m.add_class::<observer::Observer>()?;
    m.add_class::<observer::Step>()?;
    m.add_class::<observer::Run>()?;
    m.add_class::<monitor::Monitor>()?;
    m.add_class::<runtime::Runtime>()?;
    m.add_class::<network::Network>()?;
    m.add_function(wrap_pyfunction!(network::load_network, m)?)?;
    m.add_function(wrap_pyfunction!(network::bounds, m)?)?;
    m.add_function(wrap_pyfunction!(network::_network_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign, m)?)?;
    m.add_function(wrap_pyfunction!(system::_system_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(system::_gain_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(system::_simulation_from_fields, m)?)?;
    m.add_function(wrap_pyfunction!(observer::_observer_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(observer::_step_from_fields, m)?)?;
    m.add_function(wrap_pyfunction!(observer::_run_from_fields, m)?)?;
    m.add("InputError", py.get_type::<error::InputError>())?;
    m.add("DesignError", py.get_type::<error::DesignError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("RECORD_FIELDS", runtime::record_fields())?;
    Ok(())
}
