//! `Runtime`: the per-sample run-time monitor, `update(t, y, u=None)` → a record dict
//! (RTAMT's shape: compiled once, then one call per sample).
//!
//! Time decides the steps (the library's rules): a sample k sampling periods after the last
//! accepted one is predicted through the k − 1 missing ones without a measurement (sound,
//! wider), and its record says `degraded`. A rejected sample raises and leaves the monitor
//! unchanged. As in the `monitor` command, a system file with `[faults]` runs the bank of
//! observers, and one with `[shield]` decides the samples that come with a candidate command.

use crate::array::{to_numpy, vector};
use crate::error::IntoPyResult;
use crate::monitor::verdict_name;
use crate::system::{Gain, System};
use boundwatch::runtime;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The run-time monitor of a system with a verified gain. It holds the stream's state (the
/// last sample, the bank's hypotheses, the shield's plan), which has no pickled form: a
/// worker process builds its own from the pickled `System` and `Gain`.
#[pyclass(module = "boundwatch")]
pub struct Runtime {
    inner: runtime::Runtime,
    n: usize,
    p: usize,
    m: usize,
    name: String,
    samples: u64,
}

#[pymethods]
impl Runtime {
    /// The monitor of `system` (its safety constraints, output names, sampling period, and its
    /// `[faults]` and `[shield]` sections when it has them) with `gain`; `refine` as for
    /// `Observer`.
    #[new]
    #[pyo3(signature = (system, gain, refine = None))]
    fn new(py: Python<'_>, system: &System, gain: &Gain, refine: Option<bool>) -> PyResult<Runtime> {
        let mut spec = (*system.spec).clone();
        if let Some(r) = refine {
            spec.options.refine_with_measurement = r;
        }
        let (n, p, m) = (spec.model.n(), spec.model.p(), spec.model.m());
        // the bank of a [faults] section designs its gains here: without the GIL
        let verified = &gain.gain;
        let inner = py.detach(|| runtime::Runtime::from_system_file(&spec, verified)).py()?;
        Ok(Runtime { inner, n, p, m, name: system.label().to_string(), samples: 0 })
    }

    fn __repr__(&self) -> String {
        let bank = match self.inner.bank() {
            Some(b) => format!("'{} units, {} hypotheses'", b.units().len(), b.hypotheses().len()),
            None => "None".into(),
        };
        let names: Vec<&str> = self.inner.constraints().iter().map(|c| c.name.as_str()).collect();
        format!(
            "Runtime({:?}, n={}, p={}, m={}, constraints={names:?}, bank={bank}, shield={}, samples={})",
            self.name,
            self.n,
            self.p,
            self.m,
            if self.inner.shield().is_some() { "True" } else { "False" },
            self.samples
        )
    }

    /// A `Runtime` does not pickle (see the class doc): raises `TypeError` saying what to send.
    fn __reduce__(&self) -> PyResult<()> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "cannot pickle a Runtime (it holds the stream's state): send the System and the Gain, \
             and build the Runtime in the worker",
        ))
    }

    /// One sample: time `t` (s), measurement `y` (p), the input `u` (m) when it is known
    /// (otherwise anywhere in its bounds), and with a `[shield]` the controller's `candidate`
    /// command. Returns `{"t", "index", "x_lower", "x_upper", "x_pred_lower", "x_pred_upper",
    /// "y_pred_lower", "y_pred_upper", "verdicts": {name: verdict}, "alerts": [names],
    /// "faults": [output names, or with `[faults]` the names of the units proven faulty],
    /// "degraded": bool, "missed": int}`; with `[faults]` also
    /// `"x_tolerant_lower"`, `"x_tolerant_upper"`, `"suspects"`, `"excluded"` (unit names) and
    /// `"assumption_refuted"`; with a candidate `"shield": {"accept", "command", "certified",
    /// "steps_to_terminal"}` (apply `command`).
    #[pyo3(signature = (t, y, u = None, candidate = None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        candidate: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let y = vector(y, "y", self.p)?;
        let u = u.map(|u| vector(u, "u", self.m)).transpose()?;
        let record = match candidate {
            Some(c) => {
                let outs = self.inner.shield().map(|s| s.commands()).ok_or_else(|| {
                    crate::error::invalid("candidate", "the system file has no [shield] section to decide it")
                })?;
                let c = vector(c, "candidate", outs)?;
                self.inner.update_shielded(t, &y, u.as_deref(), &c).py()?
            }
            None => self.inner.update(t, &y, u.as_deref()).py()?,
        };
        self.samples += 1;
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
        if let Some(tol) = record.x_tolerant() {
            dict.set_item("x_tolerant_lower", to_numpy(py, tol.lower()))?;
            dict.set_item("x_tolerant_upper", to_numpy(py, tol.upper()))?;
            dict.set_item("suspects", record.suspects().collect::<Vec<_>>())?;
            dict.set_item("excluded", record.excluded().collect::<Vec<_>>())?;
            dict.set_item("assumption_refuted", record.assumption_refuted())?;
        }
        if let Some(d) = record.shield() {
            let shield = PyDict::new(py);
            shield.set_item("accept", d.accept)?;
            shield.set_item("command", to_numpy(py, d.command))?;
            shield.set_item("certified", d.certified)?;
            shield.set_item("steps_to_terminal", d.steps_to_terminal)?;
            dict.set_item("shield", shield)?;
        }
        Ok(dict)
    }
}
