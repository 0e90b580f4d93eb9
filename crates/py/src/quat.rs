//! `pbd.quat`: quaternion operations on `(w, x, y, z)` numpy arrays (mirrors `pbd-quat`).
//! Inputs must be unit within `NORM_TOLERANCE` (1e-6) unless the function normalises.
//!
//! Every function but `to_axis_angle` and `make_continuous` also takes batches: a quaternion
//! argument is `(4,)` or `(N, 4)`, a vector `(3,)` or `(N, 3)`, a rotation matrix `(3, 3)` or
//! `(N, 3, 3)`; one value goes with every row of a batch (numpy broadcasting), two batches
//! must have the same `N`, and the result has the batch's leading `N` (none for single inputs).

use crate::convert::{array1, finite, matrix, quat, quats, value_error};
use nalgebra::{Matrix3, Vector3};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayLikeDyn,
};
use pbd_quat::{self as q, Quat};
use pyo3::prelude::*;

type Arr<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
type In<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;
type Out<'py> = PyResult<Bound<'py, PyAny>>;

/// An argument as one value (`batch = None`) or `N` rows, each of the value's `shape`.
struct Rows {
    values: Vec<f64>,
    size: usize,
    batch: Option<usize>,
}

impl Rows {
    fn read(what: &str, a: &In<'_>, shape: &[usize]) -> PyResult<Rows> {
        let v = a.as_array();
        finite(what, v.iter())?;
        let batch = if v.shape() == shape {
            None
        } else if v.ndim() == shape.len() + 1 && &v.shape()[1..] == shape {
            Some(v.shape()[0])
        } else {
            let one = shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            return Err(value_error(format!(
                "{what} must have shape ({one}{}) or (N, {one}), got {:?}",
                if shape.len() == 1 { "," } else { "" },
                v.shape()
            )));
        };
        Ok(Rows {
            values: v.iter().copied().collect(),
            size: shape.iter().product(),
            batch,
        })
    }

    fn len(&self) -> usize {
        self.batch.unwrap_or(1)
    }

    fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.size..(k + 1) * self.size]
    }

    /// Where row `k` of an argument is named in an error.
    fn name(&self, what: &str, k: usize) -> String {
        match self.batch {
            Some(_) => format!("{what}[{k}]"),
            None => what.to_string(),
        }
    }

    fn quats(what: &str, a: &In<'_>) -> PyResult<(Vec<Quat>, Option<usize>)> {
        let r = Self::read(what, a, &[4])?;
        let qs = (0..r.len())
            .map(|k| {
                let v = r.row(k);
                Quat::new(v[0], v[1], v[2], v[3])
                    .map_err(|e| value_error(format!("{}: {e}", r.name(what, k))))
            })
            .collect::<PyResult<_>>()?;
        Ok((qs, r.batch))
    }

    fn vectors(what: &str, a: &In<'_>) -> PyResult<(Vec<Vector3<f64>>, Option<usize>)> {
        let r = Self::read(what, a, &[3])?;
        let vs = (0..r.len())
            .map(|k| Vector3::from_column_slice(r.row(k)))
            .collect();
        Ok((vs, r.batch))
    }
}

/// The batch of several arguments (`None`: all single); two batches must agree.
fn common(batches: &[(&str, Option<usize>)]) -> PyResult<Option<usize>> {
    let mut out: Option<(&str, usize)> = None;
    for &(what, b) in batches {
        match (out, b) {
            (Some((first, n)), Some(m)) if n != m => {
                return Err(value_error(format!(
                    "{first} has {n} rows and {what} {m}: batches must have the same length"
                )))
            }
            (None, Some(m)) => out = Some((what, m)),
            _ => {}
        }
    }
    Ok(out.map(|(_, n)| n))
}

/// Row `k` of a broadcast argument.
fn at<T>(v: &[T], k: usize) -> &T {
    &v[if v.len() == 1 { 0 } else { k }]
}

/// The results (each of `shape`) as one array, with the batch's leading `N`.
fn emit<'py, const W: usize>(
    py: Python<'py>,
    batch: Option<usize>,
    shape: &[usize],
    rows: impl Iterator<Item = [f64; W]>,
) -> Out<'py> {
    let values: Vec<f64> = rows.flatten().collect();
    let full: Vec<usize> = batch.into_iter().chain(shape.iter().copied()).collect();
    let a = ArrayD::from_shape_vec(IxDyn(&full), values).map_err(value_error)?;
    Ok(a.into_pyarray(py).into_any())
}

fn unary<'py, const W: usize>(
    py: Python<'py>,
    what: &str,
    a: &In<'py>,
    shape: &[usize],
    f: impl Fn(&Quat) -> [f64; W],
) -> Out<'py> {
    let (qs, batch) = Rows::quats(what, a)?;
    emit(py, batch, shape, qs.iter().map(f))
}

fn binary<'py, const W: usize>(
    py: Python<'py>,
    [(na, a), (nb, b)]: [(&str, &In<'py>); 2],
    shape: &[usize],
    f: impl Fn(&Quat, &Quat) -> [f64; W],
) -> Out<'py> {
    let (qa, ba) = Rows::quats(na, a)?;
    let (qb, bb) = Rows::quats(nb, b)?;
    let batch = common(&[(na, ba), (nb, bb)])?;
    let n = batch.unwrap_or(1);
    emit(py, batch, shape, (0..n).map(|k| f(at(&qa, k), at(&qb, k))))
}

fn v3(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Quaternions made row by row from an argument of `shape` (`make` names what is wrong).
fn make_quats<'py, E: std::fmt::Display>(
    py: Python<'py>,
    what: &str,
    a: &In<'py>,
    shape: &[usize],
    make: impl Fn(&[f64]) -> Result<Quat, E>,
) -> Out<'py> {
    let r = Rows::read(what, a, shape)?;
    let qs = (0..r.len())
        .map(|k| make(r.row(k)).map_err(|e| value_error(format!("{}: {e}", r.name(what, k)))))
        .collect::<PyResult<Vec<_>>>()?;
    emit(py, r.batch, &[4], qs.iter().map(Quat::to_array))
}

/// `a / |a|` (any nonzero 4-vector).
#[pyfunction]
fn normalize<'py>(py: Python<'py>, a: In<'py>) -> Out<'py> {
    make_quats(py, "q", &a, &[4], |v| {
        Quat::normalize(v[0], v[1], v[2], v[3])
    })
}

/// Hamilton product `a b` (4,) (or row by row on `(N, 4)` batches).
#[pyfunction]
fn mul<'py>(py: Python<'py>, a: In<'py>, b: In<'py>) -> Out<'py> {
    binary(py, [("a", &a), ("b", &b)], &[4], |a, b| {
        (*a * *b).to_array()
    })
}

/// Conjugate (4,) (the inverse of a unit quaternion).
#[pyfunction]
fn conj<'py>(py: Python<'py>, a: In<'py>) -> Out<'py> {
    unary(py, "q", &a, &[4], |q| q.conj().to_array())
}

/// eq. 11: the half-angle vector.
#[pyfunction]
fn log<'py>(py: Python<'py>, a: In<'py>) -> Out<'py> {
    unary(py, "q", &a, &[3], |q| v3(q.log()))
}

/// eq. 12: inverse of `log`.
#[pyfunction]
fn exp<'py>(py: Python<'py>, r: In<'py>) -> Out<'py> {
    let (vs, batch) = Rows::vectors("r", &r)?;
    emit(py, batch, &[4], vs.iter().map(|v| Quat::exp(v).to_array()))
}

/// `2 log(a * conj(b))` on the shortest path.
#[pyfunction]
fn rotation_error<'py>(py: Python<'py>, a: In<'py>, b: In<'py>) -> Out<'py> {
    binary(py, [("a", &a), ("b", &b)], &[3], |a, b| {
        v3(q::rotation_error(a, b))
    })
}

/// World-frame angular velocity (3,) [rad/s] that turns `q0` into `q1` in `dt` seconds.
#[pyfunction]
fn angular_velocity<'py>(py: Python<'py>, q0: In<'py>, q1: In<'py>, dt: f64) -> Out<'py> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(value_error(format!(
            "dt must be finite and > 0, got {dt:?}"
        )));
    }
    binary(py, [("q0", &q0), ("q1", &q1)], &[3], |a, b| {
        v3(q::angular_velocity(a, b, dt))
    })
}

/// `a^t = exp(t log a)` (4,).
#[pyfunction]
fn powf<'py>(py: Python<'py>, a: In<'py>, t: f64) -> Out<'py> {
    unary(py, "q", &a, &[4], |q| q.powf(t).to_array())
}

/// Spherical interpolation (4,) from `a` (t = 0) to `b` (t = 1), shortest path.
#[pyfunction]
fn slerp<'py>(py: Python<'py>, a: In<'py>, b: In<'py>, t: f64) -> Out<'py> {
    binary(py, [("a", &a), ("b", &b)], &[4], |a, b| {
        a.slerp(b, t).to_array()
    })
}

/// The vector `v` (3,) rotated by `a`.
#[pyfunction]
fn rotate<'py>(py: Python<'py>, a: In<'py>, v: In<'py>) -> Out<'py> {
    let (qs, bq) = Rows::quats("q", &a)?;
    let (vs, bv) = Rows::vectors("v", &v)?;
    let batch = common(&[("q", bq), ("v", bv)])?;
    let n = batch.unwrap_or(1);
    emit(
        py,
        batch,
        &[3],
        (0..n).map(|k| v3(at(&qs, k).rotate(at(&vs, k)))),
    )
}

/// The rotation by `angle` [rad] about the unit `axis` (3,) as a quaternion (4,).
#[pyfunction]
fn from_axis_angle<'py>(py: Python<'py>, axis: In<'py>, angle: f64) -> Out<'py> {
    make_quats(py, "axis", &axis, &[3], |v| {
        Quat::from_axis_angle(&Vector3::from_column_slice(v), angle)
    })
}

/// `(unit axis, angle in [0, pi])` of one quaternion.
#[pyfunction]
fn to_axis_angle<'py>(py: Python<'py>, a: Arr<'py>) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    let (axis, angle) = quat("q", &a)?.to_axis_angle();
    Ok((array1(py, axis.iter().copied()), angle))
}

/// The rotation matrix (3, 3) of `a`.
#[pyfunction]
fn to_rotation_matrix<'py>(py: Python<'py>, a: In<'py>) -> Out<'py> {
    unary(py, "q", &a, &[3, 3], |q| -> [f64; 9] {
        let m = q.to_rotation_matrix();
        std::array::from_fn(|i| m[(i / 3, i % 3)])
    })
}

/// The quaternion (4,) of a rotation matrix (3, 3).
#[pyfunction]
fn from_rotation_matrix<'py>(py: Python<'py>, m: In<'py>) -> Out<'py> {
    make_quats(py, "R", &m, &[3, 3], |v| {
        Quat::from_rotation_matrix(&Matrix3::from_fn(|i, j| v[3 * i + j]))
    })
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
