//! `System` (a validated system file), `Gain` (a verified observer gain) and `Simulation`.

use crate::array::{checked_rows, matrix_to_numpy, rows_to_numpy, to_numpy, vector};
use crate::error::{invalid, IntoPyResult};
use crate::network::{network_from, Network, NetworkArg};
use boundwatch::config::SystemFile;
use boundwatch::design::{self, GainReport};
use boundwatch::io::{parse_json_network, to_json};
use numpy::{PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;
use std::sync::Arc;

/// A plant with its network, bounds, design method and safety constraints, read from a system
/// file (TOML, documented in docs/system-file.md) and validated once; immutable afterwards.
///
/// Pickles as its TOML text with the network it uses embedded, so a worker process (or a
/// cluster node) rebuilds exactly the same system without reading files.
#[pyclass(frozen, module = "boundwatch")]
pub struct System {
    pub(crate) spec: Arc<SystemFile>,
    /// The file text and the name errors use: the pickled form, with the network.
    text: String,
    shown: String,
}

impl System {
    fn from_spec(spec: SystemFile, text: String, shown: String) -> System {
        System { spec: Arc::new(spec), text, shown }
    }

    /// The file's `name`, or where it came from when it has none.
    pub(crate) fn label(&self) -> &str {
        if self.spec.name.is_empty() {
            &self.shown
        } else {
            &self.spec.name
        }
    }
}

#[pymethods]
impl System {
    /// Reads a system file; `network` (a path or a `Network`) replaces its `network.file`.
    /// Raises `OSError` for unreadable files and `InputError` (a `ValueError`) naming the file
    /// and key for invalid content.
    #[staticmethod]
    #[pyo3(signature = (path, network = None))]
    fn load(py: Python<'_>, path: PathBuf, network: Option<&Bound<'_, PyAny>>) -> PyResult<System> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| boundwatch::Error::io(&shown, e)).py()?;
        let spec = match network {
            None => py.detach(|| SystemFile::load(&path, None)).py()?,
            Some(net) => match network_from(net)? {
                NetworkArg::Path(p) => py.detach(|| SystemFile::load(&path, Some(&p))).py()?,
                NetworkArg::Loaded(n) => py.detach(|| SystemFile::from_parts(&text, &shown, n)).py()?,
            },
        };
        Ok(System::from_spec(spec, text, shown))
    }

    /// Parses system-file text; a relative `network.file` resolves against `base_dir` (None: the
    /// current directory), and `network` (a path or a `Network`) replaces it.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None, network = None))]
    fn from_toml(
        py: Python<'_>,
        text: String,
        base_dir: Option<PathBuf>,
        network: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<System> {
        let base_dir = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let shown = "system file".to_string();
        let network = network.map(network_from).transpose()?;
        let spec = py
            .detach(|| match network {
                None => SystemFile::from_toml_str(&text, &base_dir),
                Some(NetworkArg::Path(p)) => {
                    let net = boundwatch::io::load_network(&base_dir.join(p))?;
                    SystemFile::from_parts(&text, &shown, net)
                }
                Some(NetworkArg::Loaded(n)) => SystemFile::from_parts(&text, &shown, n),
            })
            .py()?;
        Ok(System::from_spec(spec, text, shown))
    }

    /// The file's `name`.
    #[getter]
    fn name(&self) -> &str {
        &self.spec.name
    }
    /// Number of states n.
    #[getter]
    fn n(&self) -> usize {
        self.spec.model.n()
    }
    /// Number of measured outputs p.
    #[getter]
    fn p(&self) -> usize {
        self.spec.model.p()
    }
    /// Number of known inputs m (the `u` the network reads besides y).
    #[getter]
    fn m(&self) -> usize {
        self.spec.model.m()
    }
    /// Sampling period in seconds.
    #[getter]
    fn ts(&self) -> f64 {
        self.spec.model.ts
    }
    /// State names (x1, x2, … when the file gives none).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.spec.state_names.clone()
    }
    /// Output names (y1, y2, … when the file gives none).
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.spec.output_names.clone()
    }
    /// Names of the safety constraints, in file order.
    #[getter]
    fn constraint_names(&self) -> Vec<String> {
        self.spec.safety.iter().map(|c| c.name.clone()).collect()
    }
    /// The discrete state matrix A (n × n).
    #[getter(A)]
    fn a(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix_to_numpy(py, &self.spec.model.a)
    }
    /// The output matrix C (p × n).
    #[getter(C)]
    fn c(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix_to_numpy(py, &self.spec.model.c)
    }
    /// The matrix E of the exogenous disturbance d (n × q).
    #[getter(E)]
    fn e(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix_to_numpy(py, &self.spec.model.e)
    }
    /// The matrix B through which the network's (clipped) output enters the state.
    #[getter(B)]
    fn b(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix_to_numpy(py, &self.spec.model.coupling.b)
    }
    /// The bounds of Assumption 1 as `{"x0" | "u" | "w" | "v" | "d": (lower, upper)}`.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = &self.spec.model.bounds;
        let dict = PyDict::new(py);
        for (key, bx) in [("x0", &b.x0), ("u", &b.u), ("w", &b.w), ("v", &b.v), ("d", &b.d)] {
            dict.set_item(key, (to_numpy(py, &bx.lower), to_numpy(py, &bx.upper)))?;
        }
        Ok(dict)
    }
    /// The network the system uses.
    #[getter]
    fn network(&self) -> Network {
        Network::new(self.spec.model.coupling.network.clone())
    }

    /// Designs the observer gain with the file's `[design]` method (Theorem 4 by default) and
    /// verifies it (Ao = A − LC ≥ 0, ρ(|Ao|) < 1). Raises `DesignError` when it cannot.
    fn design(slf: &Bound<'_, Self>) -> PyResult<Gain> {
        let spec = slf.get().spec.clone();
        let gain = slf.py().detach(|| design::design(&spec.model, &spec.design)).py()?;
        Ok(Gain { gain: Arc::new(gain), system: slf.clone().unbind() })
    }

    /// The true next state x⁺ = A x + B clip(f(z)) + E d + w, z from the measured y and the
    /// input u (plain floating point: for simulating the truth, not a bound). `d` and `w`
    /// default to zero.
    #[pyo3(signature = (x, y, u = None, d = None, w = None))]
    fn next_state<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        d: Option<&Bound<'py, PyAny>>,
        w: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let model = &self.spec.model;
        let (n, p, m, q) = (model.n(), model.p(), model.m(), model.e.ncols());
        let or_zero = |arg: Option<&Bound<'py, PyAny>>, name: &str, len: usize| match arg {
            Some(a) => vector(a, name, len),
            None => Ok(vec![0.0; len]),
        };
        let x = vector(x, "x", n)?;
        let y = vector(y, "y", p)?;
        let u = match u {
            Some(u) => vector(u, "u", m)?,
            None if model.bounds.u.lower == model.bounds.u.upper => model.bounds.u.lower.clone(),
            None => return Err(invalid("u", "is required: the system's u is not known exactly")),
        };
        let d = or_zero(d, "d", q)?;
        let w = or_zero(w, "w", n)?;
        Ok(to_numpy(py, &boundwatch::scenario::next_state(model, &x, &y, &u, &d, &w)))
    }

    /// Runs the file's `[simulation]`: the true plant driven by its signals for `steps` steps
    /// (default: the file's), the observer with `gain` (default: designed) and the open-loop
    /// comparison beside it, every step checked for containment.
    #[pyo3(signature = (steps = None, gain = None))]
    fn simulate(&self, py: Python<'_>, steps: Option<usize>, gain: Option<&Gain>) -> PyResult<Simulation> {
        let spec = self.spec.clone();
        let Some(sim_spec) = spec.simulation.clone() else {
            return Err(invalid(&self.shown, "has no [simulation] section"));
        };
        let steps = steps.unwrap_or(sim_spec.steps);
        let given = gain.map(|g| g.gain.clone());
        let (n, p) = (spec.model.n(), spec.model.p());
        let flat = py
            .detach(|| {
                let gain = match given {
                    Some(g) => g,
                    None => Arc::new(design::design(&spec.model, &spec.design)?),
                };
                let sim = boundwatch::scenario::simulate(&spec.model, &gain, spec.options, &sim_spec, steps)?;
                Ok::<_, boundwatch::Error>(FlatSimulation::from(sim))
            })
            .py()?;
        Simulation::new(py, flat, n, p)
    }

    fn __repr__(&self) -> String {
        let method = match &self.spec.design {
            design::DesignMethod::Hinf(_) => "hinf",
            design::DesignMethod::Lp(_) => "lp",
            design::DesignMethod::Fixed(_) => "fixed",
        };
        format!(
            "System({:?}, n={}, p={}, m={}, ts={}, network={}, design={method:?}, constraints={})",
            self.label(),
            self.n(),
            self.p(),
            self.m(),
            self.ts(),
            crate::network::shape_text(&self.spec.model.coupling.network),
            self.spec.safety.len()
        )
    }

    /// Pickle support: the TOML text, its name and the network as JSON (exact round trip).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let rebuild = py.import("boundwatch")?.getattr("_system_from_parts")?;
        let args = PyTuple::new(py, [me.text.clone(), me.shown.clone(), to_json(&me.spec.model.coupling.network)])?;
        Ok((rebuild, args))
    }
}

/// Rebuilds a pickled [`System`] (the file text is validated again, like `System.from_toml`).
#[pyfunction]
pub fn _system_from_parts(py: Python<'_>, text: String, shown: String, network_json: String) -> PyResult<System> {
    let spec = py
        .detach(|| {
            let network = parse_json_network(&network_json, &format!("{shown} (pickled network)"))?;
            SystemFile::from_parts(&text, &shown, network)
        })
        .py()?;
    Ok(System::from_spec(spec, text, shown))
}

/// A verified observer gain L with its certificate, bound to the system it was verified for.
/// Built only by `System.design()`, `Gain.verify(system, L)`,
/// `Gain.from_certificate(system, certificate)` or unpickling (which verifies L again), and
/// refused (`ValueError`) by `Observer`, `Runtime` and `System.simulate` for another system
/// (other A, C or network coupling), so the observer never runs on an unchecked gain.
#[pyclass(frozen, module = "boundwatch")]
pub struct Gain {
    pub(crate) gain: Arc<design::Gain>,
    /// The system the gain was verified for (the pickled form carries it).
    system: Py<System>,
}

/// Where a pickled gain's certificate is named in errors.
const PICKLED_GAIN: &str = "pickled gain";

#[pymethods]
impl Gain {
    /// Verifies a given gain matrix L (n × p) for `system`, like a designed one.
    #[staticmethod]
    fn verify(system: &Bound<'_, System>, matrix: &Bound<'_, PyAny>) -> PyResult<Gain> {
        let model = &system.get().spec.model;
        let rows = crate::array::matrix(matrix, "matrix", Some(model.n()), model.p(), false)?;
        let l = nalgebra::DMatrix::from_row_slice(rows.rows, rows.cols, &rows.values);
        let gain = system.py().detach(|| design::Gain::verify(model, l)).py()?;
        Ok(Gain { gain: Arc::new(gain), system: system.clone().unbind() })
    }

    /// The system the gain was designed or verified for.
    #[getter]
    fn system(&self, py: Python<'_>) -> Py<System> {
        self.system.clone_ref(py)
    }

    /// The gain of a `certificate` (the dict or its JSON text, as `Gain.certificate` and
    /// `boundwatch design --json` give it) for `system`: refused (`ValueError`) when the
    /// certificate's `model` fingerprint is another system's; L is verified anew.
    #[staticmethod]
    fn from_certificate(system: &Bound<'_, System>, certificate: &Bound<'_, PyAny>) -> PyResult<Gain> {
        let py = system.py();
        let text: String = match certificate.extract::<String>() {
            Ok(text) => text,
            Err(_) => py.import("json")?.call_method1("dumps", (certificate,))?.extract()?,
        };
        let report: GainReport = serde_json::from_str(&text)
            .map_err(|e| invalid("certificate", format!("is not a gain certificate: {e}")))?;
        let model = &system.get().spec.model;
        let gain = py.detach(|| design::Gain::from_report(model, &report)).py()?;
        Ok(Gain { gain: Arc::new(gain), system: system.clone().unbind() })
    }

    /// The gain L (n × p).
    #[getter]
    fn matrix(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix_to_numpy(py, self.gain.l())
    }
    /// Ao = A − L C as computed (n × n).
    #[getter]
    fn ao(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix_to_numpy(py, self.gain.ao())
    }
    /// ρ of Theorem 4 (H∞ gain ≤ √ρ), or None for a gain that did not come from it.
    #[getter]
    fn rho(&self) -> Option<f64> {
        self.gain.rho()
    }
    /// Spectral radius of |Ao| (< 1: the interval widths stay bounded).
    #[getter]
    fn spectral_radius(&self) -> f64 {
        self.gain.spectral_radius()
    }
    /// What the design and verification established, as the dict `boundwatch design --json`
    /// prints (`gain`, `ao`, `rho`, `hinf_gain`, `spectral_radius`, `coupled_spectral_radius`,
    /// `min_ao`, the solver's outcome, …).
    #[getter]
    fn certificate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        // the CLI's own serialisation, so both always carry the same keys and float bits
        let text =
            serde_json::to_string(&GainReport::from(&*self.gain)).map_err(|e| invalid("certificate", e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    fn __repr__(&self) -> String {
        let g = &self.gain;
        let rho = g.rho().map(|r| format!("{r:.6}")).unwrap_or_else(|| "None".into());
        let method = g.solve().map(|s| s.method.as_str()).unwrap_or("fixed");
        format!(
            "Gain({}×{}, method={method:?}, rho={rho}, spectral_radius={:.4e}, hinf_gain={:.6})",
            g.l().nrows(),
            g.l().ncols(),
            g.spectral_radius(),
            g.hinf_gain()
        )
    }

    /// Pickle support: the system and the certificate (the JSON of `boundwatch design
    /// --json`). Unpickling verifies the certificate's L again for that system, so an
    /// unpickled gain is checked exactly like a designed one; ρ, γ and the solver's record
    /// are carried over as they were.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let report =
            serde_json::to_string(&GainReport::from(&*me.gain)).map_err(|e| invalid(PICKLED_GAIN, e.to_string()))?;
        let rebuild = py.import("boundwatch")?.getattr("_gain_from_parts")?;
        let args = PyTuple::new(
            py,
            [me.system.clone_ref(py).into_any().into_bound(py), report.into_pyobject(py)?.into_any()],
        )?;
        Ok((rebuild, args))
    }
}

/// Rebuilds a pickled [`Gain`] through `Gain::from_report`: the certificate's model
/// fingerprint must be `system`'s, L is verified again for it (`DesignError` when it does not
/// verify), and the design's ρ, γ and solver record are carried over.
#[pyfunction]
pub fn _gain_from_parts(system: &Bound<'_, System>, certificate: &str) -> PyResult<Gain> {
    let report: GainReport = serde_json::from_str(certificate)
        .map_err(|e| invalid(PICKLED_GAIN, format!("is not a gain certificate ({e})")))?;
    let model = &system.get().spec.model;
    let (n, p) = (model.n(), model.p());
    if report.gain.len() != n || report.gain.iter().any(|row| row.len() != p) {
        return Err(invalid(PICKLED_GAIN, format!("must be {n}×{p} (states × outputs) for its system")));
    }
    let gain = system.py().detach(|| design::Gain::from_report(model, &report)).py()?;
    Ok(Gain { gain: Arc::new(gain), system: system.clone().unbind() })
}

/// The outcome of `System.simulate`: time series (T rows) and the containment counts.
#[pyclass(frozen, module = "boundwatch")]
pub struct Simulation {
    /// Time in seconds (T).
    #[pyo3(get)]
    time: Py<PyArray1<f64>>,
    /// True state (T × n).
    #[pyo3(get)]
    truth: Py<PyArray2<f64>>,
    /// Measured output (T × p).
    #[pyo3(get)]
    measured: Py<PyArray2<f64>>,
    /// Observer interval (T × n).
    #[pyo3(get)]
    lower: Py<PyArray2<f64>>,
    #[pyo3(get)]
    upper: Py<PyArray2<f64>>,
    /// Open-loop interval (L = 0, no measurement) (T × n).
    #[pyo3(get)]
    open_lower: Py<PyArray2<f64>>,
    #[pyo3(get)]
    open_upper: Py<PyArray2<f64>>,
    /// Steps × states where the truth left the observer interval (0 when sound).
    #[pyo3(get)]
    violations: usize,
    /// The same for the open-loop interval.
    #[pyo3(get)]
    open_violations: usize,
    /// Mean observer width over steps and states.
    #[pyo3(get)]
    mean_width: f64,
    /// Mean observer width / mean open-loop width.
    #[pyo3(get)]
    mean_width_ratio: f64,
}

/// A simulation's series flattened row-major (built without the GIL, handed to numpy
/// without a copy).
struct FlatSimulation {
    time: Vec<f64>,
    series: [Vec<f64>; 6],
    violations: usize,
    open_violations: usize,
    mean_width: f64,
    mean_width_ratio: f64,
}

impl From<boundwatch::scenario::Simulation> for FlatSimulation {
    fn from(sim: boundwatch::scenario::Simulation) -> Self {
        let tr = sim.trace;
        FlatSimulation {
            time: tr.time,
            series: [tr.truth, tr.measured, tr.lower, tr.upper, tr.open_lower, tr.open_upper].map(|rows| rows.concat()),
            violations: sim.violations,
            open_violations: sim.open_violations,
            mean_width: sim.mean_width,
            mean_width_ratio: sim.mean_width_ratio,
        }
    }
}

impl Simulation {
    fn new(py: Python<'_>, sim: FlatSimulation, n: usize, p: usize) -> PyResult<Simulation> {
        let t = sim.time.len();
        let [truth, measured, lower, upper, open_lower, open_upper] = sim.series;
        Ok(Simulation {
            time: PyArray1::from_vec(py, sim.time).unbind(),
            truth: rows_to_numpy(py, truth, t, n)?,
            measured: rows_to_numpy(py, measured, t, p)?,
            lower: rows_to_numpy(py, lower, t, n)?,
            upper: rows_to_numpy(py, upper, t, n)?,
            open_lower: rows_to_numpy(py, open_lower, t, n)?,
            open_upper: rows_to_numpy(py, open_upper, t, n)?,
            violations: sim.violations,
            open_violations: sim.open_violations,
            mean_width: sim.mean_width,
            mean_width_ratio: sim.mean_width_ratio,
        })
    }
}

#[pymethods]
impl Simulation {
    fn __repr__(&self, py: Python<'_>) -> String {
        let shape = self.truth.bind(py).shape();
        format!(
            "Simulation(steps={}, n={}, violations={}, open_violations={}, mean_width={:.6}, mean_width_ratio={:.6})",
            shape[0], shape[1], self.violations, self.open_violations, self.mean_width, self.mean_width_ratio
        )
    }

    /// Pickle support: the arrays and counts as they are.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let rebuild = py.import("boundwatch")?.getattr("_simulation_from_fields")?;
        let mut items: Vec<Bound<'py, PyAny>> = vec![s.time.bind(py).clone().into_any()];
        for array in [&s.truth, &s.measured, &s.lower, &s.upper, &s.open_lower, &s.open_upper] {
            items.push(array.bind(py).clone().into_any());
        }
        items.push(s.violations.into_pyobject(py)?.into_any());
        items.push(s.open_violations.into_pyobject(py)?.into_any());
        items.push(s.mean_width.into_pyobject(py)?.into_any());
        items.push(s.mean_width_ratio.into_pyobject(py)?.into_any());
        Ok((rebuild, PyTuple::new(py, items)?))
    }
}

/// Rebuilds a pickled [`Simulation`], checking every array's dtype and shape.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _simulation_from_fields(
    time: &Bound<'_, PyAny>,
    truth: &Bound<'_, PyAny>,
    measured: &Bound<'_, PyAny>,
    lower: &Bound<'_, PyAny>,
    upper: &Bound<'_, PyAny>,
    open_lower: &Bound<'_, PyAny>,
    open_upper: &Bound<'_, PyAny>,
    violations: usize,
    open_violations: usize,
    mean_width: f64,
    mean_width_ratio: f64,
) -> PyResult<Simulation> {
    let time = time.cast::<PyArray1<f64>>().map_err(|_| invalid("time", "expected a float64 vector"))?;
    let t = time.len();
    let (truth, n) = checked_rows(truth, "truth", t, None)?;
    let (measured, _) = checked_rows(measured, "measured", t, None)?;
    Ok(Simulation {
        time: time.clone().unbind(),
        truth,
        measured,
        lower: checked_rows(lower, "lower", t, Some(n))?.0,
        upper: checked_rows(upper, "upper", t, Some(n))?.0,
        open_lower: checked_rows(open_lower, "open_lower", t, Some(n))?.0,
        open_upper: checked_rows(open_upper, "open_upper", t, Some(n))?.0,
        violations,
        open_violations,
        mean_width,
        mean_width_ratio,
    })
}
