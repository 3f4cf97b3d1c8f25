//! `Monitor`: verdicts (SAFE / UNKNOWN / UNSAFE), predictive alerts and fault flags of the
//! system file's safety constraints, as pure functions of an observer step's intervals.
//!
//! When the step's intervals are sound, SAFE means the constraint certainly holds, UNSAFE that
//! it certainly fails; a fault flag means the measurement is certainly inconsistent with the
//! fault-free model.

use crate::error::IntoPyResult;
use crate::observer::{as_library_step, Step};
use crate::system::System;
use boundwatch::monitor::{self, Verdict};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The verdict's name, as in the monitor's JSON records.
pub fn verdict_name(v: Verdict) -> &'static str {
    match v {
        Verdict::Safe => "SAFE",
        Verdict::Unknown => "UNKNOWN",
        Verdict::Unsafe => "UNSAFE",
    }
}

/// The safety constraints of a system, compiled once. Pickles as its system.
#[pyclass(module = "boundwatch")]
pub struct Monitor {
    inner: monitor::Monitor,
    names: Vec<String>,
    outputs: Vec<String>,
    system: Py<System>,
}

#[pymethods]
impl Monitor {
    /// The monitor of `system`'s `[[safety]]` constraints.
    #[new]
    fn new(system: &Bound<'_, System>) -> PyResult<Monitor> {
        let spec = &system.get().spec;
        Ok(Monitor {
            inner: monitor::Monitor::new(spec.safety.clone(), spec.model.n(), spec.model.p()).py()?,
            names: spec.safety.iter().map(|c| c.name.clone()).collect(),
            outputs: spec.output_names.clone(),
            system: system.clone().unbind(),
        })
    }

    fn __repr__(&self) -> String {
        format!("Monitor({:?}, constraints={:?}, outputs={:?})", self.system.get().label(), self.names, self.outputs)
    }

    /// Pickle support: `Monitor(system)` (its verdicts depend on the step evaluated only).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let system = slf.borrow().system.clone_ref(py);
        Ok((slf.get_type().into_any(), (system,).into_pyobject(py)?))
    }

    /// Constraint names, in file order.
    #[getter]
    fn constraint_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Verdicts for one `Step`: `{"verdicts": {name: verdict on x[t]}, "predicted": {name:
    /// verdict on x[t+1]}, "alerts": [names whose predicted verdict is not SAFE], "faults":
    /// [output names certainly faulty]}`.
    fn evaluate<'py>(&mut self, py: Python<'py>, step: &Step) -> PyResult<Bound<'py, PyDict>> {
        // the library checks the step's states and outputs against the constraints' (ValueError)
        self.inner.evaluate(&as_library_step(&step.data, step.n, step.p).py()?).py()?;
        let report = self.inner.report();
        let dict = PyDict::new(py);
        let verdicts = PyDict::new(py);
        let predicted = PyDict::new(py);
        for (k, name) in self.names.iter().enumerate() {
            verdicts.set_item(name, verdict_name(report.now[k]))?;
            predicted.set_item(name, verdict_name(report.predicted[k]))?;
        }
        let alerts: Vec<&str> =
            self.names.iter().zip(&report.alerts).filter(|(_, a)| **a).map(|(n, _)| n.as_str()).collect();
        let faults: Vec<&str> =
            self.outputs.iter().zip(&report.faults).filter(|(_, f)| **f).map(|(n, _)| n.as_str()).collect();
        dict.set_item("verdicts", verdicts)?;
        dict.set_item("predicted", predicted)?;
        dict.set_item("alerts", alerts)?;
        dict.set_item("faults", faults)?;
        Ok(dict)
    }
}
