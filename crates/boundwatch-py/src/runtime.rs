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
use pyo3::types::{PyBool, PyDict, PyList};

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
    /// command. Returns the record as a dict with the keys of `boundwatch.RECORD_FIELDS` (the
    /// monitor's JSON lines have the same, in the same order): `{"t", "index", "x_lower",
    /// "x_upper", "x_pred_lower", "x_pred_upper", "y_pred_lower", "y_pred_upper", "verdicts":
    /// {name: verdict}, "alerts": [names], "faults": [output names, or with `[faults]` the names
    /// of the units proven faulty], "degraded": bool, "missed": int, "unbounded": bool}`; with
    /// `[faults]` also `"x_tolerant_lower"`, `"x_tolerant_upper"`, `"suspects"`, `"excluded"`
    /// (unit names), `"assumption_refuted"` and `"hypotheses"` (a list of dicts `{"ignores":
    /// [output names], "x_lower", "x_upper", "refuted", "since"}`, `since` None while not
    /// refuted); with a candidate `"shield": {"accept",
    /// "command", "certified", "steps_to_terminal"}` (apply `command`). Bounds are the f64
    /// values themselves (infinite where the JSON lines write `null`).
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
        let bank = record.x_tolerant().is_some();
        let decision = record.shield();
        // one key per field of the schema, in its order (a new field fails here until it is given)
        for name in runtime::record_field_names(bank, decision.is_some()) {
            let value: Bound<'py, PyAny> = match name {
                "t" => record.t().into_pyobject(py)?.into_any(),
                "index" => record.index().into_pyobject(py)?.into_any(),
                "x_lower" => to_numpy(py, record.x().lower()).into_any(),
                "x_upper" => to_numpy(py, record.x().upper()).into_any(),
                "x_pred_lower" => to_numpy(py, record.x_pred().lower()).into_any(),
                "x_pred_upper" => to_numpy(py, record.x_pred().upper()).into_any(),
                "y_pred_lower" => to_numpy(py, record.y_pred().lower()).into_any(),
                "y_pred_upper" => to_numpy(py, record.y_pred().upper()).into_any(),
                "x_tolerant_lower" => match record.x_tolerant() {
                    Some(tol) => to_numpy(py, tol.lower()).into_any(),
                    None => continue,
                },
                "x_tolerant_upper" => match record.x_tolerant() {
                    Some(tol) => to_numpy(py, tol.upper()).into_any(),
                    None => continue,
                },
                "verdicts" => {
                    let verdicts = PyDict::new(py);
                    for (constraint, verdict) in record.verdicts() {
                        verdicts.set_item(constraint, verdict_name(verdict))?;
                    }
                    verdicts.into_any()
                }
                "alerts" => PyList::new(py, record.alerts())?.into_any(),
                "faults" => PyList::new(py, record.faults())?.into_any(),
                "suspects" => PyList::new(py, record.suspects())?.into_any(),
                "excluded" => PyList::new(py, record.excluded())?.into_any(),
                "assumption_refuted" => PyBool::new(py, record.assumption_refuted()).to_owned().into_any(),
                "hypotheses" => {
                    let list = PyList::empty(py);
                    for h in record.hypotheses() {
                        let entry = PyDict::new(py);
                        entry.set_item("ignores", PyList::new(py, h.ignores)?)?;
                        entry.set_item("x_lower", to_numpy(py, h.x.lower()))?;
                        entry.set_item("x_upper", to_numpy(py, h.x.upper()))?;
                        entry.set_item("refuted", h.refuted)?;
                        entry.set_item("since", h.refuted_since)?;
                        list.append(entry)?;
                    }
                    list.into_any()
                }
                "shield" => {
                    let Some(d) = &decision else { continue };
                    let shield = PyDict::new(py);
                    shield.set_item("accept", d.accept)?;
                    shield.set_item("command", to_numpy(py, d.command))?;
                    shield.set_item("certified", d.certified)?;
                    shield.set_item("steps_to_terminal", d.steps_to_terminal)?;
                    shield.into_any()
                }
                "degraded" => PyBool::new(py, record.degraded()).to_owned().into_any(),
                "missed" => record.missed().into_pyobject(py)?.into_any(),
                "unbounded" => PyBool::new(py, record.unbounded()).to_owned().into_any(),
                other => {
                    return Err(crate::error::invalid("record", format!("field {other:?} has no Python value")));
                }
            };
            dict.set_item(name, value)?;
        }
        Ok(dict)
    }
}

/// The record's fields as `(name, when, doc)` tuples, `when` one of "always", "bank" (with
/// `[faults]`) or "shield" (a sample with a candidate): the keys of `Runtime.update`'s dict and
/// of the monitor's JSON lines, in their order.
pub fn record_fields() -> Vec<(&'static str, &'static str, &'static str)> {
    runtime::RECORD_FIELDS
        .iter()
        .map(|f| {
            let when = match f.presence {
                runtime::Presence::Always => "always",
                runtime::Presence::Bank => "bank",
                runtime::Presence::Shield => "shield",
            };
            (f.name, when, f.doc)
        })
        .collect()
}
