//! `pbd.learn`: learning from observation (mirrors `pbd-learn`, same names).
//!
//! The pipeline step by step for notebooks: read or generate demonstrations, map them to
//! absolute/relative coordinates (`observe_demo`), run the whole pipeline (`learn`) and inspect
//! every intermediate result as numpy arrays, score against the synthetic ground truth.
//! Quaternions are `(w, x, y, z)`; bad input raises `ValueError` with the Rust error's message.

use crate::convert::{matrix, value_error};
use numpy::{AllowTypeChange, PyArray1, PyArray2};
use pbd_dualarm::{CoopPose, Pose};
use pbd_learn as pl;
use pbd_learn::config::{load_model, ConfigSettings};
use pbd_learn::embedded;
use pbd_learn::evaluate::{boundary_error, coop_rmse, nominal_boundaries, PathRef, PoseError};
use pbd_learn::pipeline::{arms_of, LearnSettings};
use pbd_learn::synth::{SynthSettings, TruthFile};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

type A1<'py> = Bound<'py, PyArray1<f64>>;
type A2<'py> = Bound<'py, PyArray2<f64>>;

fn a1<'py>(py: Python<'py>, v: impl IntoIterator<Item = f64>) -> A1<'py> {
    crate::convert::array1(py, v)
}

fn coop_dict<'py>(py: Python<'py>, times: &[f64], c: &[CoopPose]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = c.len();
    d.set_item("times", a1(py, times.iter().copied()))?;
    d.set_item("p_a", matrix(py, n, 3, |r, k| c[r].p_a[k]))?;
    d.set_item("q_a", matrix(py, n, 4, |r, k| c[r].q_a.to_array()[k]))?;
    d.set_item("p_r", matrix(py, n, 3, |r, k| c[r].p_r[k]))?;
    d.set_item("q_r", matrix(py, n, 4, |r, k| c[r].q_r.to_array()[k]))?;
    let arms = arms_of(c);
    arms_into(py, &d, &arms)?;
    Ok(d)
}

fn arms_into(py: Python<'_>, d: &Bound<'_, PyDict>, arms: &[[Pose; 2]]) -> PyResult<()> {
    let n = arms.len();
    for (i, name) in ["1", "2"].iter().enumerate() {
        d.set_item(format!("p{name}"), matrix(py, n, 3, |r, k| arms[r][i].p[k]))?;
        d.set_item(
            format!("q{name}"),
            matrix(py, n, 4, |r, k| arms[r][i].q.to_array()[k]),
        )?;
    }
    Ok(())
}

/// One demonstration: time stamps, 8 joint angles per sample, the subject's arm model.
#[pyclass(module = "pbd.learn", name = "Demo")]
#[derive(Clone)]
pub struct PyDemo(pl::Demo);

#[pymethods]
impl PyDemo {
    /// A name for messages (the file name or the generator id).
    #[getter]
    fn name(&self) -> String {
        self.0.name.clone()
    }
    /// Free text from the file's `subject` field.
    #[getter]
    fn subject(&self) -> String {
        self.0.subject.clone()
    }
    /// Time stamps (K,) in s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> A1<'py> {
        a1(py, self.0.times.iter().copied())
    }
    /// Joint angles (K, 8): left theta_1..4, right theta_1..4 (rad).
    #[getter]
    fn angles<'py>(&self, py: Python<'py>) -> A2<'py> {
        let a = &self.0.angles;
        matrix(py, a.len(), 8, |r, c| a[r][c])
    }
    /// `(left, right)` upper-arm lengths (m).
    #[getter]
    fn upper_arm(&self) -> (f64, f64) {
        (
            self.0.model.arms[0].upper_arm,
            self.0.model.arms[1].upper_arm,
        )
    }
    /// `(left, right)` forearm lengths, elbow to grasp point (m).
    #[getter]
    fn forearm(&self) -> (f64, f64) {
        (self.0.model.arms[0].forearm, self.0.model.arms[1].forearm)
    }
    /// Duration from the first to the last sample [s].
    fn duration(&self) -> f64 {
        self.0.duration()
    }
    /// Wrist poses from the human model, robot base frame: dict with `p1, q1, p2, q2` (K, 3/4).
    fn wrist_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let arms: Vec<[Pose; 2]> = self
            .0
            .angles
            .iter()
            .map(|a| self.0.model.wrist_poses(a))
            .collect();
        let d = PyDict::new(py);
        d.set_item("times", a1(py, self.0.times.iter().copied()))?;
        arms_into(py, &d, &arms)?;
        Ok(d)
    }
    /// The demonstration in the `pbd-demo` text format.
    fn to_text(&self) -> String {
        pl::write_demo(&self.0)
    }
    /// Writes the demonstration in the `pbd-demo` text format to `path`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        pl::format::save_demo(&self.0, &path).map_err(value_error)
    }
    fn __len__(&self) -> usize {
        self.0.times.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Demo({:?}, {} samples, {:.2} s)",
            self.0.name,
            self.0.times.len(),
            self.0.duration()
        )
    }
}

/// Reads a `.demo` file (typed errors with line and column become ValueError).
#[pyfunction]
fn read_demo(path: PathBuf) -> PyResult<PyDemo> {
    pl::read_demo(&path).map(PyDemo).map_err(value_error)
}

/// Parses demonstration text.
#[pyfunction]
#[pyo3(signature = (text, name="<string>"))]
fn parse_demo(text: &str, name: &str) -> PyResult<PyDemo> {
    pl::parse_demo(text, name).map(PyDemo).map_err(value_error)
}

/// Reads every `*.demo` file of a directory, in name order.
#[pyfunction]
fn read_demo_dir(path: PathBuf) -> PyResult<Vec<PyDemo>> {
    Ok(pl::read_demo_dir(&path)
        .map_err(value_error)?
        .into_iter()
        .map(PyDemo)
        .collect())
}

/// A synthetic demo set with its ground truth.
#[pyclass(module = "pbd.learn", name = "DemoSet")]
pub struct PyDemoSet {
    set: pl::synth::DemoSet,
    settings: SynthSettings,
}

#[pymethods]
impl PyDemoSet {
    /// The demonstrations of the set.
    #[getter]
    fn demos(&self) -> Vec<PyDemo> {
        self.set.demos.iter().cloned().map(PyDemo).collect()
    }
    /// The seed the set was generated from.
    #[getter]
    fn seed(&self) -> u64 {
        self.set.seed
    }
    /// Ground-truth segment boundaries on the nominal time axis (s).
    fn truth_boundaries(&self) -> Vec<f64> {
        nominal_boundaries(&self.set.truth)
    }
    /// Each demo's intended TCP poses (dict per demo: `times, p1, q1, p2, q2`).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for t in &self.set.truth {
            let d = PyDict::new(py);
            let n = t.tcp.len();
            d.set_item("times", a1(py, t.times.iter().copied()))?;
            d.set_item("p1", matrix(py, n, 3, |r, k| t.tcp[r][k]))?;
            d.set_item("q1", matrix(py, n, 4, |r, k| t.tcp[r][3 + k]))?;
            d.set_item("p2", matrix(py, n, 3, |r, k| t.tcp[r][7 + k]))?;
            d.set_item("q2", matrix(py, n, 4, |r, k| t.tcp[r][10 + k]))?;
            d.set_item("boundaries", t.boundaries.clone())?;
            out.append(d)?;
        }
        Ok(out)
    }
    /// The canonical task (no warps, no deviations) sampled at `rate` Hz.
    #[pyo3(signature = (rate=100.0))]
    fn canonical<'py>(&self, py: Python<'py>, rate: f64) -> PyResult<Bound<'py, PyDict>> {
        let (t, c, b) = self.set.task.canonical(rate);
        let d = coop_dict(py, &t, &c)?;
        d.set_item("boundaries", b)?;
        Ok(d)
    }
    /// Writes the `.demo` files and `truth.json` into `path`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.set.save(&path, &self.settings).map_err(value_error)
    }
    /// Scores a learned skill against this set's ground truth: `averaging_ratio` (nominal path
    /// RMSE / mean single-demo RMSE, both wrists, against the canonical task path),
    /// `nominal_rmse`, `single_rmse`, `segmentation_error_s`, `labels_match`, the initial
    /// configuration's figures and the insertion-point errors.
    fn score<'py>(&self, py: Python<'py>, learned: &PyLearned) -> PyResult<Bound<'py, PyDict>> {
        let l = &learned.0;
        let (_, canon, _) = self.set.task.canonical(100.0);
        let path = PathRef::new(&arms_of(&canon));
        let single =
            l.observed.iter().map(|o| path.rmse(&o.arms)).sum::<f64>() / l.observed.len() as f64;
        let nominal = coop_rmse(&path, &l.smoothed.coop);
        let learned_b: Vec<f64> = l.skill.segments.iter().skip(1).map(|s| s.t_start).collect();
        let d = PyDict::new(py);
        d.set_item("averaging_ratio", nominal / single)?;
        d.set_item("nominal_rmse", nominal)?;
        d.set_item("single_rmse", single)?;
        d.set_item(
            "segmentation_error_s",
            boundary_error(&nominal_boundaries(&self.set.truth), &learned_b),
        )?;
        let labels: Vec<&str> = l.skill.segments.iter().map(|s| s.label.as_str()).collect();
        d.set_item("labels_match", labels == pl::synth::TASK_LABELS)?;
        let ic = &l.skill.initial_configuration;
        d.set_item("limit_margin_deg", ic.min_limit_margin_deg)?;
        d.set_item("naive_limit_margin_deg", ic.naive.min_limit_margin_deg)?;
        d.set_item("manipulability", ic.min_manipulability)?;
        d.set_item("naive_manipulability", ic.naive.min_manipulability)?;
        d.set_item("manipulability_threshold", ic.manipulability_threshold)?;
        d.set_item("tracking_error_m", ic.max_position_error)?;
        // both initial configurations on the ground-truth task (what refinement converges to)
        let model = embedded::default_model().map_err(value_error)?;
        let (_, gt10, _) = self.set.task.canonical(10.0);
        let gt_path = arms_of(&gt10);
        let cs = ConfigSettings::default();
        let chosen =
            pl::config::track_from(&model, &ic.q, &gt_path, &cs, false).map_err(value_error)?;
        let naive = pl::config::track_from(&model, &pl::config::HOME_Q, &gt_path, &cs, true)
            .map_err(value_error)?;
        d.set_item("truth_limit_margin_deg", chosen.min_limit_margin_deg)?;
        d.set_item("truth_naive_limit_margin_deg", naive.min_limit_margin_deg)?;
        d.set_item("truth_tracking_error_m", chosen.max_position_error)?;
        let e = pl::evaluate::insertion_errors(&l.skill.dmp, &l.skill.segments, &self.set.task)
            .map_err(value_error)?;
        d.set_item("relative_insertion", pose_error(py, &e.relative_insertion)?)?;
        d.set_item("absolute_insertion", pose_error(py, &e.absolute_insertion)?)?;
        Ok(d)
    }
    fn __len__(&self) -> usize {
        self.set.demos.len()
    }
}

fn pose_error<'py>(py: Python<'py>, e: &Option<PoseError>) -> PyResult<Option<Bound<'py, PyDict>>> {
    let Some(e) = e else { return Ok(None) };
    let d = PyDict::new(py);
    d.set_item("absolute_position_m", e.absolute_position)?;
    d.set_item("absolute_orientation_deg", e.absolute_orientation_deg)?;
    d.set_item("relative_position_m", e.relative_position)?;
    d.set_item("relative_orientation_deg", e.relative_orientation_deg)?;
    Ok(Some(d))
}

/// `n_demos` synthetic demonstrations of the reference task (30 Hz, tracker noise, time
/// warps, pauses, dropped frames) with their ground truth.
#[pyfunction]
#[pyo3(signature = (seed=1, n_demos=5))]
fn generate(seed: u64, n_demos: usize) -> PyDemoSet {
    let settings = SynthSettings {
        n_demos,
        ..Default::default()
    };
    PyDemoSet {
        set: pl::synth::generate(seed, &settings),
        settings,
    }
}

fn settings(rate: f64, n_basis: usize, smoothing: f64) -> LearnSettings {
    LearnSettings::default()
        .with_rate(rate)
        .with_basis(n_basis)
        .with_smoothing(smoothing)
}

/// Steps 1-2 for one demo: outlier filter, uniform resampling, human model, eq. 1-5.
/// Returns a dict with `times, p_a, q_a, p_r, q_r, p1, q1, p2, q2, outliers`.
#[pyfunction]
#[pyo3(signature = (demo, *, rate=30.0))]
fn observe_demo<'py>(py: Python<'py>, demo: &PyDemo, rate: f64) -> PyResult<Bound<'py, PyDict>> {
    let o = pl::pipeline::observe_demo(&demo.0, &LearnSettings::default().with_rate(rate))
        .map_err(value_error)?;
    let d = coop_dict(py, &o.times, &o.coop)?;
    d.set_item("outliers", o.outliers)?;
    Ok(d)
}

/// Everything the pipeline computed.
#[pyclass(module = "pbd.learn", name = "Learned")]
pub struct PyLearned(pl::Learned);

#[pymethods]
impl PyLearned {
    /// The skill file (JSON text).
    fn skill_json(&self) -> String {
        self.0.skill.to_json()
    }
    /// The learned skill (`pbd.learn.Skill`, as `save` writes it).
    #[getter]
    fn skill(&self) -> crate::skill::PySkill {
        crate::skill::PySkill(self.0.skill.clone())
    }
    /// The bi-manual SS-DMP alone (`pbd.dmp.BimanualDmp.from_json` reads it).
    fn dmp_json(&self) -> String {
        self.0.skill.dmp.to_json()
    }
    /// Writes the skill file to `path`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.0.skill.save(&path).map_err(value_error)
    }
    /// Each demo after steps 1-2 (list of dicts as `observe_demo`).
    fn observed<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for o in &self.0.observed {
            let d = coop_dict(py, &o.times, &o.coop)?;
            d.set_item("name", o.name.clone())?;
            d.set_item("outliers", o.outliers)?;
            out.append(d)?;
        }
        Ok(out)
    }
    /// Step 3: every demo on the reference samples (list of dicts) with its aligned times
    /// (`demo_times`) and the nominal time of each reference sample (`times`).
    fn aligned<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let a = &self.0.aligned;
        let out = PyList::empty(py);
        for (seq, t) in a.demos.iter().zip(&a.demo_times) {
            let d = coop_dict(py, &a.times, seq)?;
            d.set_item("demo_times", a1(py, t.iter().copied()))?;
            out.append(d)?;
        }
        Ok(out)
    }
    /// Step 4: the nominal mean before smoothing, with the spread (`spread_p_a` (M, 3), ...).
    fn nominal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = &self.0.nominal;
        let d = coop_dict(py, &n.times, &n.coop)?;
        let m = n.times.len();
        d.set_item("spread_p_a", matrix(py, m, 3, |r, k| n.spread.p_a[r][k]))?;
        d.set_item("spread_p_r", matrix(py, m, 3, |r, k| n.spread.p_r[r][k]))?;
        d.set_item("spread_q_a", a1(py, n.spread.q_a.iter().copied()))?;
        d.set_item("spread_q_r", a1(py, n.spread.q_r.iter().copied()))?;
        d.set_item("spread_time", a1(py, n.spread.time.iter().copied()))?;
        Ok(d)
    }
    /// Step 5: the smoothed nominal (what the DMPs encode).
    fn smoothed<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        coop_dict(py, &self.0.smoothed.times, &self.0.smoothed.coop)
    }
    /// Step 6: the segments (list of dicts: label, t_start, t_end, x_start, x_end).
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for s in &self.0.skill.segments {
            let d = PyDict::new(py);
            d.set_item("label", s.label.clone())?;
            d.set_item("t_start", s.t_start)?;
            d.set_item("t_end", s.t_end)?;
            d.set_item("x_start", s.x_start)?;
            d.set_item("x_end", s.x_end)?;
            out.append(d)?;
        }
        Ok(out)
    }
    /// Step 7: the DMP played at nominal speed every `dt` seconds.
    #[pyo3(signature = (dt=0.01))]
    fn rollout<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyDict>> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(value_error(format!("dt = {dt:?} must be > 0")));
        }
        let (t, c) = pl::pipeline::rollout(&self.0.skill.dmp, dt, self.0.skill.dmp.tau())
            .map_err(value_error)?;
        coop_dict(py, &t, &c)
    }
    /// Step 8: the initial configuration and its figures (plus `naive`, and the joint
    /// trajectory along the path as `trajectory` (P, 15)).
    fn initial_configuration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let ic = &self.0.skill.initial_configuration;
        let d = PyDict::new(py);
        d.set_item("joint_names", ic.joint_names.clone())?;
        d.set_item("q", a1(py, ic.q.iter().copied()))?;
        d.set_item("min_limit_margin_deg", ic.min_limit_margin_deg)?;
        d.set_item("tightest_joint", ic.tightest_joint.clone())?;
        d.set_item("min_manipulability", ic.min_manipulability)?;
        d.set_item("manipulability_threshold", ic.manipulability_threshold)?;
        d.set_item("max_position_error", ic.max_position_error)?;
        d.set_item("max_orientation_error_deg", ic.max_orientation_error_deg)?;
        let n = PyDict::new(py);
        n.set_item("q", a1(py, ic.naive.q0.iter().copied()))?;
        n.set_item("min_limit_margin_deg", ic.naive.min_limit_margin_deg)?;
        n.set_item("tightest_joint", ic.naive.tightest_joint.clone())?;
        n.set_item("min_manipulability", ic.naive.min_manipulability)?;
        d.set_item("naive", n)?;
        Ok(d)
    }
    /// Wall time of each stage (s).
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (s, t) in &self.0.timings {
            d.set_item(format!("{s:?}").to_lowercase(), *t)?;
        }
        Ok(d)
    }
}

/// Runs the whole pipeline on a list of demos (steps 1-8) and returns a `Learned`.
#[pyfunction]
#[pyo3(signature = (demos, *, urdf=None, rate=30.0, n_basis=80, smoothing=0.1))]
fn learn(
    demos: Vec<PyRef<'_, PyDemo>>,
    urdf: Option<PathBuf>,
    rate: f64,
    n_basis: usize,
    smoothing: f64,
) -> PyResult<PyLearned> {
    let demos: Vec<pl::Demo> = demos.iter().map(|d| d.0.clone()).collect();
    let (model, urdf_name) = match urdf {
        Some(p) => (
            load_model(&p).map_err(value_error)?,
            p.display().to_string(),
        ),
        None => (
            embedded::default_model().map_err(value_error)?,
            embedded::DEFAULT_URDF_NAME.to_string(),
        ),
    };
    let l = pl::learn(
        &demos,
        &settings(rate, n_basis, smoothing),
        &ConfigSettings::default(),
        &model,
        &urdf_name,
        &mut |_, _, _| {},
    )
    .map_err(value_error)?;
    Ok(PyLearned(l))
}

/// Scores a skill file (JSON text) against a demo set's `truth.json`: insertion-point errors
/// and segmentation (dict).
#[pyfunction]
fn evaluate_skill<'py>(
    py: Python<'py>,
    skill_json: &str,
    truth_path: PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    let skill = pl::Skill::from_json(skill_json).map_err(value_error)?;
    let truth = TruthFile::load(&truth_path).map_err(value_error)?;
    evaluation_dict(py, &skill, &truth)
}

fn evaluation_dict<'py>(
    py: Python<'py>,
    skill: &pl::Skill,
    truth: &TruthFile,
) -> PyResult<Bound<'py, PyDict>> {
    let e = pl::evaluate::evaluate(skill, truth).map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item(
        "relative_insertion",
        pose_error(py, &e.insertion.relative_insertion)?,
    )?;
    d.set_item(
        "absolute_insertion",
        pose_error(py, &e.insertion.absolute_insertion)?,
    )?;
    d.set_item("segmentation_error_s", e.segmentation_error_s)?;
    d.set_item("truth_boundaries", e.truth_boundaries)?;
    d.set_item("learned_boundaries", e.learned_boundaries)?;
    d.set_item("labels", e.labels)?;
    d.set_item("labels_match", e.labels_match)?;
    Ok(d)
}

/// The embedded default demos (`data/demos`, or the demo set in `demo_dir` with its
/// `truth.json`) -> skill file -> its error at the two insertion points against ground truth.
/// Writes the skill to `output` (default `skill.json` in the working directory) and returns
/// the evaluation dict (plus `skill_path`, `runtime_s`, initial-configuration figures).
#[pyfunction]
#[pyo3(signature = (demo_dir=None, output=None))]
fn run_embedded_demo<'py>(
    py: Python<'py>,
    demo_dir: Option<PathBuf>,
    output: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let out = output.unwrap_or_else(|| PathBuf::from("skill.json"));
    let t0 = std::time::Instant::now();
    let (demos, truth) = match &demo_dir {
        Some(dir) => (
            pl::read_demo_dir(dir).map_err(value_error)?,
            TruthFile::load(&dir.join("truth.json")).map_err(value_error)?,
        ),
        None => (
            embedded::demos().map_err(value_error)?,
            embedded::truth().map_err(value_error)?,
        ),
    };
    let model = embedded::default_model().map_err(value_error)?;
    let l = pl::learn(
        &demos,
        &LearnSettings::default(),
        &ConfigSettings::default(),
        &model,
        embedded::DEFAULT_URDF_NAME,
        &mut |_, _, _| {},
    )
    .map_err(value_error)?;
    let runtime = t0.elapsed().as_secs_f64();
    if let Some(p) = out.parent() {
        std::fs::create_dir_all(p).map_err(|e| value_error(format!("{}: {e}", p.display())))?;
    }
    l.skill.save(&out).map_err(value_error)?;
    let d = evaluation_dict(py, &l.skill, &truth)?;
    d.set_item("skill_path", out.display().to_string())?;
    d.set_item("runtime_s", runtime)?;
    d.set_item(
        "limit_margin_deg",
        l.skill.initial_configuration.min_limit_margin_deg,
    )?;
    d.set_item(
        "min_manipulability",
        l.skill.initial_configuration.min_manipulability,
    )?;
    Ok(d)
}

pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "learn")?;
    m.add_class::<PyDemo>()?;
    m.add_class::<PyDemoSet>()?;
    m.add_class::<PyLearned>()?;
    m.add_function(wrap_pyfunction!(read_demo, &m)?)?;
    m.add_function(wrap_pyfunction!(parse_demo, &m)?)?;
    m.add_function(wrap_pyfunction!(read_demo_dir, &m)?)?;
    m.add_function(wrap_pyfunction!(generate, &m)?)?;
    m.add_function(wrap_pyfunction!(observe_demo, &m)?)?;
    m.add_function(wrap_pyfunction!(learn, &m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_skill, &m)?)?;
    m.add_function(wrap_pyfunction!(run_embedded_demo, &m)?)?;
    m.add_function(wrap_pyfunction!(blend, &m)?)?;
    m.add_function(wrap_pyfunction!(tangents, &m)?)?;
    m.add_function(wrap_pyfunction!(w_a_schedule, &m)?)?;
    m.add_class::<PyStiffnessEstimator>()?;
    crate::skill::register(&m)?;
    m.add("SKILL_FORMAT_VERSION", pl::skill::SKILL_FORMAT_VERSION)?;
    m.add("DEMO_FORMAT_VERSION", pl::format::DEMO_FORMAT_VERSION)?;
    // the plant's start posture (wire joint order), the naive initial configuration
    m.add("HOME_Q", pl::config::HOME_Q.to_vec())?;
    parent.add_submodule(&m)?;
    Ok(())
}

type R2<'py> = numpy::PyArrayLike2<'py, f64, AllowTypeChange>;

/// A `(K, ...)` cooperative path from its four arrays (`p_a (K,3)`, `q_a (K,4)`, `p_r (K,3)`,
/// `q_r (K,4)`).
fn coop_path(what: &str, p: (R2<'_>, R2<'_>, R2<'_>, R2<'_>)) -> PyResult<Vec<CoopPose>> {
    use crate::convert::{quats, rows};
    let pa = rows(&format!("{what} p_a"), &p.0, Some(3))?;
    let qa = quats(&format!("{what} q_a"), &p.1)?;
    let pr = rows(&format!("{what} p_r"), &p.2, Some(3))?;
    let qr = quats(&format!("{what} q_r"), &p.3)?;
    let k = pa.len();
    if qa.len() != k || pr.len() != k || qr.len() != k {
        return Err(value_error(format!(
            "{what}: p_a, q_a, p_r, q_r must have the same length"
        )));
    }
    Ok((0..k)
        .map(|i| CoopPose {
            p_a: nalgebra::Vector3::from_column_slice(&pa[i]),
            q_a: qa[i],
            p_r: nalgebra::Vector3::from_column_slice(&pr[i]),
            q_r: qr[i],
        })
        .collect())
}

/// Eq. 19-20 (corrected) per arm for a whole path: the nominal `(p_a, q_a, p_r, q_r)` and the
/// measured path at the same phases blended with weight `zeta` in [0, 1] (1 = the measured
/// path). With `zeta_relative` the relative task then takes that weight instead, arm 1 staying
/// where the arms' blend put it (teach mode's blend where the parts are joined,
/// docs/teaching.md). Returns a dict of `(K, 3|4)` arrays `p_a, q_a, p_r, q_r` (plus arm
/// poses).
#[pyfunction]
#[pyo3(signature = (nominal, measured, zeta=0.8, zeta_relative=None))]
fn blend<'py>(
    py: Python<'py>,
    nominal: (R2<'_>, R2<'_>, R2<'_>, R2<'_>),
    measured: (R2<'_>, R2<'_>, R2<'_>, R2<'_>),
    zeta: f64,
    zeta_relative: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    for (name, z) in [("zeta", Some(zeta)), ("zeta_relative", zeta_relative)] {
        if let Some(z) = z.filter(|z| !(z.is_finite() && (0.0..=1.0).contains(z))) {
            return Err(value_error(format!("{name} must be in [0, 1], got {z:?}")));
        }
    }
    let n = coop_path("nominal", nominal)?;
    let m = coop_path("measured", measured)?;
    if n.len() != m.len() {
        return Err(value_error(format!(
            "nominal has {} samples, measured {}",
            n.len(),
            m.len()
        )));
    }
    let out: Vec<CoopPose> = n
        .iter()
        .zip(&m)
        .map(|(a, b)| {
            let arms = pl::refine::blend(a, b, zeta);
            match zeta_relative {
                Some(z) => pl::refine::blend_relative(&arms, a, b, z),
                None => arms,
            }
        })
        .collect();
    let times: Vec<f64> = (0..out.len()).map(|k| k as f64).collect();
    coop_dict(py, &times, &out)
}

/// The `W_a` schedule (eq. 28-32; paper section V) at nominal times `times` (s, increasing)
/// from the absolute force magnitudes `f_a` (N) recorded there: `low` until the rise, a
/// quintic smooth-step of `ramp_s` ending `lead_s` before the first time the running median
/// of `|F_a|` over `median_s` reaches `onset_force`, 1 after. `None` without absolute contact.
#[pyfunction]
#[pyo3(signature = (times, f_a, *, onset_force=5.0, median_s=0.3, lead_s=0.5, ramp_s=2.0, low=0.05))]
#[allow(clippy::too_many_arguments)]
fn w_a_schedule<'py>(
    py: Python<'py>,
    times: numpy::PyArrayLike1<'_, f64, AllowTypeChange>,
    f_a: numpy::PyArrayLike1<'_, f64, AllowTypeChange>,
    onset_force: f64,
    median_s: f64,
    lead_s: f64,
    ramp_s: f64,
    low: f64,
) -> PyResult<Option<A1<'py>>> {
    let s = pl::refine::WaSettings {
        onset_force,
        median_s,
        lead_s,
        ramp_s,
        low,
    };
    let t = crate::convert::vec1("times", &times, None)?;
    let f = crate::convert::vec1("f_a", &f_a, Some(t.len()))?;
    let w = pl::refine::w_a_schedule(&t, &f, &s).map_err(value_error)?;
    Ok(w.map(|w| crate::convert::array1(py, w)))
}

/// Eq. 18's path directions per sample, `(K, 12)`: the unit positional tangent over
/// `[p_a; p_r]` and the unit rotation axis over `[w_a; w_r]`, each the chord to the first
/// sample at least `min_step` (m / rad) away (bridging pauses; zeros if the path never moves
/// that far).
#[pyfunction]
#[pyo3(signature = (path, min_step=0.03))]
fn tangents<'py>(
    py: Python<'py>,
    path: (R2<'_>, R2<'_>, R2<'_>, R2<'_>),
    min_step: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if !(min_step.is_finite() && min_step > 0.0 && min_step <= 1.0) {
        return Err(value_error(format!(
            "min_step must be in (0, 1], got {min_step:?}"
        )));
    }
    let c = coop_path("path", path)?;
    let t = pl::refine::tangents(&c, [min_step, min_step]);
    Ok(matrix(py, t.len(), 12, |r, k| t[r][k]))
}

/// The environment-stiffness estimator of eq. 25 (exponentially weighted least squares over
/// the last `window` samples, forgetting factor `alpha_s`; contact starts above
/// `contact_force` N and the contact position is estimated with the stiffness).
#[pyclass(module = "pbd.learn", name = "StiffnessEstimator")]
pub struct PyStiffnessEstimator {
    inner: pl::refine::StiffnessEstimator,
}

#[pymethods]
impl PyStiffnessEstimator {
    #[new]
    #[pyo3(signature = (alpha_s=0.95, window=40, contact_force=2.0, min_displacement=1e-4))]
    fn new(
        alpha_s: f64,
        window: usize,
        contact_force: f64,
        min_displacement: f64,
    ) -> PyResult<Self> {
        let s = pl::refine::EstimatorSettings {
            alpha_s,
            window,
            contact_force,
            min_displacement,
        };
        Ok(Self {
            inner: pl::refine::StiffnessEstimator::new(s).map_err(value_error)?,
        })
    }

    /// Adds one sample (position (3,) in m, force on the environment (3,) in N); returns the
    /// diagonal stiffness estimate (3,) in N/m.
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        p: numpy::PyArrayLike1<'_, f64, AllowTypeChange>,
        f: numpy::PyArrayLike1<'_, f64, AllowTypeChange>,
    ) -> PyResult<A1<'py>> {
        let p = crate::convert::vector3("p", &p)?;
        let f = crate::convert::vector3("f", &f)?;
        if p.iter().chain(f.iter()).any(|x| !x.is_finite()) {
            return Err(value_error("p and f must be finite"));
        }
        Ok(a1(py, self.inner.update(&p, &f)))
    }

    /// Runs [`update`] over `(N, 3)` positions and forces; returns the `(N, 3)` estimates.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        p: R2<'_>,
        f: R2<'_>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = crate::convert::rows("p", &p, Some(3))?;
        let f = crate::convert::rows("f", &f, Some(3))?;
        if p.len() != f.len() {
            return Err(value_error("p and f must have the same length"));
        }
        if p.iter().chain(&f).flatten().any(|x| !x.is_finite()) {
            return Err(value_error("p and f must be finite"));
        }
        let out: Vec<[f64; 3]> = p
            .iter()
            .zip(&f)
            .map(|(a, b)| {
                self.inner.update(
                    &nalgebra::Vector3::from_column_slice(a),
                    &nalgebra::Vector3::from_column_slice(b),
                )
            })
            .collect();
        Ok(matrix(py, out.len(), 3, |r, k| out[r][k]))
    }

    /// Where contact was detected (the force threshold), or None.
    #[getter]
    fn contact_onset(&self) -> Option<(f64, f64, f64)> {
        self.inner.contact_onset().map(|p| (p[0], p[1], p[2]))
    }
}
