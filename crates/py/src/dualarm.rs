//! `pbd.dualarm`: the bi-manual robot model (mirrors `pbd-dualarm`, same names).
//!
//! A `Model` holds the immutable Rust model and its preallocated data (pinocchio style);
//! arrays are numpy float64; poses are `(p (3,), q (4,) w x y z)`; wrong lengths and bad
//! input raise `ValueError` with the Rust error's message.

use crate::convert::{array1, finite, matrix, quat, quat_array, value_error, vector3};
use nalgebra::Vector6;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pbd_dualarm as da;
use pbd_dualarm::{Matrix12, Vector12};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::borrow::Cow;

type Arr<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
type A1<'py> = Bound<'py, PyArray1<f64>>;
type A2<'py> = Bound<'py, PyArray2<f64>>;
type PoseOut<'py> = (A1<'py>, A1<'py>);

fn slice<'a>(what: &str, a: &'a Arr<'_>) -> PyResult<Cow<'a, [f64]>> {
    let s = match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    };
    finite(what, s.iter())?;
    Ok(s)
}

/// Joint-space inputs of the hot paths (FK, Jacobian, CRBA, RNEA): a float64 1-D numpy array
/// is read in place without the numpy crate's dynamic borrow tracking (which costs more than
/// the algorithms); anything else is converted with `numpy.asarray(x, float64)` and must be
/// 1-D (else `ValueError`).
type In<'py> = Bound<'py, PyAny>;

fn fast<'a>(what: &str, a: &'a In<'_>) -> PyResult<Cow<'a, [f64]>> {
    if let Ok(arr) = a.cast::<PyArray1<f64>>() {
        // SAFETY: the GIL is held and no Python code runs while the slice is alive, so nothing
        // can mutate or free the array's buffer meanwhile.
        if let Ok(s) = unsafe { arr.as_slice() } {
            finite(what, s.iter())?;
            return Ok(Cow::Borrowed(s));
        }
    }
    let np = a.py().import("numpy")?;
    let conv = np.call_method1("asarray", (a, "float64"))?;
    let arr = conv.cast::<numpy::PyArrayDyn<f64>>()?;
    let ro = arr.readonly();
    let view = ro.as_array();
    if view.ndim() != 1 {
        return Err(PyValueError::new_err(format!(
            "{what} must be a 1-D array, got shape {:?}",
            view.shape()
        )));
    }
    finite(what, view.iter())?;
    Ok(Cow::Owned(view.iter().copied().collect()))
}

fn v12(what: &str, a: &Arr<'_>) -> PyResult<Vector12> {
    let s = slice(what, a)?;
    if s.len() != 12 {
        return Err(PyValueError::new_err(format!(
            "{what} must have length 12, got {}",
            s.len()
        )));
    }
    Ok(Vector12::from_column_slice(&s))
}

fn m12(what: &str, a: &PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<Matrix12> {
    let v = a.as_array();
    finite(what, v.iter())?;
    if v.dim() != (12, 12) {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape (12, 12), got {:?}",
            v.dim()
        )));
    }
    Ok(Matrix12::from_fn(|r, c| v[(r, c)]))
}

fn pose(p: &Arr<'_>, q: &Arr<'_>, what: &str) -> PyResult<da::Pose> {
    Ok(da::Pose::new(vector3(what, p)?, quat(what, q)?))
}

fn pose_out<'py>(py: Python<'py>, p: &da::Pose) -> PoseOut<'py> {
    (array1(py, p.p.iter().copied()), quat_array(py, &p.q))
}

fn coop_out<'py>(py: Python<'py>, c: &da::CoopPose) -> (A1<'py>, A1<'py>, A1<'py>, A1<'py>) {
    (
        array1(py, c.p_a.iter().copied()),
        quat_array(py, &c.q_a),
        array1(py, c.p_r.iter().copied()),
        quat_array(py, &c.q_r),
    )
}

fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> A1<'py> {
    PyArray1::from_slice(py, v)
}

/// A new C-contiguous (rows, cols) array from a column-major nalgebra matrix view.
fn dmat_out<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    f: impl Fn(usize, usize) -> f64,
) -> A2<'py> {
    // SAFETY: a fresh, C-contiguous array not shared with anything yet; every element is
    // written below before it is returned to Python.
    let a = unsafe { PyArray2::<f64>::new(py, [rows, cols], false) };
    let out = unsafe { a.as_slice_mut() }.expect("new array is contiguous");
    for r in 0..rows {
        for c in 0..cols {
            out[r * cols + c] = f(r, c);
        }
    }
    a
}

/// What a model was loaded from (`Model.from_urdf_str`'s arguments): how it is pickled.
#[derive(Clone)]
struct UrdfSource {
    text: String,
    tcp1: String,
    tcp2: String,
    armature: f64,
    strict: bool,
}

/// The robot model and its workspace.
#[pyclass(module = "pbd.dualarm", name = "Model")]
pub struct PyModel {
    model: da::Model,
    data: da::Data,
    source: UrdfSource,
}

impl PyModel {
    fn load(source: UrdfSource) -> PyResult<Self> {
        let model = da::Model::from_urdf_str_with(
            &source.text,
            &source.tcp1,
            &source.tcp2,
            da::LoadOptions {
                strict: source.strict,
            },
        )
        .map_err(value_error)?
        .with_armature(source.armature)
        .map_err(value_error)?;
        let data = da::Data::new(&model);
        Ok(PyModel {
            model,
            data,
            source,
        })
    }
    fn frame(&self, frame: usize) -> PyResult<usize> {
        if frame >= self.model.links.len() {
            return Err(PyValueError::new_err(format!(
                "frame index {frame} out of range (0..{})",
                self.model.links.len()
            )));
        }
        Ok(frame)
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file; the arms end at the frames `tcp1` (arm 1) and `tcp2` (arm 2).
    #[staticmethod]
    #[pyo3(signature = (path, tcp1="left_tcp", tcp2="right_tcp", armature=0.0, strict=false))]
    fn from_urdf_file(
        path: &str,
        tcp1: &str,
        tcp2: &str,
        armature: f64,
        strict: bool,
    ) -> PyResult<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| value_error(format!("cannot read {path}: {e}")))?;
        Self::from_urdf_str(&text, tcp1, tcp2, armature, strict)
    }

    /// Loads a URDF from text.
    #[staticmethod]
    #[pyo3(signature = (text, tcp1="left_tcp", tcp2="right_tcp", armature=0.0, strict=false))]
    fn from_urdf_str(
        text: &str,
        tcp1: &str,
        tcp2: &str,
        armature: f64,
        strict: bool,
    ) -> PyResult<Self> {
        Self::load(UrdfSource {
            text: text.to_owned(),
            tcp1: tcp1.to_owned(),
            tcp2: tcp2.to_owned(),
            armature,
            strict,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Model('{}', nv={}, tcp1='{}', tcp2='{}')",
            self.model.name,
            self.model.nv(),
            self.source.tcp1,
            self.source.tcp2
        )
    }
    /// A copy of the model with a fresh workspace.
    fn __copy__(&self) -> PyResult<Self> {
        Self::load(self.source.clone())
    }
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::load(self.source.clone())
    }
    /// Pickles the model as the URDF text and load options it was made from.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, String, String, f64, bool))> {
        let from_urdf_str = slf.get_type().getattr("from_urdf_str")?;
        let s = slf.borrow().source.clone();
        Ok((
            from_urdf_str,
            (s.text, s.tcp1, s.tcp2, s.armature, s.strict),
        ))
    }

    /// Number of joints (degrees of freedom) of the model.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }
    /// What the description got away with (physically inconsistent inertias, point masses),
    /// one message per body; `strict=True` at load refuses the former.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.iter().map(|w| w.to_string()).collect()
    }
    /// The robot's name from the URDF.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }
    /// Joint names in dof order (the order of every `q`, `qdot`, `tau`).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names()
    }
    /// Names of every frame (links and fixed frames), in frame-index order.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names()
    }
    /// Frame indices of the two TCPs.
    #[getter]
    fn tcp_frames(&self) -> (usize, usize) {
        (self.model.arms[0].tcp, self.model.arms[1].tcp)
    }
    /// Dof indices on each arm's chain (shared ones, e.g. the torso, in both).
    #[getter]
    fn arm_dofs(&self) -> (Vec<usize>, Vec<usize>) {
        (
            self.model.arms[0].dofs.clone(),
            self.model.arms[1].dofs.clone(),
        )
    }
    /// Dofs both arms' chains share (a torso), in dof order.
    #[getter]
    fn shared_dofs(&self) -> Vec<usize> {
        self.model.shared_dofs.clone()
    }
    /// Joint torque limits (nv,) [N m] from the URDF.
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.model.joints.iter().map(|j| j.effort))
    }
    /// Joint velocity limits (nv,) [rad/s] from the URDF.
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.model.joints.iter().map(|j| j.velocity))
    }
    /// Lower joint position limits (nv,) [rad] from the URDF.
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.model.joints.iter().map(|j| j.lower))
    }
    /// Upper joint position limits (nv,) [rad] from the URDF.
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.model.joints.iter().map(|j| j.upper))
    }
    /// Gravity vector (3,) [m/s^2] in the base frame.
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> A1<'py> {
        array1(py, self.model.gravity.iter().copied())
    }

    /// Index of the frame `name` (`ValueError` if there is none).
    fn frame_index(&self, name: &str) -> PyResult<usize> {
        self.model.frame_index(name).map_err(value_error)
    }
    /// Dof index of the joint `name` (`ValueError` if there is none).
    fn joint_index(&self, name: &str) -> PyResult<usize> {
        self.model
            .joint_index(name)
            .ok_or_else(|| PyValueError::new_err(format!("joint '{name}' not found")))
    }

    /// Forward kinematics of every frame for `q` (results stay in the model's data).
    fn forward_kinematics(&mut self, q: In<'_>) -> PyResult<()> {
        da::forward_kinematics(&self.model, &mut self.data, &fast("q", &q)?).map_err(value_error)
    }

    /// World pose `(p, q)` of a frame after `forward_kinematics`.
    fn frame_pose<'py>(&self, py: Python<'py>, frame: usize) -> PyResult<PoseOut<'py>> {
        let f = self.frame(frame)?;
        Ok(pose_out(py, &da::frame_pose(&self.data, f)))
    }

    /// Both TCP poses for `q`: `((p1, q1), (p2, q2))`.
    fn tcp_poses<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
    ) -> PyResult<(PoseOut<'py>, PoseOut<'py>)> {
        da::forward_kinematics(&self.model, &mut self.data, &fast("q", &q)?)
            .map_err(value_error)?;
        let a = da::frame_pose(&self.data, self.model.arms[0].tcp);
        let b = da::frame_pose(&self.data, self.model.arms[1].tcp);
        Ok((pose_out(py, &a), pose_out(py, &b)))
    }

    /// Geometric Jacobian (6, nv) of a frame for `q`: world-aligned, rows [linear; angular].
    fn compute_frame_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
        frame: usize,
    ) -> PyResult<A2<'py>> {
        let f = self.frame(frame)?;
        da::compute_frame_jacobian(&self.model, &mut self.data, &fast("q", &q)?, f)
            .map_err(value_error)?;
        let j = &self.data.jacobian;
        Ok(dmat_out(py, 6, j.ncols(), |r, c| j[(r, c)]))
    }

    /// `Jdot qdot` (6,) of a frame (world-aligned, [linear; angular]).
    fn frame_jdot_qdot<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
        frame: usize,
    ) -> PyResult<A1<'py>> {
        let f = self.frame(frame)?;
        let v = da::frame_jdot_qdot(
            &self.model,
            &mut self.data,
            &fast("q", &q)?,
            &fast("qdot", &qd)?,
            f,
        )
        .map_err(value_error)?;
        Ok(vec_out(py, v.as_slice()))
    }

    /// Joint-space inertia matrix H(q) (CRBA).
    fn crba<'py>(&mut self, py: Python<'py>, q: In<'_>) -> PyResult<A2<'py>> {
        da::crba(&self.model, &mut self.data, &fast("q", &q)?).map_err(value_error)?;
        let h = &self.data.mass_matrix;
        Ok(dmat_out(py, h.nrows(), h.ncols(), |r, c| h[(r, c)]))
    }

    /// Inverse dynamics (RNEA): `H qddot + C qdot + g`.
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
        qdd: In<'_>,
    ) -> PyResult<A1<'py>> {
        da::rnea(
            &self.model,
            &mut self.data,
            &fast("q", &q)?,
            &fast("qdot", &qd)?,
            &fast("qddot", &qdd)?,
        )
        .map_err(value_error)?;
        Ok(vec_out(py, self.data.tau.as_slice()))
    }

    /// Bias forces `h(q, qdot) = C qdot + g` (MuJoCo's `qfrc_bias`).
    fn bias_forces<'py>(&mut self, py: Python<'py>, q: In<'_>, qd: In<'_>) -> PyResult<A1<'py>> {
        da::bias_forces(
            &self.model,
            &mut self.data,
            &fast("q", &q)?,
            &fast("qdot", &qd)?,
        )
        .map_err(value_error)?;
        Ok(vec_out(py, self.data.bias.as_slice()))
    }

    /// Gravity torques `g(q)`.
    fn gravity_torques<'py>(&mut self, py: Python<'py>, q: In<'_>) -> PyResult<A1<'py>> {
        da::gravity_torques(&self.model, &mut self.data, &fast("q", &q)?).map_err(value_error)?;
        Ok(vec_out(py, self.data.gravity.as_slice()))
    }

    /// `(J_a, J_r)`, each (6, nv), eq. 26-27 derived exactly from eq. 1-4.
    fn cooperative_jacobians<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
    ) -> PyResult<(A2<'py>, A2<'py>)> {
        da::cooperative_jacobians(&self.model, &mut self.data, &fast("q", &q)?)
            .map_err(value_error)?;
        let j = &self.data.coop.j_e;
        Ok((
            matrix(py, 6, j.ncols(), |r, c| j[(r, c)]),
            matrix(py, 6, j.ncols(), |r, c| j[(r + 6, c)]),
        ))
    }

    /// Cooperative state for `(q, qdot)`: dict with `pose` (p_a, q_a, p_r, q_r), `j_e` (12, nv),
    /// `v_e` (12,), `jdot_qdot` (12,), `tcp_jacobians` (12, nv).
    fn cooperative_state<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
    ) -> PyResult<Bound<'py, PyDict>> {
        da::cooperative_state(
            &self.model,
            &mut self.data,
            &fast("q", &q)?,
            &fast("qdot", &qd)?,
        )
        .map_err(value_error)?;
        let c = &self.data.coop;
        let d = PyDict::new(py);
        d.set_item("pose", coop_out(py, &c.geometry.pose))?;
        d.set_item("j_e", matrix(py, 12, c.j_e.ncols(), |r, k| c.j_e[(r, k)]))?;
        d.set_item(
            "tcp_jacobians",
            matrix(py, 12, c.j_tcp.ncols(), |r, k| c.j_tcp[(r, k)]),
        )?;
        d.set_item("v_e", vec_out(py, c.v_e.as_slice()))?;
        d.set_item("jdot_qdot", vec_out(py, c.jdq_e.as_slice()))?;
        Ok(d)
    }

    /// Joint-limit avoidance velocity `qdot_0` (negative gradient of the normalised distance
    /// to the joint-range centres, times `gain`).
    fn joint_limit_velocity<'py>(
        &self,
        py: Python<'py>,
        q: In<'_>,
        gain: f64,
    ) -> PyResult<A1<'py>> {
        let mut out = vec![0.0; self.model.nv()];
        da::joint_limit_velocity(&self.model, &fast("q", &q)?, gain, &mut out)
            .map_err(value_error)?;
        Ok(vec_out(py, &out))
    }

    /// Singularity-avoidance velocity `qdot_0`: `gain` times the gradient of the two arms'
    /// manipulabilities `sqrt(det(J_i J_i^T))` (analytic).
    fn singularity_avoidance_velocity<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
        gain: f64,
    ) -> PyResult<A1<'py>> {
        let mut out = vec![0.0; self.model.nv()];
        da::singularity_avoidance_velocity(
            &self.model,
            &mut self.data,
            &fast("q", &q)?,
            gain,
            &mut out,
        )
        .map_err(value_error)?;
        Ok(vec_out(py, &out))
    }

    /// Manipulabilities `(w_1, w_2)` of the two arms at `q`.
    fn manipulability(&mut self, q: In<'_>) -> PyResult<(f64, f64)> {
        da::cooperative_jacobians(&self.model, &mut self.data, &fast("q", &q)?)
            .map_err(value_error)?;
        let w = da::manipulability(&self.data);
        Ok((w[0], w[1]))
    }

    /// The bi-manual impedance control law (eq. 28-32). `reference` is
    /// `(p_a, q_a, p_r, q_r)`; `reference_velocity`, `reference_acceleration`, `f_desired`,
    /// `f_measured` are (12,); `k`, `d`, `k_f` (12, 12) in physical units (N/m, N s/m; eq. 29
    /// acts as a wrench); `w_a` (6,) diagonal; `k_n` (nv,) diagonal; `qd0` (nv,);
    /// `damping_ratio` replaces `d` by `2 zeta sqrt(K_ii Lambda_ii)` when given. Returns a dict with `tau` (saturated), `tau_raw`, `saturated`
    /// (bool per joint), `n_saturated`, `max_effort_ratio`, `error` (12,).
    #[pyo3(signature = (q, qd, reference, reference_velocity, reference_acceleration, k, d, k_f, w_a, lam, k_n, f_desired, f_measured, qd0, damping_ratio=None))]
    #[allow(clippy::too_many_arguments)]
    fn control_law<'py>(
        &mut self,
        py: Python<'py>,
        q: Arr<'_>,
        qd: Arr<'_>,
        reference: (Arr<'_>, Arr<'_>, Arr<'_>, Arr<'_>),
        reference_velocity: Arr<'_>,
        reference_acceleration: Arr<'_>,
        k: PyArrayLike2<'_, f64, AllowTypeChange>,
        d: PyArrayLike2<'_, f64, AllowTypeChange>,
        k_f: PyArrayLike2<'_, f64, AllowTypeChange>,
        w_a: Arr<'_>,
        lam: f64,
        k_n: Arr<'_>,
        f_desired: Arr<'_>,
        f_measured: Arr<'_>,
        qd0: Arr<'_>,
        damping_ratio: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let pose = da::CoopPose {
            p_a: vector3("reference p_a", &reference.0)?,
            q_a: quat("reference q_a", &reference.1)?,
            p_r: vector3("reference p_r", &reference.2)?,
            q_r: quat("reference q_r", &reference.3)?,
        };
        let r = da::Reference {
            pose,
            velocity: v12("reference_velocity", &reference_velocity)?,
            acceleration: v12("reference_acceleration", &reference_acceleration)?,
        };
        let wa = slice("w_a", &w_a)?;
        if wa.len() != 6 {
            return Err(PyValueError::new_err(format!(
                "w_a must have length 6, got {}",
                wa.len()
            )));
        }
        let kn = slice("k_n", &k_n)?;
        let gains = da::ControlGains {
            k: m12("k", &k)?,
            damping: match damping_ratio {
                Some(z) => da::Damping::Ratio(z),
                None => da::Damping::Fixed(m12("d", &d)?),
            },
            k_f: m12("k_f", &k_f)?,
            w_a: Vector6::from_column_slice(&wa),
            lambda: lam,
            k_n: nalgebra::DVector::from_column_slice(&kn),
        };
        let fd = v12("f_desired", &f_desired)?;
        let fm = v12("f_measured", &f_measured)?;
        let (qs, qds, qd0s) = (slice("q", &q)?, slice("qd", &qd)?, slice("qd0", &qd0)?);
        let input = da::ControlInput {
            q: &qs,
            qd: &qds,
            reference: &r,
            f_desired: &fd,
            f_measured: &fm,
            qd0: &qd0s,
        };
        let rep =
            da::control_law(&self.model, &mut self.data, &gains, &input).map_err(value_error)?;
        let c = &self.data.control;
        let out = PyDict::new(py);
        out.set_item("tau", vec_out(py, c.tau.as_slice()))?;
        out.set_item("tau_raw", vec_out(py, c.tau_raw.as_slice()))?;
        out.set_item("saturated", c.saturated.clone())?;
        out.set_item("n_saturated", rep.saturated)?;
        out.set_item("max_effort_ratio", rep.max_effort_ratio)?;
        out.set_item("error", vec_out(py, c.error.as_slice()))?;
        Ok(out)
    }
}

/// Eq. 1-5: `(p_a, q_a, p_r, q_r)` from the two arm poses.
#[pyfunction]
fn absolute_relative<'py>(
    py: Python<'py>,
    p1: Arr<'py>,
    q1: Arr<'py>,
    p2: Arr<'py>,
    q2: Arr<'py>,
) -> PyResult<(A1<'py>, A1<'py>, A1<'py>, A1<'py>)> {
    let c = da::absolute_relative(&pose(&p1, &q1, "arm 1")?, &pose(&p2, &q2, "arm 2")?);
    Ok(coop_out(py, &c))
}

/// The exact inverse of `absolute_relative`: `(p1, q1, p2, q2)`.
#[pyfunction]
fn arms_from_absolute_relative<'py>(
    py: Python<'py>,
    p_a: Arr<'py>,
    q_a: Arr<'py>,
    p_r: Arr<'py>,
    q_r: Arr<'py>,
) -> PyResult<(A1<'py>, A1<'py>, A1<'py>, A1<'py>)> {
    let c = da::CoopPose {
        p_a: vector3("p_a", &p_a)?,
        q_a: quat("q_a", &q_a)?,
        p_r: vector3("p_r", &p_r)?,
        q_r: quat("q_r", &q_r)?,
    };
    let (a, b) = da::arms_from_absolute_relative(&c);
    let (pa, qa) = pose_out(py, &a);
    let (pb, qb) = pose_out(py, &b);
    Ok((pa, qa, pb, qb))
}

/// Eq. 21-24 as the exact dual: `F_e (12,) = [F_a, M_a, F_r, M_r]` from world TCP wrenches
/// `f_tcp = [F1, M1, F2, M2]` (robot on environment).
#[pyfunction]
fn force_map<'py>(
    py: Python<'py>,
    p1: Arr<'py>,
    q1: Arr<'py>,
    p2: Arr<'py>,
    q2: Arr<'py>,
    f_tcp: Arr<'py>,
) -> PyResult<A1<'py>> {
    let f = da::force_map(
        &pose(&p1, &q1, "arm 1")?,
        &pose(&p2, &q2, "arm 2")?,
        &v12("f_tcp", &f_tcp)?,
    );
    Ok(vec_out(py, f.as_slice()))
}

/// Inverse of `force_map`: TCP wrenches from the extended wrench.
#[pyfunction]
fn force_map_inverse<'py>(
    py: Python<'py>,
    p1: Arr<'py>,
    q1: Arr<'py>,
    p2: Arr<'py>,
    q2: Arr<'py>,
    f_e: Arr<'py>,
) -> PyResult<A1<'py>> {
    let f = da::force_map_inverse(
        &pose(&p1, &q1, "arm 1")?,
        &pose(&p2, &q2, "arm 2")?,
        &v12("f_e", &f_e)?,
    );
    Ok(vec_out(py, f.as_slice()))
}

/// Extended velocity `v_e (12,)` from the TCP twists `[v1, w1, v2, w2]`.
#[pyfunction]
fn task_velocity<'py>(
    py: Python<'py>,
    p1: Arr<'py>,
    q1: Arr<'py>,
    p2: Arr<'py>,
    q2: Arr<'py>,
    t: Arr<'py>,
) -> PyResult<A1<'py>> {
    let v = da::task_velocity(
        &pose(&p1, &q1, "arm 1")?,
        &pose(&p2, &q2, "arm 2")?,
        &v12("t", &t)?,
    );
    Ok(vec_out(py, v.as_slice()))
}

/// Eq. 33-34: `K = max(kappa - sigma, floor)` elementwise.
#[pyfunction]
fn adapt_stiffness<'py>(
    py: Python<'py>,
    kappa: f64,
    sigma: Arr<'py>,
    floor: f64,
) -> PyResult<A1<'py>> {
    let s = slice("sigma", &sigma)?;
    let mut out = vec![0.0; s.len()];
    da::adapt_stiffness(kappa, &s, floor, &mut out).map_err(value_error)?;
    Ok(vec_out(py, &out))
}

/// Eq. 33-34 in the 12 x 12 stiffness: diagonal position blocks `max(kappa - sigma, floor)`
/// for the absolute (`sigma_a`, 3) and relative (`sigma_r`, 3) task, rotational blocks
/// `k_rot_a I`, `k_rot_r I`.
#[pyfunction]
fn adapted_stiffness_matrix<'py>(
    py: Python<'py>,
    kappa: f64,
    sigma_a: Arr<'py>,
    sigma_r: Arr<'py>,
    floor: f64,
    k_rot_a: f64,
    k_rot_r: f64,
) -> PyResult<A2<'py>> {
    let a = vector3("sigma_a", &sigma_a)?;
    let r = vector3("sigma_r", &sigma_r)?;
    let k = da::adapted_stiffness_matrix(
        kappa,
        &[a.x, a.y, a.z],
        &[r.x, r.y, r.z],
        floor,
        k_rot_a,
        k_rot_r,
    )
    .map_err(value_error)?;
    Ok(dmat_out(py, 12, 12, |i, j| k[(i, j)]))
}

/// Eq. 32: the inertia-weighted damped pseudo-inverse `H^-1 J^T (J H^-1 J^T + lam I)^-1`.
#[pyfunction]
fn damped_pseudo_inverse<'py>(
    py: Python<'py>,
    h: PyArrayLike2<'py, f64, AllowTypeChange>,
    j: PyArrayLike2<'py, f64, AllowTypeChange>,
    lam: f64,
) -> PyResult<A2<'py>> {
    let (hm, jm) = (dmat("h", &h)?, dmat("j", &j)?);
    let p = da::damped_pseudo_inverse(&hm, &jm, lam).map_err(value_error)?;
    Ok(matrix(py, p.nrows(), p.ncols(), |r, c| p[(r, c)]))
}

/// `N = I - J^+ J` with the pseudo-inverse of eq. 32.
#[pyfunction]
fn null_space_projector<'py>(
    py: Python<'py>,
    h: PyArrayLike2<'py, f64, AllowTypeChange>,
    j: PyArrayLike2<'py, f64, AllowTypeChange>,
    lam: f64,
) -> PyResult<A2<'py>> {
    let (hm, jm) = (dmat("h", &h)?, dmat("j", &j)?);
    let p = da::null_space_projector(&hm, &jm, lam).map_err(value_error)?;
    Ok(matrix(py, p.nrows(), p.ncols(), |r, c| p[(r, c)]))
}

fn dmat(
    what: &str,
    a: &PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<nalgebra::DMatrix<f64>> {
    let v = a.as_array();
    finite(what, v.iter())?;
    let (r, c) = v.dim();
    Ok(nalgebra::DMatrix::from_fn(r, c, |i, j| v[(i, j)]))
}

pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "dualarm")?;
    m.add_class::<PyModel>()?;
    // the project's robot description (models/bimanual_lwr4.urdf), embedded in the wheel
    m.add("DEFAULT_URDF", pbd_learn::embedded::DEFAULT_URDF)?;
    m.add_function(wrap_pyfunction!(absolute_relative, &m)?)?;
    m.add_function(wrap_pyfunction!(arms_from_absolute_relative, &m)?)?;
    m.add_function(wrap_pyfunction!(force_map, &m)?)?;
    m.add_function(wrap_pyfunction!(force_map_inverse, &m)?)?;
    m.add_function(wrap_pyfunction!(task_velocity, &m)?)?;
    m.add_function(wrap_pyfunction!(adapt_stiffness, &m)?)?;
    m.add_function(wrap_pyfunction!(adapted_stiffness_matrix, &m)?)?;
    m.add_function(wrap_pyfunction!(damped_pseudo_inverse, &m)?)?;
    m.add_function(wrap_pyfunction!(null_space_projector, &m)?)?;
    parent.add_submodule(&m)?;
    Ok(())
}
