//! numpy in and out: inputs are copied into contiguous `f64` buffers (any strides, so slices
//! and transposes work), outputs are handed to numpy without a copy.
//!
//! Accepted inputs: a `float64` ndarray of the expected shape, or a (nested) list/tuple of
//! numbers, which numpy converts. A numpy array of another dtype is a `TypeError` (no silent
//! cast: convert with `.astype(float)`); a wrong shape is an [`InputError`](crate::error::InputError)
//! naming the argument and the expected shape.

use crate::error::invalid;
use numpy::ndarray::Array2;
use numpy::{
    dtype, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

/// A 2-D input read into row-major order; one stored row stands for every row when it was
/// given as a vector (`stride` 0), so a broadcast input is never copied T times.
#[derive(Clone)]
pub struct Rows {
    pub values: Vec<f64>,
    pub rows: usize,
    pub cols: usize,
    stride: usize,
}

impl Rows {
    /// `rows` rows of `cols` values, row-major.
    pub fn new(values: Vec<f64>, rows: usize, cols: usize) -> Rows {
        Rows { values, rows, cols, stride: cols }
    }
    /// The same row `values` (of length `cols`) `rows` times.
    pub fn repeated(values: Vec<f64>, rows: usize) -> Rows {
        let cols = values.len();
        Rows { values, rows, cols, stride: 0 }
    }
    /// Row `k` as a slice.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.stride..k * self.stride + self.cols]
    }
}

/// `obj` as a float64 ndarray: numpy arrays are checked for dtype, anything else is converted
/// by `numpy.asarray(obj, dtype=float)`.
fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    if let Ok(array) = obj.cast::<PyUntypedArray>() {
        let found = array.dtype();
        if !found.is_equiv_to(&dtype::<f64>(py)) {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected a float64 array, got dtype {} (convert with .astype(float))",
                found.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into())
            )));
        }
        return Ok(array.cast::<PyArrayDyn<f64>>()?.clone());
    }
    let numpy = py.import("numpy")?;
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", numpy.getattr("float64")?)?;
    let converted = numpy
        .getattr("asarray")?
        .call((obj,), Some(&kwargs))
        .map_err(|e| invalid(name, format!("is not an array of numbers ({})", e.value(py))))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// A vector of exactly `len` numbers.
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let array = float_array(obj, name)?;
    let view = array.readonly();
    let view = view.as_array();
    if view.shape() != [len] {
        return Err(invalid(name, format!("expected shape ({len},), got {}", shape_text(view.shape()))));
    }
    Ok(match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    })
}

/// A `rows × cols` matrix (rows free unless `rows` is given), in row-major order. With
/// `broadcast`, a vector of `cols` numbers stands for the same row repeated `rows` times.
pub fn matrix(obj: &Bound<'_, PyAny>, name: &str, rows: Option<usize>, cols: usize, broadcast: bool) -> PyResult<Rows> {
    let array = float_array(obj, name)?;
    let view = array.readonly();
    let view = view.as_array();
    let expected = match rows {
        Some(r) => format!("({r}, {cols})"),
        None => format!("(T, {cols})"),
    };
    match *view.shape() {
        [r, c] if c == cols && rows.is_none_or(|want| want == r) => {
            let values = match view.as_slice() {
                Some(s) => s.to_vec(),
                None => view.iter().copied().collect(),
            };
            Ok(Rows::new(values, r, cols))
        }
        [c] if broadcast && c == cols => Ok(Rows::repeated(view.iter().copied().collect(), rows.unwrap_or(1))),
        _ => {
            let also = if broadcast { format!(" or ({cols},)") } else { String::new() };
            Err(invalid(name, format!("expected shape {expected}{also}, got {}", shape_text(view.shape()))))
        }
    }
}

/// A vector to numpy (copied).
pub fn to_numpy<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A row-major `rows × cols` buffer to a numpy array (no copy).
pub fn rows_to_numpy(py: Python<'_>, values: Vec<f64>, rows: usize, cols: usize) -> PyResult<Py<PyArray2<f64>>> {
    let array = Array2::from_shape_vec((rows, cols), values).map_err(|e| invalid("output", e.to_string()))?;
    Ok(array.into_pyarray(py).unbind())
}

/// A row-major boolean buffer to a numpy array (no copy).
pub fn flags_to_numpy(py: Python<'_>, values: Vec<bool>, rows: usize, cols: usize) -> PyResult<Py<PyArray2<bool>>> {
    let array = Array2::from_shape_vec((rows, cols), values).map_err(|e| invalid("output", e.to_string()))?;
    Ok(array.into_pyarray(py).unbind())
}

/// A nalgebra matrix to a numpy array (copied, row-major).
pub fn matrix_to_numpy(py: Python<'_>, m: &nalgebra::DMatrix<f64>) -> PyResult<Py<PyArray2<f64>>> {
    rows_to_numpy(py, boundwatch::system::row_major(m), m.nrows(), m.ncols())
}

/// A float64 `rows × cols` array taken as it is (`cols` free when None), for rebuilding a
/// pickled result; returns it and its number of columns.
pub fn checked_rows(
    obj: &Bound<'_, PyAny>,
    name: &str,
    rows: usize,
    cols: Option<usize>,
) -> PyResult<(Py<PyArray2<f64>>, usize)> {
    let array = obj.cast::<PyArray2<f64>>().map_err(|_| invalid(name, "expected a 2-D float64 array"))?;
    let shape = array.shape();
    if shape[0] != rows || cols.is_some_and(|c| c != shape[1]) {
        let want = cols.map(|c| c.to_string()).unwrap_or_else(|| "k".into());
        return Err(invalid(name, format!("expected shape ({rows}, {want}), got {}", shape_text(shape))));
    }
    Ok((array.clone().unbind(), shape[1]))
}

/// A bool `rows × cols` array taken as it is, for rebuilding a pickled result.
pub fn checked_flags(obj: &Bound<'_, PyAny>, name: &str, rows: usize, cols: usize) -> PyResult<Py<PyArray2<bool>>> {
    let array = obj.cast::<PyArray2<bool>>().map_err(|_| invalid(name, "expected a 2-D bool array"))?;
    if array.shape() != [rows, cols] {
        return Err(invalid(name, format!("expected shape ({rows}, {cols}), got {}", shape_text(array.shape()))));
    }
    Ok(array.clone().unbind())
}
