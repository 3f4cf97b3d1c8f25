//! `Runtime`: the per-sample run-time monitor, `update(t, y, u=None)` → a record dict
//! (RTAMT's shape: compiled once, then one call per sample).
//!
//! Time decides the steps (the library's rules): a sample k sampling periods after the last
//! accepted one is predicted through the k − 1 missing ones without a measurement (sound,
//! wider), and its record says `degraded`. A rejected sample raises and leaves the monitor
//! unchanged.

use crate::array::{to_numpy, vector};
use crate::error::IntoPyResult;
use crate::monitor::verdict_name;
use crate::system::{Gain, System};
use boundwatch::runtime::{self, RuntimeConfig};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The run-time monitor of a system with a verified gain.
#[pyclass(module = "boundwatch")]
pub struct Runtime {
    inner: runtime::Runtime,
    p: usize,
    m: usize,
}

#[pymethods]
impl Runtime {
    /// The monitor of `system` (its safety constraints, output names, sampling period) with
    /// `gain`; `refine` as for `Observer`.
    #[new]
    #[pyo3(signature = (system, gain, refine = None))]
    fn new(system: &System, gain: &Gain, refine: Option<bool>) -> PyResult<Runtime> {
        let mut config = RuntimeConfig::from_system_file(&system.spec, &gain.gain);
        if let Some(r) = refine {
            config.options.refine_with_measurement = r;
        }
        let (p, m) = (system.spec.model.p(), system.spec.model.m());
        Ok(Runtime { inner: runtime::Runtime::new(config).py()?, p, m })
    }

    /// One sample: time `t` (s), measurement `y` (p), the input `u` (m) when it is known
    /// (otherwise anywhere in its bounds). Returns `{"t", "index", "x_lower", "x_upper",
    /// "x_pred_lower", "x_pred_upper", "y_pred_lower", "y_pred_upper", "verdicts": {name:
    /// verdict}, "alerts": [names], "faults": [output names], "degraded": bool, "missed": int}`.
    #[pyo3(signature = (t, y, u = None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let y = vector(y, "y", self.p)?;
        let u = u.map(|u| vector(u, "u", self.m)).transpose()?;
        let record = self.inner.update(t, &y, u.as_deref()).py()?;
        let dict = PyDict::new(py);
        dict.set_item("t", record.t())?;
        dict.set_item("index", record.index())?;
        for (key, iv) in [("x", record.x()), ("x_pred", record.x_pred()), ("y_pred", record.y_pred())] {
            dict.set_item(format!("{key}_lower"), to_numpy(py, iv.lower()))?;
            dict.set_item(format!("{key}_upper"), to_numpy(py, iv.upper()))?;
        }
        let verdicts = PyDict::new(py);
        for (name, verdict) in record.verdicts() {
            verdicts.set_item(name, verdict_name(verdict))?;
        }
        dict.set_item("verdicts", verdicts)?;
        dict.set_item("alerts", record.alerts().collect::<Vec<_>>())?;
        dict.set_item("faults", record.faults().collect::<Vec<_>>())?;
        dict.set_item("degraded", record.degraded())?;
        dict.set_item("missed", record.missed())?;
        Ok(dict)
    }
}
