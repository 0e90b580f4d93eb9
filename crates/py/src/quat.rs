//! `pbd.quat`: quaternion operations on `(w, x, y, z)` numpy arrays (mirrors `pbd-quat`).
//! Inputs must be unit within `NORM_TOLERANCE` (1e-6) unless the function normalises.

use crate::convert::{array1, matrix, quat, quat_array, quats, value_error, vector3};
use nalgebra::Matrix3;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pbd_quat::{self as q, Quat};
use pyo3::prelude::*;

type Arr<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
type Out<'py> = PyResult<Bound<'py, PyArray1<f64>>>;

#[pyfunction]
fn normalize<'py>(py: Python<'py>, a: Arr<'py>) -> Out<'py> {
    let v = crate::convert::vec1("q", &a, Some(4))?;
    let r = Quat::normalize(v[0], v[1], v[2], v[3]).map_err(value_error)?;
    Ok(quat_array(py, &r))
}

#[pyfunction]
fn mul<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>) -> Out<'py> {
    Ok(quat_array(py, &(quat("a", &a)? * quat("b", &b)?)))
}

#[pyfunction]
fn conj<'py>(py: Python<'py>, a: Arr<'py>) -> Out<'py> {
    Ok(quat_array(py, &quat("q", &a)?.conj()))
}

/// eq. 11: the half-angle vector.
#[pyfunction]
fn log<'py>(py: Python<'py>, a: Arr<'py>) -> Out<'py> {
    Ok(array1(py, quat("q", &a)?.log().iter().copied()))
}

/// eq. 12: inverse of `log`.
#[pyfunction]
fn exp<'py>(py: Python<'py>, r: Arr<'py>) -> Out<'py> {
    Ok(quat_array(py, &Quat::exp(&vector3("r", &r)?)))
}

/// `2 log(a * conj(b))` on the shortest path.
#[pyfunction]
fn rotation_error<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>) -> Out<'py> {
    let e = q::rotation_error(&quat("a", &a)?, &quat("b", &b)?);
    Ok(array1(py, e.iter().copied()))
}

#[pyfunction]
fn angular_velocity<'py>(py: Python<'py>, q0: Arr<'py>, q1: Arr<'py>, dt: f64) -> Out<'py> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(value_error(format!(
            "dt must be finite and > 0, got {dt:?}"
        )));
    }
    let w = q::angular_velocity(&quat("q0", &q0)?, &quat("q1", &q1)?, dt);
    Ok(array1(py, w.iter().copied()))
}

#[pyfunction]
fn powf<'py>(py: Python<'py>, a: Arr<'py>, t: f64) -> Out<'py> {
    Ok(quat_array(py, &quat("q", &a)?.powf(t)))
}

#[pyfunction]
fn slerp<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: f64) -> Out<'py> {
    Ok(quat_array(py, &quat("a", &a)?.slerp(&quat("b", &b)?, t)))
}

#[pyfunction]
fn rotate<'py>(py: Python<'py>, a: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    let r = quat("q", &a)?.rotate(&vector3("v", &v)?);
    Ok(array1(py, r.iter().copied()))
}

#[pyfunction]
fn from_axis_angle<'py>(py: Python<'py>, axis: Arr<'py>, angle: f64) -> Out<'py> {
    let r = Quat::from_axis_angle(&vector3("axis", &axis)?, angle).map_err(value_error)?;
    Ok(quat_array(py, &r))
}

/// `(unit axis, angle in [0, pi])`.
#[pyfunction]
fn to_axis_angle<'py>(py: Python<'py>, a: Arr<'py>) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    let (axis, angle) = quat("q", &a)?.to_axis_angle();
    Ok((array1(py, axis.iter().copied()), angle))
}

#[pyfunction]
fn to_rotation_matrix<'py>(py: Python<'py>, a: Arr<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = quat("q", &a)?.to_rotation_matrix();
    Ok(matrix(py, 3, 3, |r, c| m[(r, c)]))
}

#[pyfunction]
fn from_rotation_matrix<'py>(
    py: Python<'py>,
    m: PyArrayLike2<'py, f64, AllowTypeChange>,
) -> Out<'py> {
    let v = m.as_array();
    crate::convert::finite("R", v.iter())?;
    if v.dim() != (3, 3) {
        return Err(value_error(format!(
            "R must have shape (3, 3), got {:?}",
            v.dim()
        )));
    }
    let r = Quat::from_rotation_matrix(&Matrix3::from_fn(|i, j| v[(i, j)])).map_err(value_error)?;
    Ok(quat_array(py, &r))
}

/// `(K, 4)` samples flipped onto the hemisphere of their predecessors.
#[pyfunction]
fn make_continuous<'py>(
    py: Python<'py>,
    qs: PyArrayLike2<'py, f64, AllowTypeChange>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut v = quats("q", &qs)?;
    q::make_continuous(&mut v);
    Ok(matrix(py, v.len(), 4, |r, c| v[r].to_array()[c]))
}

pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "quat")?;
    m.add("NORM_TOLERANCE", q::NORM_TOLERANCE)?;
    m.add_function(wrap_pyfunction!(normalize, &m)?)?;
    m.add_function(wrap_pyfunction!(mul, &m)?)?;
    m.add_function(wrap_pyfunction!(conj, &m)?)?;
    m.add_function(wrap_pyfunction!(log, &m)?)?;
    m.add_function(wrap_pyfunction!(exp, &m)?)?;
    m.add_function(wrap_pyfunction!(rotation_error, &m)?)?;
    m.add_function(wrap_pyfunction!(angular_velocity, &m)?)?;
    m.add_function(wrap_pyfunction!(powf, &m)?)?;
    m.add_function(wrap_pyfunction!(slerp, &m)?)?;
    m.add_function(wrap_pyfunction!(rotate, &m)?)?;
    m.add_function(wrap_pyfunction!(from_axis_angle, &m)?)?;
    m.add_function(wrap_pyfunction!(to_axis_angle, &m)?)?;
    m.add_function(wrap_pyfunction!(to_rotation_matrix, &m)?)?;
    m.add_function(wrap_pyfunction!(from_rotation_matrix, &m)?)?;
    m.add_function(wrap_pyfunction!(make_continuous, &m)?)?;
    parent.add_submodule(&m)?;
    Ok(())
}
