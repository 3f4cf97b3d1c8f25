//! `Network`, `load_network` (a path, or ONNX bytes from `torch.onnx.export`) and `bounds`.

use crate::array::{matrix, rows_to_numpy, to_numpy, vector};
use crate::error::{invalid, IntoPyResult};
use boundwatch::bounds::{compute_bounds, BoundMethod};
use boundwatch::io::{parse_json_network, parse_nnet, parse_onnx, to_json};
use boundwatch::network::Precision;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyTuple};
use std::path::PathBuf;

/// A dense feed-forward network with monotone activations (from JSON, ONNX or NNet).
/// Pickles as its JSON form (an exact round trip of every weight).
#[pyclass(frozen, module = "boundwatch")]
pub struct Network {
    pub(crate) network: boundwatch::network::Network,
}

impl Network {
    pub fn new(network: boundwatch::network::Network) -> Network {
        Network { network }
    }
}

#[pymethods]
impl Network {
    /// Number of inputs.
    #[getter]
    fn inputs(&self) -> usize {
        self.network.inputs()
    }
    /// Number of outputs.
    #[getter]
    fn outputs(&self) -> usize {
        self.network.outputs()
    }
    /// `(inputs, outputs, activation name)` of each layer.
    #[getter]
    fn layers(&self) -> Vec<(usize, usize, &'static str)> {
        self.network.layers().iter().map(|l| (l.inputs, l.outputs, l.activation.name())).collect()
    }
    /// The network's value at the point `z` (plain floating point, not a bound).
    fn eval<'py>(&self, py: Python<'py>, z: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let z = vector(z, "z", self.network.inputs())?;
        boundwatch::check::check_finite("z", &z).py()?;
        let network = &self.network;
        Ok(to_numpy(py, &py.detach(|| network.eval(&z))))
    }
    /// Sound output bounds over the box [lower, upper]; see `boundwatch.bounds`.
    #[pyo3(signature = (lower, upper, method = "ibp", precision = "f64"))]
    fn bounds<'py>(
        slf: &Bound<'py, Self>,
        lower: &Bound<'py, PyAny>,
        upper: &Bound<'py, PyAny>,
        method: &str,
        precision: &str,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        bounds(slf, lower, upper, method, precision)
    }
    /// The network in the project's JSON format.
    fn to_json(&self) -> String {
        to_json(&self.network)
    }
    fn __repr__(&self) -> String {
        let activations: Vec<&str> = self.network.layers().iter().map(|l| l.activation.name()).collect();
        format!("Network({}, activations={activations:?})", shape_text(&self.network))
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let rebuild = py.import("boundwatch")?.getattr("_network_from_json")?;
        Ok((rebuild, PyTuple::new(py, [to_json(&slf.get().network)])?))
    }
}

/// The layer widths of a network, input first ("5-20-1").
pub fn shape_text(network: &boundwatch::network::Network) -> String {
    let widths: Vec<String> = std::iter::once(network.inputs())
        .chain(network.layers().iter().map(|l| l.outputs))
        .map(|w| w.to_string())
        .collect();
    widths.join("-")
}

/// Rebuilds a pickled [`Network`].
#[pyfunction]
pub fn _network_from_json(text: &str) -> PyResult<Network> {
    Ok(Network::new(parse_json_network(text, "pickled network").py()?))
}

/// What a `network=` argument named: a file, or a network already loaded.
pub enum NetworkArg {
    Path(PathBuf),
    Loaded(boundwatch::network::Network),
}

/// The bytes of a bytes-like object or of a binary stream (`BytesIO`: its whole value).
fn bytes_of(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<u8>>> {
    if let Ok(b) = obj.cast::<PyBytes>() {
        return Ok(Some(b.as_bytes().to_vec()));
    }
    if let Ok(b) = obj.cast::<PyByteArray>() {
        return Ok(Some(b.to_vec()));
    }
    if obj.hasattr("getvalue")? {
        return bytes_of(&obj.call_method0("getvalue")?);
    }
    if obj.hasattr("read")? {
        return bytes_of(&obj.call_method0("read")?);
    }
    if let Ok(view) = obj.call_method0("tobytes") {
        // memoryview, numpy uint8 buffers
        return bytes_of(&view);
    }
    Ok(None)
}

/// Reads a `network=` argument: a `Network`, a path (str / os.PathLike), or ONNX bytes.
pub fn network_from(obj: &Bound<'_, PyAny>) -> PyResult<NetworkArg> {
    if let Ok(net) = obj.cast::<Network>() {
        return Ok(NetworkArg::Loaded(net.get().network.clone()));
    }
    if let Ok(path) = obj.extract::<PathBuf>() {
        return Ok(NetworkArg::Path(path));
    }
    match bytes_of(obj)? {
        Some(bytes) => Ok(NetworkArg::Loaded(parse_onnx(&bytes, "network bytes").py()?)),
        None => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "network: expected a path, ONNX bytes or a Network, got {}",
            obj.get_type().name()?
        ))),
    }
}

/// Loads a network from a path (format by extension: .json, .onnx, .nnet) or from bytes
/// (`bytes`, `bytearray`, `memoryview`, a `BytesIO` such as `torch.onnx.export` writes, or a
/// binary file object), whose format is `format` ("onnx" by default, or "json", "nnet").
/// Raises `OSError` for an unreadable file and `InputError` (a `ValueError`) naming the source
/// and the problem for invalid content.
#[pyfunction]
#[pyo3(signature = (source, format = None))]
pub fn load_network(py: Python<'_>, source: &Bound<'_, PyAny>, format: Option<&str>) -> PyResult<Network> {
    if let Ok(path) = source.extract::<PathBuf>() {
        if format.is_some() {
            return Err(invalid("format", "is only used with bytes (a path's extension names its format)"));
        }
        return Ok(Network::new(py.detach(|| boundwatch::io::load_network(&path)).py()?));
    }
    let Some(bytes) = bytes_of(source)? else {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "source: expected a path or bytes, got {}",
            source.get_type().name()?
        )));
    };
    let format = format.map(str::to_ascii_lowercase);
    let network = py.detach(|| {
        let text = || {
            std::str::from_utf8(&bytes)
                .map_err(|_| boundwatch::check::InputError::invalid("source", "is not UTF-8 text"))
        };
        match format.as_deref() {
            None | Some("onnx") => parse_onnx(&bytes, "network bytes"),
            Some("json") => parse_json_network(text()?, "network bytes"),
            Some("nnet") => parse_nnet(text()?, "network bytes"),
            Some(other) => Err(boundwatch::check::InputError::invalid(
                "format",
                format!("unknown network format '{other}' (known: onnx, json, nnet)"),
            )),
        }
    });
    Ok(Network::new(network.py()?))
}

/// Sound output bounds of `network` over the input box [lower, upper] (auto_LiRPA style:
/// the method is a parameter, bounds come back as a pair of arrays).
///
/// `lower`/`upper` are vectors (k) or batches (B × k) of boxes; the result has the matching
/// shape (outputs, or B × outputs). Sound: for every z in the box, f(z) lies in the returned
/// box, rounding included, where f is the real-valued network with the file's weights
/// (`precision="f64"`) or every float32 evaluation of it (`precision="f32"`: any summation
/// order, with or without FMA, float32 weights and inputs, tanh/sigmoid within 2⁻²⁰|φ| + 2⁻²¹).
/// `method`: "ibp" or "crown" (the names `BoundMethod` knows).
#[pyfunction]
#[pyo3(signature = (network, lower, upper, method = "ibp", precision = "f64"))]
pub fn bounds<'py>(
    network: &Bound<'py, Network>,
    lower: &Bound<'py, PyAny>,
    upper: &Bound<'py, PyAny>,
    method: &str,
    precision: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let py = network.py();
    let method = BoundMethod::from_name(method, "method").py()?;
    let precision = Precision::from_name(precision, "precision").py()?;
    let net = &network.get().network.with_precision(precision);
    let k = net.inputs();
    let batched = lower.getattr("ndim").and_then(|d| d.extract::<usize>()).map(|d| d == 2).unwrap_or(false)
        || lower.extract::<Vec<Vec<f64>>>().is_ok();
    if !batched {
        let (lo, hi) = (vector(lower, "lower", k)?, vector(upper, "upper", k)?);
        let (out_lo, out_hi) = py.detach(|| compute_bounds(net, &lo, &hi, method)).py()?;
        return Ok((to_numpy(py, &out_lo).into_any(), to_numpy(py, &out_hi).into_any()));
    }
    // the boxes are copied out of numpy before the GIL is released
    let lo = matrix(lower, "lower", None, k, false)?;
    let hi = matrix(upper, "upper", Some(lo.rows), k, false)?;
    let outs = net.outputs();
    let (all_lo, all_hi) = py
        .detach(|| {
            let (mut all_lo, mut all_hi) = (Vec::with_capacity(lo.rows * outs), Vec::with_capacity(lo.rows * outs));
            for b in 0..lo.rows {
                let (l, h) = compute_bounds(net, lo.row(b), hi.row(b), method).map_err(|e| {
                    match boundwatch::Error::from(e) {
                        boundwatch::Error::Invalid { at, problem } => {
                            boundwatch::Error::invalid(format!("row {b}: {at}"), problem)
                        }
                        other => other,
                    }
                })?;
                all_lo.extend_from_slice(&l);
                all_hi.extend_from_slice(&h);
            }
            Ok::<_, boundwatch::Error>((all_lo, all_hi))
        })
        .py()?;
    Ok((
        rows_to_numpy(py, all_lo, lo.rows, outs)?.into_bound(py).into_any(),
        rows_to_numpy(py, all_hi, lo.rows, outs)?.into_bound(py).into_any(),
    ))
}
