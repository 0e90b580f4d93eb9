//! numpy <-> Rust conversions with shape checks that raise `ValueError`.

use nalgebra::Vector3;
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pbd_quat::Quat;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Any library error as a Python `ValueError` carrying its message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The one policy of the bindings for numbers: every array input is converted with
/// `numpy.asarray(x, float64)` (lists, integer and float32 arrays are accepted) and must be
/// finite; a NaN or infinity raises `ValueError` naming the argument and the index.
pub fn finite<'a>(what: &str, values: impl IntoIterator<Item = &'a f64>) -> PyResult<()> {
    match values.into_iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(PyValueError::new_err(format!(
            "{what} has a non-finite value (NaN or infinity) at element {k}"
        ))),
    }
}

pub fn vec1(
    what: &str,
    a: &PyArrayLike1<'_, f64, AllowTypeChange>,
    len: Option<usize>,
) -> PyResult<Vec<f64>> {
    let v = a.as_array();
    finite(what, v.iter())?;
    if let Some(n) = len {
        if v.len() != n {
            return Err(PyValueError::new_err(format!(
                "{what} must have length {n}, got {}",
                v.len()
            )));
        }
    }
    Ok(v.iter().copied().collect())
}

pub fn vector3(what: &str, a: &PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from_vec(vec1(what, a, Some(3))?))
}

pub fn quat(what: &str, a: &PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Quat> {
    let v = vec1(what, a, Some(4))?;
    Quat::new(v[0], v[1], v[2], v[3]).map_err(|e| value_error(format!("{what}: {e}")))
}

/// Rows of a `(K, cols)` array (`cols = None` accepts any width >= 1).
pub fn rows(
    what: &str,
    a: &PyArrayLike2<'_, f64, AllowTypeChange>,
    cols: Option<usize>,
) -> PyResult<Vec<Vec<f64>>> {
    let v = a.as_array();
    let (k, c) = v.dim();
    if let Some(bad) = v
        .outer_iter()
        .position(|r| r.iter().any(|x| !x.is_finite()))
    {
        return Err(PyValueError::new_err(format!(
            "{what}[{bad}] has a non-finite value (NaN or infinity)"
        )));
    }
    if cols.is_some_and(|n| n != c) || c == 0 {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape (K, {}), got ({k}, {c})",
            cols.map_or("D".to_string(), |n| n.to_string())
        )));
    }
    Ok(v.outer_iter()
        .map(|r| r.iter().copied().collect())
        .collect())
}

/// `(K, 4)` quaternions `(w, x, y, z)`, each unit within `pbd_quat::NORM_TOLERANCE`.
pub fn quats(what: &str, a: &PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<Vec<Quat>> {
    rows(what, a, Some(4))?
        .into_iter()
        .enumerate()
        .map(|(k, r)| {
            Quat::new(r[0], r[1], r[2], r[3]).map_err(|e| value_error(format!("{what}[{k}]: {e}")))
        })
        .collect()
}

pub fn array1<'py>(py: Python<'py>, v: impl IntoIterator<Item = f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v).into_pyarray(py)
}

pub fn quat_array<'py>(py: Python<'py>, q: &Quat) -> Bound<'py, PyArray1<f64>> {
    array1(py, q.to_array())
}

pub fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    f: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows, cols), |(r, c)| f(r, c)).into_pyarray(py)
}
