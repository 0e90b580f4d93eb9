//! `pbd.dmp`: speed-scaled DMPs (mirrors `pbd-dmp`). Each class holds the learned model
//! and one integration state; `step(dt, nu)` advances it (`nu < 0` runs backwards).

use crate::convert::{array1, matrix, quats, rows, value_error, vec1};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayLikeDyn};
use pbd_dmp::{
    cartesian_pose, BimanualDmp, CartesianDmp, Direction, Dmp, DmpSettings, DmpState, PhaseSignal,
    TransformationSystem, VectorDmp,
};
use pyo3::prelude::*;

type A1<'py> = Bound<'py, PyArray1<f64>>;
type A2<'py> = Bound<'py, PyArray2<f64>>;

fn settings(n_basis: usize, alpha_z: f64, alpha_x: f64, regularization: f64) -> DmpSettings {
    DmpSettings::default()
        .with_basis(n_basis)
        .with_alpha_z(alpha_z)
        .with_alpha_x(alpha_x)
        .with_regularization(regularization)
}

/// A model and its state, the common part of every Python DMP class.
#[derive(Clone)]
struct Player<S: TransformationSystem> {
    model: Dmp<S>,
    state: DmpState<S>,
}

impl<S: TransformationSystem> Player<S> {
    fn new(model: Dmp<S>) -> Self {
        let state = model.start_state();
        Self { model, state }
    }
    fn step(&mut self, dt: f64, nu: f64) -> PyResult<()> {
        self.model
            .step(&mut self.state, dt, nu)
            .map_err(value_error)
    }
    fn rollout(
        &self,
        nu: &PyArrayLike1<'_, f64, AllowTypeChange>,
        dt: f64,
    ) -> PyResult<Vec<(f64, S::State)>> {
        let nus = vec1("nu", nu, None)?;
        self.model.rollout(dt, &nus).map_err(value_error)
    }
    fn direction(&self) -> &'static str {
        match self.state.direction() {
            Direction::Forward => "forward",
            Direction::Reverse => "reverse",
        }
    }
    fn weights<'py>(&self, py: Python<'py>, reverse: bool) -> A2<'py> {
        let system = if reverse {
            self.model.reverse()
        } else {
            self.model.forward()
        };
        let w = system.weights();
        matrix(py, w.len(), self.model.settings().n_basis, |r, c| w[r][c])
    }
    fn load(text: &str) -> PyResult<Self> {
        Ok(Self::new(Dmp::from_json(text).map_err(value_error)?))
    }
}

fn read(path: &str) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| value_error(format!("{path}: {e}")))
}

fn write(path: &str, text: &str) -> PyResult<()> {
    std::fs::write(path, text).map_err(|e| value_error(format!("{path}: {e}")))
}

/// Cartesian samples from positions `(K, 3)` and quaternions `(K, 4)`.
fn cartesian_rows(
    p_name: &str,
    positions: &PyArrayLike2<'_, f64, AllowTypeChange>,
    q_name: &str,
    orientations: &PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<Vec<(Vec<f64>, pbd_quat::Quat)>> {
    let p = rows(p_name, positions, Some(3))?;
    let q = quats(q_name, orientations)?;
    if p.len() != q.len() {
        return Err(value_error(format!(
            "{q_name}: expected {} values, got {}",
            p.len(),
            q.len()
        )));
    }
    Ok(p.into_iter().zip(q).collect())
}

/// Positions `(K, 3)` and quaternions `(K, 4)` of Cartesian states.
fn cartesian_arrays<'py>(
    py: Python<'py>,
    states: &[&(pbd_dmp::VectorState, pbd_dmp::OrientationState)],
) -> (A2<'py>, A2<'py>) {
    let poses: Vec<_> = states.iter().map(|s| cartesian_pose(s)).collect();
    (
        matrix(py, poses.len(), 3, |r, c| poses[r].0[c]),
        matrix(py, poses.len(), 4, |r, c| poses[r].1.to_array()[c]),
    )
}

/// A Cartesian pose SS-DMP (position + quaternion on one phase).
#[pyclass(module = "pbd.dmp", name = "CartesianDmp")]
pub struct PyCartesianDmp(Player<pbd_dmp::CartesianSystem>);

#[pymethods]
impl PyCartesianDmp {
    /// Fits forward and reverse DMPs to `times (K,)`, `positions (K, 3)`,
    /// `orientations (K, 4)` (w, x, y, z; unit within 1e-6).
    #[staticmethod]
    #[pyo3(signature = (times, positions, orientations, *, n_basis=50, alpha_z=48.0, alpha_x=2.0, regularization=1e-10))]
    fn fit(
        times: PyArrayLike1<'_, f64, AllowTypeChange>,
        positions: PyArrayLike2<'_, f64, AllowTypeChange>,
        orientations: PyArrayLike2<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_z: f64,
        alpha_x: f64,
        regularization: f64,
    ) -> PyResult<Self> {
        let t = vec1("times", &times, None)?;
        let samples = cartesian_rows("positions", &positions, "orientations", &orientations)?;
        let s = settings(n_basis, alpha_z, alpha_x, regularization);
        Ok(Self(Player::new(
            CartesianDmp::fit(s, &t, &samples).map_err(value_error)?,
        )))
    }

    /// From the start, one step of `dt` per entry of `nu`:
    /// `(phases (K+1,), positions (K+1, 3), orientations (K+1, 4))`.
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        nu: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<(A1<'py>, A2<'py>, A2<'py>)> {
        let out = self.0.rollout(&nu, dt)?;
        let states: Vec<_> = out.iter().map(|(_, s)| s).collect();
        let (p, q) = cartesian_arrays(py, &states);
        Ok((array1(py, out.iter().map(|(x, _)| *x)), p, q))
    }

    /// Position (3,) [m] of the current state.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.0.state.system().0.y.iter().copied())
    }
    /// Orientation (4,) (w, x, y, z) of the current state.
    #[getter]
    fn orientation<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.0.state.system().1.q.to_array())
    }
    /// Linear velocity (m/s) of the last step.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> A1<'py> {
        let k = self.0.state.speed_over_tau();
        array1(py, self.0.state.system().0.z.iter().map(|z| z * k))
    }
    /// World-frame angular velocity (rad/s) of the last step.
    #[getter]
    fn angular_velocity<'py>(&self, py: Python<'py>) -> A1<'py> {
        let k = self.0.state.speed_over_tau();
        array1(py, self.0.state.system().1.eta.iter().map(|e| e * k))
    }
}

/// The bi-manual task SS-DMP: absolute and relative Cartesian poses on one phase.
#[pyclass(module = "pbd.dmp", name = "BimanualDmp")]
pub struct PyBimanualDmp(Player<pbd_dmp::BimanualSystem>);

impl PyBimanualDmp {
    /// A Python DMP at the start state of `model`.
    pub(crate) fn from_model(model: pbd_dmp::BimanualDmp) -> Self {
        Self(Player::new(model))
    }
    pub(crate) fn model(&self) -> &pbd_dmp::BimanualDmp {
        &self.0.model
    }
}

#[pymethods]
impl PyBimanualDmp {
    #[staticmethod]
    #[pyo3(signature = (times, absolute_positions, absolute_orientations, relative_positions, relative_orientations, *, n_basis=50, alpha_z=48.0, alpha_x=2.0, regularization=1e-10))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        times: PyArrayLike1<'_, f64, AllowTypeChange>,
        absolute_positions: PyArrayLike2<'_, f64, AllowTypeChange>,
        absolute_orientations: PyArrayLike2<'_, f64, AllowTypeChange>,
        relative_positions: PyArrayLike2<'_, f64, AllowTypeChange>,
        relative_orientations: PyArrayLike2<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_z: f64,
        alpha_x: f64,
        regularization: f64,
    ) -> PyResult<Self> {
        let t = vec1("times", &times, None)?;
        let a = cartesian_rows(
            "absolute_positions",
            &absolute_positions,
            "absolute_orientations",
            &absolute_orientations,
        )?;
        let r = cartesian_rows(
            "relative_positions",
            &relative_positions,
            "relative_orientations",
            &relative_orientations,
        )?;
        if a.len() != r.len() {
            return Err(value_error(format!(
                "relative samples: expected {} values, got {}",
                a.len(),
                r.len()
            )));
        }
        let samples: Vec<_> = a.into_iter().zip(r).collect();
        let s = settings(n_basis, alpha_z, alpha_x, regularization);
        Ok(Self(Player::new(
            BimanualDmp::fit(s, &t, &samples).map_err(value_error)?,
        )))
    }

    /// `(absolute_position, absolute_orientation, relative_position, relative_orientation)`.
    fn pose<'py>(&self, py: Python<'py>) -> (A1<'py>, A1<'py>, A1<'py>, A1<'py>) {
        let (a, r) = self.0.state.system();
        let (pa, qa) = cartesian_pose(a);
        let (pr, qr) = cartesian_pose(r);
        (
            array1(py, pa.iter().copied()),
            array1(py, qa.to_array()),
            array1(py, pr.iter().copied()),
            array1(py, qr.to_array()),
        )
    }

    /// `(phases, absolute_positions, absolute_orientations, relative_positions,
    /// relative_orientations)` from the start, one step of `dt` per entry of `nu`.
    #[allow(clippy::type_complexity)]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        nu: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<(A1<'py>, A2<'py>, A2<'py>, A2<'py>, A2<'py>)> {
        let out = self.0.rollout(&nu, dt)?;
        let abs: Vec<_> = out.iter().map(|(_, s)| &s.0).collect();
        let rel: Vec<_> = out.iter().map(|(_, s)| &s.1).collect();
        let (pa, qa) = cartesian_arrays(py, &abs);
        let (pr, qr) = cartesian_arrays(py, &rel);
        Ok((array1(py, out.iter().map(|(x, _)| *x)), pa, qa, pr, qr))
    }
}

/// An N-dimensional SS-DMP.
#[pyclass(module = "pbd.dmp", name = "VectorDmp")]
pub struct PyVectorDmp(Player<pbd_dmp::VectorSystem>);

#[pymethods]
impl PyVectorDmp {
    /// Fits forward and reverse DMPs to `times (K,)` and `values (K, D)`.
    #[staticmethod]
    #[pyo3(signature = (times, values, *, n_basis=50, alpha_z=48.0, alpha_x=2.0, regularization=1e-10))]
    fn fit(
        times: PyArrayLike1<'_, f64, AllowTypeChange>,
        values: PyArrayLike2<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_z: f64,
        alpha_x: f64,
        regularization: f64,
    ) -> PyResult<Self> {
        let t = vec1("times", &times, None)?;
        let y = rows("values", &values, None)?;
        let s = settings(n_basis, alpha_z, alpha_x, regularization);
        Ok(Self(Player::new(
            VectorDmp::fit(s, &t, &y).map_err(value_error)?,
        )))
    }
    /// The current values (D,).
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.0.state.system().y.iter().copied())
    }
    /// `(phases (K+1,), values (K+1, D))` from the start.
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        nu: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<(A1<'py>, A2<'py>)> {
        let out = self.0.rollout(&nu, dt)?;
        let dim = self.0.model.forward().dim();
        Ok((
            array1(py, out.iter().map(|(x, _)| *x)),
            matrix(py, out.len(), dim, |r, c| out[r].1.y[c]),
        ))
    }
}

/// The methods every DMP class shares (a second `#[pymethods]` block per class).
macro_rules! player_methods {
    ($class:ty, $name:literal) => {
        #[pymethods]
        impl $class {
            fn __repr__(&self) -> String {
                format!(
                    "{}(tau={:.3} s, n_basis={}, phase={:.4}, direction='{}')",
                    $name,
                    self.0.model.tau(),
                    self.0.model.settings().n_basis,
                    self.0.state.phase(),
                    self.0.direction()
                )
            }
            /// Advances by `dt` at speed scale `nu` (`nu < 0`: backwards along the path) and
            /// returns the new phase; read the pose from the class's pose accessors.
            fn step(&mut self, dt: f64, nu: f64) -> PyResult<f64> {
                self.0.step(dt, nu)?;
                Ok(self.0.state.phase())
            }
            /// Back to the start pose at phase 1.
            fn reset(&mut self) {
                self.0.model.reset(&mut self.0.state);
            }
            /// The current phase `x` (eq. 10; 1 at the start, decreasing).
            #[getter]
            fn phase(&self) -> f64 {
                self.0.state.phase()
            }
            /// `"forward"` or `"reverse"`: the system that integrated the last step.
            #[getter]
            fn direction(&self) -> &'static str {
                self.0.direction()
            }
            /// Temporal scaling `tau`: the demonstration's duration [s].
            #[getter]
            fn tau(&self) -> f64 {
                self.0.model.tau()
            }
            /// The phase at `t = tau` (`exp(-alpha_x)`), where the forward system ends.
            #[getter]
            fn final_phase(&self) -> f64 {
                self.0.model.final_phase()
            }
            /// Forcing weights, one row of `N` per dimension in the order of the systems
            /// (Cartesian: position x, y, z, orientation x, y, z; bi-manual: absolute, relative).
            #[pyo3(signature = (reverse=false))]
            fn weights<'py>(&self, py: Python<'py>, reverse: bool) -> A2<'py> {
                self.0.weights(py, reverse)
            }
            /// The model as JSON (the `pbd-dmp` file format; the state is not stored).
            fn to_json(&self) -> String {
                self.0.model.to_json()
            }
            /// Reads a model from its JSON form (version, sizes and finiteness checked).
            #[staticmethod]
            fn from_json(text: &str) -> PyResult<Self> {
                Ok(Self(Player::load(text)?))
            }
            /// Writes `to_json()` to `path`.
            fn save(&self, path: &str) -> PyResult<()> {
                write(path, &self.0.model.to_json())
            }
            /// Reads a model file (`from_json` of its text).
            #[staticmethod]
            fn load(path: &str) -> PyResult<Self> {
                Self::from_json(&read(path)?)
            }
        }
    };
}

player_methods!(PyCartesianDmp, "CartesianDmp");
player_methods!(PyBimanualDmp, "BimanualDmp");
player_methods!(PyVectorDmp, "VectorDmp");

/// A phase-indexed RBF signal: the speed profile `nu(x)` (eq. 16), force or stiffness
/// profiles. `values` are `(K,)` or `(K, D)`.
#[pyclass(module = "pbd.dmp", name = "PhaseSignal")]
pub struct PyPhaseSignal(pub(crate) PhaseSignal);

fn signal_values(values: &PyArrayLikeDyn<'_, f64, AllowTypeChange>) -> PyResult<(Vec<f64>, usize)> {
    let v = values.as_array();
    crate::convert::finite("values", v.iter())?;
    match v.ndim() {
        1 => Ok((v.iter().copied().collect(), 1)),
        2 => Ok((v.iter().copied().collect(), v.shape()[1])),
        n => Err(value_error(format!("values must be 1-D or 2-D, got {n}-D"))),
    }
}

#[pymethods]
impl PyPhaseSignal {
    #[staticmethod]
    #[pyo3(signature = (phases, values, *, n_basis=30, alpha_x=2.0, regularization=1e-10))]
    fn fit(
        phases: PyArrayLike1<'_, f64, AllowTypeChange>,
        values: PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_x: f64,
        regularization: f64,
    ) -> PyResult<Self> {
        let x = vec1("phases", &phases, None)?;
        let (v, dim) = signal_values(&values)?;
        let s = settings(n_basis, 48.0, alpha_x, regularization);
        Ok(Self(
            PhaseSignal::fit(&s, &x, &v, dim).map_err(value_error)?,
        ))
    }
    /// A signal equal to `value` at every phase: a number (1-D signal) or a `(D,)` vector.
    #[staticmethod]
    #[pyo3(signature = (value, *, n_basis=30, alpha_x=2.0))]
    fn constant(
        value: PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_x: f64,
    ) -> PyResult<Self> {
        let a = value.as_array();
        if a.ndim() > 1 {
            return Err(value_error(format!(
                "value: a number or a (D,) vector, got shape {:?}",
                a.shape()
            )));
        }
        let v: Vec<f64> = a.iter().copied().collect();
        if v.is_empty() {
            return Err(value_error("value: needs at least one component"));
        }
        crate::convert::finite("value", v.iter())?;
        let s = settings(n_basis, 48.0, alpha_x, 0.0);
        Ok(Self(PhaseSignal::constant(&s, &v).map_err(value_error)?))
    }
    /// The signal at phase `x`, shape `(D,)`.
    fn eval<'py>(&self, py: Python<'py>, x: f64) -> PyResult<A1<'py>> {
        Ok(array1(py, self.0.eval(x).map_err(value_error)?))
    }
    /// The signal at each phase, shape `(K, D)`.
    fn eval_many<'py>(
        &self,
        py: Python<'py>,
        phases: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<A2<'py>> {
        let xs = vec1("phases", &phases, None)?;
        let vals = xs
            .iter()
            .map(|&x| self.0.eval(x))
            .collect::<Result<Vec<_>, _>>()
            .map_err(value_error)?;
        Ok(matrix(py, vals.len(), self.0.dim(), |r, c| vals[r][c]))
    }
    /// Number of dimensions D of the signal.
    #[getter]
    fn dim(&self) -> usize {
        self.0.dim()
    }
    /// The signal as JSON.
    fn to_json(&self) -> String {
        self.0.to_json()
    }
    /// Reads a signal from its JSON form.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self(PhaseSignal::from_json(text).map_err(value_error)?))
    }
    fn __repr__(&self) -> String {
        format!(
            "PhaseSignal(dim={}, n_basis={})",
            self.0.dim(),
            self.0.n_basis()
        )
    }
}

/// `copy.copy` / `copy.deepcopy` (a clone of the wrapped value: a DMP keeps its integration
/// state) and pickling as the class's JSON form (`from_json(to_json())`: a DMP starts again at
/// phase 1), for a class with `to_json` and a static `from_json`.
macro_rules! copy_and_pickle {
    ($class:ty) => {
        #[pymethods]
        impl $class {
            fn __copy__(&self) -> Self {
                Self(self.0.clone())
            }
            fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
                Self(self.0.clone())
            }
            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
                let from_json = slf.get_type().getattr("from_json")?;
                Ok((from_json, (slf.borrow().to_json(),)))
            }
        }
    };
}

pub(crate) use copy_and_pickle;

copy_and_pickle!(PyCartesianDmp);
copy_and_pickle!(PyBimanualDmp);
copy_and_pickle!(PyVectorDmp);
copy_and_pickle!(PyPhaseSignal);

pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "dmp")?;
    m.add_class::<PyCartesianDmp>()?;
    m.add_class::<PyBimanualDmp>()?;
    m.add_class::<PyVectorDmp>()?;
    m.add_class::<PyPhaseSignal>()?;
    m.add("FORMAT_VERSION", pbd_dmp::FORMAT_VERSION)?;
    parent.add_submodule(&m)?;
    Ok(())
}
