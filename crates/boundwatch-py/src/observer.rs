//! `Observer`: the interval observer, one step at a time (`step`) or over a whole log at once
//! (`run`, the fast path: one call, the GIL released, no Python object per step).
//!
//! Soundness is the library's: if x[0] ∈ bounds.x0 and every w, v, d, u lies in its bounds,
//! each returned `x_lower ≤ x[t] ≤ x_upper` (and the predictions likewise) holds exactly.

use crate::array::{checked_flags, checked_rows, flags_to_numpy, matrix, rows_to_numpy, to_numpy, vector, Rows};
use crate::error::IntoPyResult;
use crate::system::{Gain, System};
use boundwatch::interval::Intervals;
use boundwatch::observer::{self, ObserverOptions};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The fields of a step, in order: the state interval, the predicted state and output
/// intervals, the interval the measurement was predicted in, and the fault flags.
pub const FIELDS: [&str; 9] = [
    "x_lower",
    "x_upper",
    "x_pred_lower",
    "x_pred_upper",
    "y_pred_lower",
    "y_pred_upper",
    "y_lower",
    "y_upper",
    "faults",
];

/// A library step copied out of the observer's buffers: the one place that reads
/// `observer::Step`, so an API change of the library is adapted here only.
pub struct StepData {
    /// n, n, n, n, p, p, p, p values: the eight float fields of [`FIELDS`] back to back.
    pub values: Vec<f64>,
    pub faults: Vec<bool>,
}

/// Appends the step's float fields (in [`FIELDS`] order) to `out[0..8]` and its faults.
pub fn push_step(step: &observer::Step<'_>, out: &mut [Vec<f64>; 8], faults: &mut Vec<bool>) {
    let parts: [&[f64]; 8] = [
        step.x().lower(),
        step.x().upper(),
        step.x_pred().lower(),
        step.x_pred().upper(),
        step.y_pred().lower(),
        step.y_pred().upper(),
        step.y().lower(),
        step.y().upper(),
    ];
    for (buffer, part) in out.iter_mut().zip(parts) {
        buffer.extend_from_slice(part);
    }
    faults.extend_from_slice(step.faults());
}

/// Rebuilds a library step borrowing `data` (for the monitor's verdicts).
pub fn as_library_step(data: &StepData, n: usize, p: usize) -> boundwatch::Result<observer::Step<'_>> {
    let v = &data.values;
    let y = 4 * n;
    observer::Step::new(
        Intervals::new("step.x", &v[0..n], &v[n..2 * n])?,
        Intervals::new("step.x_pred", &v[2 * n..3 * n], &v[3 * n..y])?,
        Intervals::new("step.y_pred", &v[y..y + p], &v[y + p..y + 2 * p])?,
        Intervals::new("step.y", &v[y + 2 * p..y + 3 * p], &v[y + 3 * p..y + 4 * p])?,
        &data.faults,
    )
}

fn step_data(step: &observer::Step<'_>) -> StepData {
    let mut parts: [Vec<f64>; 8] = Default::default();
    let mut faults = Vec::new();
    push_step(step, &mut parts, &mut faults);
    StepData { values: parts.concat(), faults }
}

/// The interval observer of a system with a verified gain. Owns its buffers; each `step`
/// advances the time by one sampling period.
///
/// Pickles as its system, gain, `refine` and current state interval: the copy continues
/// exactly where the original stands (its gain verified again on unpickling).
#[pyclass(module = "boundwatch")]
pub struct Observer {
    inner: observer::Observer,
    system: Py<System>,
    gain: Py<Gain>,
    refine: Option<bool>,
    n: usize,
    p: usize,
    m: usize,
    u_lower: Vec<f64>,
    u_upper: Vec<f64>,
    /// Steps taken since construction or the last reset.
    steps: u64,
}

impl Observer {
    /// u bounds of a call: both given, only `u_lower` (u known exactly), or the system's.
    fn input(
        &self,
        u_lower: Option<&Bound<'_, PyAny>>,
        u_upper: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(Vec<f64>, Vec<f64>)> {
        match (u_lower, u_upper) {
            (None, None) => Ok((self.u_lower.clone(), self.u_upper.clone())),
            (Some(lo), None) => {
                let u = vector(lo, "u_lower", self.m)?;
                Ok((u.clone(), u))
            }
            (None, Some(_)) => Err(crate::error::invalid("u_upper", "given without u_lower")),
            (Some(lo), Some(hi)) => Ok((vector(lo, "u_lower", self.m)?, vector(hi, "u_upper", self.m)?)),
        }
    }

    /// T × m input bounds of `run`, like [`Observer::input`] with rows (or one row for all).
    fn input_rows(
        &self,
        rows: usize,
        u_lower: Option<&Bound<'_, PyAny>>,
        u_upper: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(Rows, Rows)> {
        let system = |v: &[f64]| Rows::repeated(v.to_vec(), rows);
        match (u_lower, u_upper) {
            (None, None) => Ok((system(&self.u_lower), system(&self.u_upper))),
            (Some(lo), None) => {
                let u = matrix(lo, "U_lower", Some(rows), self.m, true)?;
                let same = u.clone();
                Ok((u, same))
            }
            (None, Some(_)) => Err(crate::error::invalid("U_upper", "given without U_lower")),
            (Some(lo), Some(hi)) => {
                Ok((matrix(lo, "U_lower", Some(rows), self.m, true)?, matrix(hi, "U_upper", Some(rows), self.m, true)?))
            }
        }
    }
}

#[pymethods]
impl Observer {
    /// Builds the observer of `system` with `gain`. `refine` intersects the state interval
    /// with what each single-state measurement row implies (docs/method.md §7; sound, never wider);
    /// None keeps the system file's `[observer] refine_with_measurement` (off by default).
    #[new]
    #[pyo3(signature = (system, gain, refine = None))]
    fn new(system: &Bound<'_, System>, gain: &Bound<'_, Gain>, refine: Option<bool>) -> PyResult<Observer> {
        let spec = &system.get().spec;
        let mut options: ObserverOptions = spec.options;
        if let Some(r) = refine {
            options.refine_with_measurement = r;
        }
        let model = &spec.model;
        let verified = &gain.get().gain;
        Ok(Observer {
            inner: system.py().detach(|| observer::Observer::new(model, verified, options)).py()?,
            system: system.clone().unbind(),
            gain: gain.clone().unbind(),
            refine,
            n: model.n(),
            p: model.p(),
            m: model.m(),
            u_lower: model.bounds.u.lower.clone(),
            u_upper: model.bounds.u.upper.clone(),
            steps: 0,
        })
    }

    /// One step with the measurement y[t] (p) and u[t] ∈ [u_lower, u_upper] (m each): only
    /// `u_lower` means u is known exactly, neither means the system's u bounds. Returns a
    /// `Step`. Invalid input (shape, NaN/Inf, inverted bounds) raises and leaves the observer
    /// unchanged.
    #[pyo3(signature = (y, u_lower = None, u_upper = None))]
    fn step(
        &mut self,
        y: &Bound<'_, PyAny>,
        u_lower: Option<&Bound<'_, PyAny>>,
        u_upper: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Step> {
        let y = vector(y, "y", self.p)?;
        let (lo, hi) = self.input(u_lower, u_upper)?;
        let data = step_data(&self.inner.step(&y, &lo, &hi).py()?);
        self.steps += 1;
        Ok(Step { data, n: self.n, p: self.p })
    }

    /// One step without a measurement (a missing sample): sound, wider; flags no fault.
    #[pyo3(signature = (u_lower = None, u_upper = None))]
    fn step_without_measurement(
        &mut self,
        u_lower: Option<&Bound<'_, PyAny>>,
        u_upper: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Step> {
        let (lo, hi) = self.input(u_lower, u_upper)?;
        let data = step_data(&self.inner.step_without_measurement(&lo, &hi).py()?);
        self.steps += 1;
        Ok(Step { data, n: self.n, p: self.p })
    }

    /// All steps of a log at once: `Y` is T × p (one measurement per row), `U_lower` and
    /// `U_upper` T × m or m (the same for every row), with the defaults of `step`. Returns a
    /// `Run` of T-row arrays, equal to T calls of `step`, without per-step Python overhead and
    /// with the GIL released. A bad row raises an `InputError` naming it; the observer then
    /// keeps the state after the rows before it.
    #[pyo3(signature = (Y, U_lower = None, U_upper = None))]
    #[allow(non_snake_case)]
    fn run(
        &mut self,
        py: Python<'_>,
        Y: &Bound<'_, PyAny>,
        U_lower: Option<&Bound<'_, PyAny>>,
        U_upper: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Run> {
        let y = matrix(Y, "Y", None, self.p, false)?;
        let (lo, hi) = self.input_rows(y.rows, U_lower, U_upper)?;
        let (rows, n, p) = (y.rows, self.n, self.p);
        let (inner, taken) = (&mut self.inner, &mut self.steps);
        let (parts, faults) = py
            .detach(|| {
                let mut parts: [Vec<f64>; 8] =
                    std::array::from_fn(|k| Vec::with_capacity(rows * if k < 4 { n } else { p }));
                let mut faults = Vec::with_capacity(rows * p);
                for t in 0..rows {
                    let step = inner.step(y.row(t), lo.row(t), hi.row(t)).map_err(|e| match e {
                        boundwatch::Error::Invalid { at, problem } => {
                            boundwatch::Error::invalid(format!("row {t}: {at}"), problem)
                        }
                        other => other,
                    })?;
                    push_step(&step, &mut parts, &mut faults);
                    *taken += 1;
                }
                Ok::<_, boundwatch::Error>((parts, faults))
            })
            .py()?;
        Run::new(py, parts, faults, rows, n, p)
    }

    /// Back to t = 0: the state interval is bounds.x0.
    fn reset(&mut self) {
        self.inner.reset();
        self.steps = 0;
    }

    /// Number of steps since the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.steps
    }

    /// The current state interval `(lower, upper)` (before the next measurement).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let state = self.inner.state();
        (to_numpy(py, state.lower()), to_numpy(py, state.upper()))
    }

    fn __repr__(&self) -> String {
        let system = self.system.get();
        let name = system.label();
        let rho = self.gain.get().gain.rho().map(|r| format!("{r:.6}")).unwrap_or_else(|| "None".into());
        let refine = system.spec.options.refine_with_measurement;
        let refine = self.refine.unwrap_or(refine);
        format!(
            "Observer({name:?}, n={}, p={}, m={}, rho={rho}, refine={}, steps={})",
            self.n,
            self.p,
            self.m,
            if refine { "True" } else { "False" },
            self.steps
        )
    }

    /// Pickle support: the system, the gain, `refine`, the state interval and the step count.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.borrow();
        let state = me.inner.state();
        let rebuild = py.import("boundwatch")?.getattr("_observer_from_state")?;
        let args = (
            me.system.clone_ref(py),
            me.gain.clone_ref(py),
            me.refine,
            to_numpy(py, state.lower()),
            to_numpy(py, state.upper()),
            me.steps,
        )
            .into_pyobject(py)?;
        Ok((rebuild, args))
    }
}

/// Rebuilds a pickled [`Observer`]: a new observer of the system with the gain, moved to the
/// pickled state interval (`InputError` for a wrong length, non-finite or inverted bounds).
#[pyfunction]
pub fn _observer_from_state(
    system: &Bound<'_, System>,
    gain: &Bound<'_, Gain>,
    refine: Option<bool>,
    lower: &Bound<'_, PyAny>,
    upper: &Bound<'_, PyAny>,
    steps: u64,
) -> PyResult<Observer> {
    let mut observer = Observer::new(system, gain, refine)?;
    let lower = vector(lower, "state lower", observer.n)?;
    let upper = vector(upper, "state upper", observer.n)?;
    observer.inner.set_state(&lower, &upper).py()?;
    observer.steps = steps;
    Ok(observer)
}

/// What one observer step reports (arrays of n states or p outputs): `x_lower`, `x_upper`
/// (x[t]), `x_pred_lower`, `x_pred_upper` (x[t+1]), `y_pred_lower`, `y_pred_upper` (y[t+1]),
/// `y_lower`, `y_upper` (where y[t] was predicted to lie) and `faults` (bool: the measurement
/// of channel i lies outside that interval, a certain fault). Each attribute access returns a
/// new array.
#[pyclass(frozen, module = "boundwatch")]
pub struct Step {
    pub(crate) data: StepData,
    pub(crate) n: usize,
    pub(crate) p: usize,
}

impl Step {
    fn field(&self, k: usize) -> &[f64] {
        let (n, p) = (self.n, self.p);
        let start = if k < 4 { k * n } else { 4 * n + (k - 4) * p };
        let len = if k < 4 { n } else { p };
        &self.data.values[start..start + len]
    }
}

#[pymethods]
impl Step {
    /// The field names, in order (as a named tuple's `_fields`).
    #[classattr]
    fn _fields(py: Python<'_>) -> PyResult<Py<PyTuple>> {
        Ok(PyTuple::new(py, FIELDS)?.unbind())
    }
    #[getter]
    fn x_lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(0))
    }
    #[getter]
    fn x_upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(1))
    }
    #[getter]
    fn x_pred_lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(2))
    }
    #[getter]
    fn x_pred_upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(3))
    }
    #[getter]
    fn y_pred_lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(4))
    }
    #[getter]
    fn y_pred_upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(5))
    }
    #[getter]
    fn y_lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(6))
    }
    #[getter]
    fn y_upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_numpy(py, self.field(7))
    }
    #[getter]
    fn faults<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.data.faults)
    }
    /// The fields as a dict of arrays.
    fn _asdict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        fields_dict(slf.as_any())
    }
    fn __repr__(&self) -> String {
        format!("Step(x_lower={:?}, x_upper={:?}, faults={:?})", self.field(0), self.field(1), self.data.faults)
    }
    /// Pickle support: n, p, the float fields back to back and the faults.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let rebuild = py.import("boundwatch")?.getattr("_step_from_fields")?;
        let args = (me.n, me.p, to_numpy(py, &me.data.values), PyArray1::from_slice(py, &me.data.faults));
        Ok((rebuild, args.into_pyobject(py)?))
    }
}

/// Rebuilds a pickled [`Step`], checking the lengths against n and p.
#[pyfunction]
pub fn _step_from_fields(n: usize, p: usize, values: &Bound<'_, PyAny>, faults: Vec<bool>) -> PyResult<Step> {
    let values = vector(values, "values", 4 * n + 4 * p)?;
    if faults.len() != p {
        return Err(crate::error::invalid("faults", format!("has {} entries, expected {p}", faults.len())));
    }
    let data = StepData { values, faults };
    // the same checks as a step the monitor evaluates (finite, ordered bounds)
    as_library_step(&data, n, p).py()?;
    Ok(Step { data, n, p })
}

fn fields_dict<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(obj.py());
    for name in FIELDS {
        dict.set_item(name, obj.getattr(name)?)?;
    }
    Ok(dict)
}

/// The result of `Observer.run`: the `Step` fields over T steps, as T × n (state) and T × p
/// (output) arrays; row t is what the t-th `step` would have returned.
#[pyclass(frozen, module = "boundwatch")]
pub struct Run {
    #[pyo3(get)]
    x_lower: Py<PyArray2<f64>>,
    #[pyo3(get)]
    x_upper: Py<PyArray2<f64>>,
    #[pyo3(get)]
    x_pred_lower: Py<PyArray2<f64>>,
    #[pyo3(get)]
    x_pred_upper: Py<PyArray2<f64>>,
    #[pyo3(get)]
    y_pred_lower: Py<PyArray2<f64>>,
    #[pyo3(get)]
    y_pred_upper: Py<PyArray2<f64>>,
    #[pyo3(get)]
    y_lower: Py<PyArray2<f64>>,
    #[pyo3(get)]
    y_upper: Py<PyArray2<f64>>,
    #[pyo3(get)]
    faults: Py<PyArray2<bool>>,
}

impl Run {
    fn new(py: Python<'_>, parts: [Vec<f64>; 8], faults: Vec<bool>, rows: usize, n: usize, p: usize) -> PyResult<Run> {
        let [xl, xu, xpl, xpu, ypl, ypu, yl, yu] = parts;
        Ok(Run {
            x_lower: rows_to_numpy(py, xl, rows, n)?,
            x_upper: rows_to_numpy(py, xu, rows, n)?,
            x_pred_lower: rows_to_numpy(py, xpl, rows, n)?,
            x_pred_upper: rows_to_numpy(py, xpu, rows, n)?,
            y_pred_lower: rows_to_numpy(py, ypl, rows, p)?,
            y_pred_upper: rows_to_numpy(py, ypu, rows, p)?,
            y_lower: rows_to_numpy(py, yl, rows, p)?,
            y_upper: rows_to_numpy(py, yu, rows, p)?,
            faults: flags_to_numpy(py, faults, rows, p)?,
        })
    }
}

#[pymethods]
impl Run {
    #[classattr]
    fn _fields(py: Python<'_>) -> PyResult<Py<PyTuple>> {
        Ok(PyTuple::new(py, FIELDS)?.unbind())
    }
    /// Number of steps T.
    fn __len__(&self, py: Python<'_>) -> usize {
        use numpy::PyUntypedArrayMethods;
        self.x_lower.bind(py).shape()[0]
    }
    /// The fields as a dict of arrays.
    fn _asdict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        fields_dict(slf.as_any())
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        use numpy::PyUntypedArrayMethods;
        let n = self.x_lower.bind(py).shape()[1];
        let faults = self.faults.bind(py);
        let p = faults.shape()[1];
        // the flags are counted unless Rust code holds the array mutably (never, in this package)
        let flagged = match faults.try_readonly() {
            Ok(view) => view.as_array().iter().filter(|f| **f).count().to_string(),
            Err(_) => "?".into(),
        };
        format!("Run(steps={}, n={n}, p={p}, faults={flagged})", self.__len__(py))
    }
    /// Pickle support: the nine arrays as they are.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let r = slf.get();
        let rebuild = py.import("boundwatch")?.getattr("_run_from_fields")?;
        let mut items: Vec<Bound<'py, PyAny>> = [
            &r.x_lower,
            &r.x_upper,
            &r.x_pred_lower,
            &r.x_pred_upper,
            &r.y_pred_lower,
            &r.y_pred_upper,
            &r.y_lower,
            &r.y_upper,
        ]
        .iter()
        .map(|a| a.bind(py).clone().into_any())
        .collect();
        items.push(r.faults.bind(py).clone().into_any());
        Ok((rebuild, PyTuple::new(py, items)?))
    }
}

/// Rebuilds a pickled [`Run`], checking every array's dtype and shape (T × n states, T × p
/// outputs).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _run_from_fields(
    x_lower: &Bound<'_, PyAny>,
    x_upper: &Bound<'_, PyAny>,
    x_pred_lower: &Bound<'_, PyAny>,
    x_pred_upper: &Bound<'_, PyAny>,
    y_pred_lower: &Bound<'_, PyAny>,
    y_pred_upper: &Bound<'_, PyAny>,
    y_lower: &Bound<'_, PyAny>,
    y_upper: &Bound<'_, PyAny>,
    faults: &Bound<'_, PyAny>,
) -> PyResult<Run> {
    use numpy::PyUntypedArrayMethods;
    let rows = x_lower
        .cast::<numpy::PyUntypedArray>()
        .map_err(|_| crate::error::invalid("x_lower", "expected a 2-D float64 array"))?
        .shape()
        .first()
        .copied()
        .unwrap_or(0);
    let (x_lower, n) = checked_rows(x_lower, "x_lower", rows, None)?;
    let (y_pred_lower, p) = checked_rows(y_pred_lower, "y_pred_lower", rows, None)?;
    let state = |a: &Bound<'_, PyAny>, name: &str| checked_rows(a, name, rows, Some(n)).map(|r| r.0);
    let output = |a: &Bound<'_, PyAny>, name: &str| checked_rows(a, name, rows, Some(p)).map(|r| r.0);
    Ok(Run {
        x_lower,
        x_upper: state(x_upper, "x_upper")?,
        x_pred_lower: state(x_pred_lower, "x_pred_lower")?,
        x_pred_upper: state(x_pred_upper, "x_pred_upper")?,
        y_pred_lower,
        y_pred_upper: output(y_pred_upper, "y_pred_upper")?,
        y_lower: output(y_lower, "y_lower")?,
        y_upper: output(y_upper, "y_upper")?,
        faults: checked_flags(faults, "faults", rows, p)?,
    })
}
