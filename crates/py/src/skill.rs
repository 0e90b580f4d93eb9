//! `pbd.learn.Skill`: a skill file (`docs/skill-file.md`) with typed access to its SS-DMPs,
//! task plan, gripper events, initial configuration and refinement profiles. Loading and
//! saving go through `pbd_learn::skill::Skill` (format and version checked, every field
//! validated); an edit that would make the file invalid raises `ValueError` and changes nothing.

use crate::convert::{array1, matrix, value_error};
use crate::dmp::{copy_and_pickle, PyBimanualDmp, PyPhaseSignal};
use numpy::{PyArray1, PyArray2};
use pbd_dmp::PhaseSignal;
use pbd_learn::skill::{GripperEvent, InitialConfiguration, Refinement, Skill};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A learned bi-manual skill: the forward and reverse SS-DMPs of the absolute and relative
/// coordinates (eq. 1-16), the task plan, gripper events, the demonstrations' spread, the
/// initial configuration and what kinesthetic refinement added (`refinement`).
#[pyclass(module = "pbd.learn", name = "Skill")]
#[derive(Clone)]
pub struct PySkill(pub(crate) Skill);

#[pymethods]
impl PySkill {
    /// Parses a skill file's text (format and version checked, every field validated).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self(Skill::from_json(text).map_err(value_error)?))
    }
    /// Reads a skill file (errors name the file and the field).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self(Skill::load(&path).map_err(value_error)?))
    }
    /// The skill file's text (pretty-printed JSON).
    fn to_json(&self) -> String {
        self.0.to_json()
    }
    /// Writes the skill file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.0.save(&path).map_err(value_error)
    }
    /// Version of the skill file format.
    #[getter]
    fn format_version(&self) -> u32 {
        self.0.format_version
    }
    /// Nominal duration of the task (the DMPs' `tau`) [s].
    #[getter]
    fn tau(&self) -> f64 {
        self.0.dmp.tau()
    }
    /// The bi-manual SS-DMP (a copy, at its start state); assigning one replaces it.
    #[getter]
    fn dmp(&self) -> PyBimanualDmp {
        PyBimanualDmp::from_model(self.0.dmp.clone())
    }
    #[setter]
    fn set_dmp(&mut self, dmp: PyRef<'_, PyBimanualDmp>) -> PyResult<()> {
        self.edit(|s| s.dmp = dmp.model().clone())
    }
    /// The task plan, in order.
    #[getter]
    fn segments(&self) -> Vec<PySegment> {
        self.0.segments.iter().map(PySegment::from).collect()
    }
    /// The segment labelled `label` (`KeyError` naming the labels there are).
    fn segment(&self, label: &str) -> PyResult<PySegment> {
        match self.0.segments.iter().find(|s| s.label == label) {
            Some(s) => Ok(PySegment::from(s)),
            None => Err(PyKeyError::new_err(format!(
                "no segment `{label}`; the skill has {:?}",
                self.labels()
            ))),
        }
    }
    /// Gripper commands along the phase.
    #[getter]
    fn gripper(&self) -> Vec<PyGripperEvent> {
        self.0.gripper.iter().map(PyGripperEvent::from).collect()
    }
    /// Where the robot starts and what that start achieves along the task.
    #[getter]
    fn initial_configuration(&self) -> PyInitialConfiguration {
        PyInitialConfiguration(self.0.initial_configuration.clone())
    }
    /// What kinesthetic refinement added (a copy: assign the edited copy back to store it).
    #[getter]
    fn refinement(&self) -> PyRefinement {
        PyRefinement(self.0.refinement.clone())
    }
    #[setter]
    fn set_refinement(&mut self, refinement: PyRef<'_, PyRefinement>) -> PyResult<()> {
        self.edit(|s| s.refinement = refinement.0.clone())
    }
    /// Whether refinement added anything (a speed, force, stiffness or `W_a` profile).
    #[getter]
    fn is_refined(&self) -> bool {
        self.0.refinement.profiles().iter().any(|&(_, has)| has)
    }
    /// The demonstrations' spread around the nominal per phase: `phase (M,)`, `time (M,)`
    /// [s], `p_a, p_r (M, 3)` standard deviations [m], `q_a, q_r (M,)` RMS angles [rad],
    /// `time_spread (M,)` [s].
    #[getter]
    fn spread<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.0.spread;
        let d = PyDict::new(py);
        let m = s.phase.len();
        d.set_item("phase", array1(py, s.phase.iter().copied()))?;
        d.set_item("time", array1(py, s.time.iter().copied()))?;
        d.set_item("p_a", matrix(py, m, 3, |r, k| s.p_a[r][k]))?;
        d.set_item("p_r", matrix(py, m, 3, |r, k| s.p_r[r][k]))?;
        d.set_item("q_a", array1(py, s.q_a.iter().copied()))?;
        d.set_item("q_r", array1(py, s.q_r.iter().copied()))?;
        d.set_item("time_spread", array1(py, s.time_spread.iter().copied()))?;
        Ok(d)
    }
    /// Where the skill came from (tool, version, demonstrations, settings, robot), as the
    /// file holds it.
    #[getter]
    fn provenance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.0.provenance).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }
    fn __repr__(&self) -> String {
        let r = &self.0.refinement;
        let profiles: Vec<&str> = r
            .profiles()
            .into_iter()
            .filter(|&(_, has)| has)
            .map(|(name, _)| name)
            .collect();
        format!(
            "Skill(tau={:.3} s, segments={:?}, robot={:?}, refinement: cycles={}, profiles={profiles:?})",
            self.0.dmp.tau(),
            self.labels(),
            self.0.provenance.robot,
            r.cycles,
        )
    }
}

impl PySkill {
    fn labels(&self) -> Vec<&str> {
        self.0.segments.iter().map(|s| s.label.as_str()).collect()
    }
    /// Applies `change` to a copy and keeps it only if the skill still validates.
    fn edit(&mut self, change: impl FnOnce(&mut Skill)) -> PyResult<()> {
        let mut edited = self.0.clone();
        change(&mut edited);
        edited.validate().map_err(value_error)?;
        self.0 = edited;
        Ok(())
    }
}

copy_and_pickle!(PySkill);
copy_and_pickle!(PyRefinement);

/// Reads a skill file (`Skill.load`).
#[pyfunction]
pub fn load_skill(path: PathBuf) -> PyResult<PySkill> {
    PySkill::load(path)
}

/// One segment of the task plan.
#[pyclass(module = "pbd.learn", name = "Segment", frozen, get_all)]
pub struct PySegment {
    /// The segment's name (`approach`, `insert_relative`, ...).
    label: String,
    /// Start on the nominal time axis [s].
    t_start: f64,
    /// End on the nominal time axis [s].
    t_end: f64,
    /// Phase at the start (eq. 10; `x_start > x_end`).
    x_start: f64,
    /// Phase at the end.
    x_end: f64,
}

impl From<&pbd_learn::pipeline::Segment> for PySegment {
    fn from(s: &pbd_learn::pipeline::Segment) -> Self {
        PySegment {
            label: s.label.clone(),
            t_start: s.t_start,
            t_end: s.t_end,
            x_start: s.x_start,
            x_end: s.x_end,
        }
    }
}

#[pymethods]
impl PySegment {
    fn __repr__(&self) -> String {
        format!(
            "Segment({:?}, t={:.3}..{:.3} s, x={:.4}..{:.4})",
            self.label, self.t_start, self.t_end, self.x_start, self.x_end
        )
    }
}

/// A gripper command along the task.
#[pyclass(module = "pbd.learn", name = "GripperEvent", frozen, get_all)]
pub struct PyGripperEvent {
    /// Phase at which the command is given (eq. 10).
    x: f64,
    /// Nominal time [s].
    t: f64,
    /// `"left"`, `"right"` or `"both"`.
    arm: String,
    /// `"open"` or `"close"`.
    action: String,
}

impl From<&GripperEvent> for PyGripperEvent {
    fn from(g: &GripperEvent) -> Self {
        PyGripperEvent {
            x: g.x,
            t: g.t,
            arm: g.arm.clone(),
            action: g.action.clone(),
        }
    }
}

#[pymethods]
impl PyGripperEvent {
    fn __repr__(&self) -> String {
        format!(
            "GripperEvent({} {} at x={:.4}, t={:.3} s)",
            self.action, self.arm, self.x, self.t
        )
    }
}

/// The robot's initial configuration and what it achieves along the learned task.
#[pyclass(module = "pbd.learn", name = "InitialConfiguration", frozen)]
pub struct PyInitialConfiguration(InitialConfiguration);

#[pymethods]
impl PyInitialConfiguration {
    /// Joint names, the order of `q` and of `posture`'s columns.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.0.joint_names.clone()
    }
    /// Joint positions (n,) [rad].
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.0.q.iter().copied())
    }
    /// `{joint name: position [rad]}`, in `joint_names` order.
    fn by_name<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, q) in self.0.joint_names.iter().zip(&self.0.q) {
            d.set_item(name, q)?;
        }
        Ok(d)
    }
    /// The joint path the configuration search tracked along the task (P, n) [rad].
    #[getter]
    fn posture<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = &self.0.posture;
        matrix(py, p.len(), self.0.joint_names.len(), |r, c| p[r][c])
    }
    /// Phase of each `posture` row (P,), decreasing from 1.
    #[getter]
    fn posture_phases<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.0.posture_phases.iter().copied())
    }
    /// Smallest joint-limit margin over the task [deg].
    #[getter]
    fn min_limit_margin_deg(&self) -> f64 {
        self.0.min_limit_margin_deg
    }
    /// The joint with the smallest margin.
    #[getter]
    fn tightest_joint(&self) -> String {
        self.0.tightest_joint.clone()
    }
    /// Smallest arm manipulability over the task.
    #[getter]
    fn min_manipulability(&self) -> f64 {
        self.0.min_manipulability
    }
    /// The manipulability the search required.
    #[getter]
    fn manipulability_threshold(&self) -> f64 {
        self.0.manipulability_threshold
    }
    /// Smallest distance from a shoulder, elbow or wrist alignment over the task [deg]
    /// (None in skills written before the figure existed).
    #[getter]
    fn min_alignment_margin_deg(&self) -> Option<f64> {
        self.0.min_alignment_margin_deg
    }
    /// Largest tool position error over the task [m].
    #[getter]
    fn max_position_error(&self) -> f64 {
        self.0.max_position_error
    }
    /// Largest tool orientation error over the task [deg].
    #[getter]
    fn max_orientation_error_deg(&self) -> f64 {
        self.0.max_orientation_error_deg
    }
    /// Candidates the search tried, and how many were feasible.
    #[getter]
    fn candidates(&self) -> (usize, usize) {
        (self.0.candidates, self.0.feasible)
    }
    /// The joint-limit margin the search kept while tracking [deg]: the settings' margin, or a
    /// smaller one where no candidate tracked the task at it (None in older skills).
    #[getter]
    fn search_margin_deg(&self) -> Option<f64> {
        self.0.search_margin_deg
    }
    fn __repr__(&self) -> String {
        format!(
            "InitialConfiguration({} joints, limit margin {:.1} deg ({}), manipulability {:.3})",
            self.0.q.len(),
            self.0.min_limit_margin_deg,
            self.0.tightest_joint,
            self.0.min_manipulability
        )
    }
}

/// What kinesthetic refinement adds to a skill: the speed profile `nu(x)` (eq. 16, 1-D),
/// forces and torques along the phase (eq. 21-24, 12-D: `F_a, M_a, F_r, M_r` [N, N m]), the
/// environment stiffness (eq. 25, 6-D: absolute then relative positional axes [N/m]), the
/// `W_a` schedule (6-D, in [0, 1]) and the number of refinement cycles (eq. 19-20).
#[pyclass(module = "pbd.learn", name = "Refinement")]
#[derive(Clone)]
pub struct PyRefinement(Refinement);

fn signal(s: &Option<PhaseSignal>) -> Option<PyPhaseSignal> {
    s.clone().map(PyPhaseSignal)
}

fn unwrap_signal(s: Option<PyRef<'_, PyPhaseSignal>>) -> Option<PhaseSignal> {
    s.map(|s| s.0.clone())
}

#[pymethods]
impl PyRefinement {
    #[new]
    #[pyo3(signature = (*, nu=None, force=None, stiffness=None, w_a=None, cycles=0))]
    fn new(
        nu: Option<PyRef<'_, PyPhaseSignal>>,
        force: Option<PyRef<'_, PyPhaseSignal>>,
        stiffness: Option<PyRef<'_, PyPhaseSignal>>,
        w_a: Option<PyRef<'_, PyPhaseSignal>>,
        cycles: u32,
    ) -> Self {
        PyRefinement(Refinement {
            nu: unwrap_signal(nu),
            force: unwrap_signal(force),
            stiffness: unwrap_signal(stiffness),
            w_a: unwrap_signal(w_a),
            cycles,
        })
    }
    /// The learned speed profile `nu(x)` (eq. 16), or None (`nu = 1`).
    #[getter]
    fn nu(&self) -> Option<PyPhaseSignal> {
        signal(&self.0.nu)
    }
    #[setter]
    fn set_nu(&mut self, s: Option<PyRef<'_, PyPhaseSignal>>) {
        self.0.nu = unwrap_signal(s);
    }
    /// Absolute and relative forces and torques along the phase (12-D), or None.
    #[getter]
    fn force(&self) -> Option<PyPhaseSignal> {
        signal(&self.0.force)
    }
    #[setter]
    fn set_force(&mut self, s: Option<PyRef<'_, PyPhaseSignal>>) {
        self.0.force = unwrap_signal(s);
    }
    /// The environment stiffness along the phase (6-D) [N/m], or None.
    #[getter]
    fn stiffness(&self) -> Option<PyPhaseSignal> {
        signal(&self.0.stiffness)
    }
    #[setter]
    fn set_stiffness(&mut self, s: Option<PyRef<'_, PyPhaseSignal>>) {
        self.0.stiffness = unwrap_signal(s);
    }
    /// The absolute-task weight `W_a` along the phase (6-D), or None.
    #[getter]
    fn w_a(&self) -> Option<PyPhaseSignal> {
        signal(&self.0.w_a)
    }
    #[setter]
    fn set_w_a(&mut self, s: Option<PyRef<'_, PyPhaseSignal>>) {
        self.0.w_a = unwrap_signal(s);
    }
    /// Refinement cycles applied (eq. 19-20).
    #[getter]
    fn cycles(&self) -> u32 {
        self.0.cycles
    }
    #[setter]
    fn set_cycles(&mut self, cycles: u32) {
        self.0.cycles = cycles;
    }
    /// The refinement as JSON (the skill file's `refinement` object).
    fn to_json(&self) -> String {
        serde_json::to_string(&self.0).expect("a refinement always serialises")
    }
    /// Parses a skill file's `refinement` object (signals validated by `Skill`'s setter).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self(serde_json::from_str(text).map_err(value_error)?))
    }
    fn __repr__(&self) -> String {
        let dim = |s: &Option<PhaseSignal>| match s {
            Some(s) => format!("{}-D", s.dim()),
            None => "None".into(),
        };
        format!(
            "Refinement(cycles={}, nu={}, force={}, stiffness={}, w_a={})",
            self.0.cycles,
            dim(&self.0.nu),
            dim(&self.0.force),
            dim(&self.0.stiffness),
            dim(&self.0.w_a)
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySkill>()?;
    m.add_class::<PySegment>()?;
    m.add_class::<PyGripperEvent>()?;
    m.add_class::<PyInitialConfiguration>()?;
    m.add_class::<PyRefinement>()?;
    m.add_function(wrap_pyfunction!(load_skill, m)?)?;
    Ok(())
}
