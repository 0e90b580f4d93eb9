//! The skill file (JSON, versioned; schema in `docs/skill-file.md`): forward and reverse
//! SS-DMPs of the absolute and relative coordinates, the task plan, the per-phase spread,
//! the initial configuration, provenance, and room for what refinement adds (nu weights,
//! force and stiffness profiles, the W_a schedule).

use crate::config::{ConfigResult, ConfigSettings, PathReport};
use crate::pipeline::{LearnSettings, Segment};
use crate::LearnError;
use pbd_dmp::{BimanualDmp, PhaseSignal};
use serde::{Deserialize, Serialize};

/// Version written by [`Skill::to_json`] and the only one [`Skill::from_json`] reads.
pub const SKILL_FORMAT_VERSION: u32 = 1;
/// The `format` tag of a skill file.
pub const SKILL_FORMAT: &str = "pbd-skill";

/// Per-phase spread of the demonstrations around the nominal (the refinement tube's bound).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpread {
    /// Phase `x` of each entry (eq. 10; decreasing from 1).
    pub phase: Vec<f64>,
    /// Nominal time of each entry (s).
    pub time: Vec<f64>,
    /// Standard deviation of `p_a` and `p_r` per axis (m).
    pub p_a: Vec<[f64; 3]>,
    pub p_r: Vec<[f64; 3]>,
    /// RMS angular deviation of `q_a` and `q_r` (rad).
    pub q_a: Vec<f64>,
    pub q_r: Vec<f64>,
    /// Standard deviation of the demos' aligned time stamps (s).
    pub time_spread: Vec<f64>,
}

/// The robot's initial configuration and what it achieves along the learned task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConfiguration {
    pub joint_names: Vec<String>,
    /// Joint positions (rad), `joint_names` order.
    pub q: Vec<f64>,
    pub min_limit_margin_deg: f64,
    pub tightest_joint: String,
    pub min_manipulability: f64,
    pub manipulability_threshold: f64,
    /// Smallest distance of a shoulder, elbow or wrist alignment over the task (deg,
    /// `crate::config::alignments`); absent in skills written before it existed.
    #[serde(default)]
    pub min_alignment_margin_deg: Option<f64>,
    pub max_position_error: f64,
    pub max_orientation_error_deg: f64,
    /// The same figures for the naive configuration (plant home pose, plain DLS).
    pub naive: PathReport,
    pub candidates: usize,
    pub feasible: usize,
    /// The joint-limit margin (deg) the search's QP kept while tracking the chosen
    /// configuration: the settings' margin, or a smaller one where no candidate tracked the
    /// task within tolerance at it (`crate::config::SEARCH_MARGIN_FALLBACK`); absent in skills
    /// written before it existed.
    #[serde(default)]
    pub search_margin_deg: Option<f64>,
    /// The joint path the configuration search tracked along the task from `q` (rows in
    /// `joint_names` order) at the phases `posture_phases` (decreasing from 1): a playback
    /// can steer its redundancy (null space, eq. 30) along it, away from the joint limits and
    /// wrist singularities the search avoided. Empty in skills written before it existed.
    #[serde(default)]
    pub posture: Vec<Vec<f64>>,
    #[serde(default)]
    pub posture_phases: Vec<f64>,
}

impl InitialConfiguration {
    /// From a search result; `phases` are the phases of the path samples the search tracked
    /// (one per row of its trajectory).
    pub fn from_result(r: &ConfigResult, s: &ConfigSettings, phases: Vec<f64>) -> Self {
        let posture = if phases.len() == r.chosen.trajectory.len() {
            r.chosen.trajectory.clone()
        } else {
            Vec::new()
        };
        let posture_phases = if posture.is_empty() {
            Vec::new()
        } else {
            phases
        };
        InitialConfiguration {
            joint_names: r.joint_names.clone(),
            q: r.chosen.q0.clone(),
            min_limit_margin_deg: r.chosen.min_limit_margin_deg,
            tightest_joint: r.chosen.tightest_joint.clone(),
            min_manipulability: r.chosen.min_manipulability,
            manipulability_threshold: s.manipulability_threshold,
            min_alignment_margin_deg: r.chosen.min_alignment_margin_deg,
            max_position_error: r.chosen.max_position_error,
            max_orientation_error_deg: r.chosen.max_orientation_error_deg,
            naive: r.naive.clone(),
            candidates: r.candidates,
            feasible: r.feasible,
            search_margin_deg: Some(r.margin_deg),
            posture,
            posture_phases,
        }
    }
}

/// What kinesthetic refinement adds later; all empty after learning from observation.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refinement {
    /// Learned speed profile `nu(x)` (eq. 16); absent means `nu = 1`.
    pub nu: Option<PhaseSignal>,
    /// Absolute and relative forces and torques along the phase (eq. 21-24), 12-D.
    pub force: Option<PhaseSignal>,
    /// Estimated effective environment stiffness along the phase (eq. 25), 6-D.
    pub stiffness: Option<PhaseSignal>,
    /// The `W_a` schedule (absolute-task weight) along the phase.
    pub w_a: Option<PhaseSignal>,
    /// Refinement cycles applied (eq. 19-20).
    pub cycles: u32,
}

impl Refinement {
    /// Each profile's name and whether the skill has it (`nu`, `force`, `stiffness`, `w_a`).
    pub fn profiles(&self) -> [(&'static str, bool); 4] {
        [
            ("nu", self.nu.is_some()),
            ("force", self.force.is_some()),
            ("stiffness", self.stiffness.is_some()),
            ("w_a", self.w_a.is_some()),
        ]
    }
}

/// One demonstration that went into the skill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoInfo {
    pub name: String,
    pub subject: String,
    pub samples: usize,
    pub duration_s: f64,
    /// Joint-angle samples replaced by the outlier filter.
    pub outliers: usize,
    /// DTW cost against the final reference.
    pub alignment_cost: f64,
}

/// Where the skill came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    pub tool: String,
    pub version: String,
    /// Seconds since the Unix epoch.
    pub created_unix: u64,
    pub demos: Vec<DemoInfo>,
    /// The medoid demo used as the first alignment reference.
    pub reference_demo: String,
    pub learn_settings: LearnSettings,
    pub config_settings: ConfigSettings,
    /// The robot description the configuration was optimised for.
    pub robot: String,
}

/// A gripper command along the task (for playback): both grippers open at the start of the
/// `release` segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperEvent {
    /// Phase at which the command is given (eq. 10).
    pub x: f64,
    /// Nominal time (s).
    pub t: f64,
    /// `"left"`, `"right"` or `"both"`.
    pub arm: String,
    /// `"open"` or `"close"`.
    pub action: String,
}

impl GripperEvent {
    /// The events implied by a task plan: open both grippers where `release` starts.
    pub fn from_segments(segments: &[Segment]) -> Vec<GripperEvent> {
        segments
            .iter()
            .filter(|s| s.label == "release")
            .map(|s| GripperEvent {
                x: s.x_start,
                t: s.t_start,
                arm: "both".into(),
                action: "open".into(),
            })
            .collect()
    }
}

/// A learned bi-manual skill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skill {
    pub format: String,
    pub format_version: u32,
    /// Conventions the numbers follow (free text, for readers of the file).
    pub conventions: String,
    /// Forward and time-reversed SS-DMPs, `first` = absolute, `second` = relative (eq. 1-16).
    pub dmp: BimanualDmp,
    /// The rough task plan.
    pub segments: Vec<Segment>,
    /// Gripper commands along the phase (the parts start grasped).
    #[serde(default)]
    pub gripper: Vec<GripperEvent>,
    pub spread: PhaseSpread,
    pub initial_configuration: InitialConfiguration,
    #[serde(default)]
    pub refinement: Refinement,
    pub provenance: Provenance,
}

/// The conventions string stored in every skill.
pub const CONVENTIONS: &str = "SI units; quaternions (w, x, y, z); world = robot base frame; \
arm 1 = left_tcp, arm 2 = right_tcp; p_a = (p1 + p2)/2, q_r = conj(q1) q2, q_a = q1 q_r^(1/2) \
with the half rotation exp(log(q_r)/2) on the branch given by the stored sign of q_r (eq. 5 is \
singular at the task's 180 deg relative rotation), p_r = R_a^T (p2 - p1); phase x = \
exp(-alpha_x t / tau)";

impl Skill {
    /// The phases `(start, end)` of the plan's first `relative insertion` (`start > end`).
    /// `None` without one.
    pub fn relative_insertion_phases(&self) -> Option<(f64, f64)> {
        self.segment_phases("relative insertion")
    }

    /// The phases `(start, end)` of the plan's first `absolute insertion` (`start > end`).
    /// `None` without one.
    pub fn absolute_insertion_phases(&self) -> Option<(f64, f64)> {
        self.segment_phases("absolute insertion")
    }

    fn segment_phases(&self, label: &str) -> Option<(f64, f64)> {
        self.segments
            .iter()
            .find(|s| s.label == label)
            .map(|s| (s.x_start, s.x_end))
    }

    /// The phases `(from, to)` where the parts are joined: from the end of the plan's first
    /// `relative insertion` to the first gripper event after it (the skill's final phase
    /// without one). `None` without a relative insertion.
    pub fn joined_phases(&self) -> Option<(f64, f64)> {
        let (_, from) = self.relative_insertion_phases()?;
        let to = self
            .gripper
            .iter()
            .map(|g| g.x)
            .filter(|&x| x < from)
            .fold(self.dmp.final_phase(), f64::max);
        Some((from, to))
    }

    /// The skill as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a skill always serialises")
    }

    /// Reads a skill; checks `format` and `format_version` first, then every field (the
    /// DMPs validate their own versions, sizes and finiteness).
    pub fn from_json(text: &str) -> Result<Self, LearnError> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| LearnError::Skill(e.to_string()))?;
        match v.get("format").and_then(|f| f.as_str()) {
            Some(SKILL_FORMAT) => {}
            other => {
                return Err(LearnError::Skill(format!(
                    "`format` is {other:?}, expected \"{SKILL_FORMAT}\""
                )))
            }
        }
        match v.get("format_version").and_then(|f| f.as_u64()) {
            Some(x) if x == u64::from(SKILL_FORMAT_VERSION) => {}
            Some(x) => {
                return Err(LearnError::FormatVersion {
                    what: "skill",
                    found: u32::try_from(x).unwrap_or(u32::MAX),
                    supported: SKILL_FORMAT_VERSION,
                })
            }
            None => return Err(LearnError::Skill("missing `format_version`".into())),
        }
        // from the text again (not the value): serde's errors then carry line and column
        let skill: Skill =
            serde_json::from_str(text).map_err(|e| LearnError::Skill(e.to_string()))?;
        skill.validate()?;
        Ok(skill)
    }

    /// The consistency checks a deserialised skill must pass beyond its types: lengths that
    /// must agree, finite numbers, times and phases in range, known gripper commands and the
    /// dimensions of the refinement profiles. The error names the field.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |what: String| Err(LearnError::Skill(what));
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let ic = &self.initial_configuration;
        let n = ic.joint_names.len();
        if ic.q.len() != n || !finite(&ic.q) {
            return bad(format!(
                "initial_configuration.q: {} values for {n} joints, or not finite",
                ic.q.len()
            ));
        }
        if ic.posture.iter().any(|r| r.len() != n || !finite(r))
            || ic.posture_phases.len() != ic.posture.len()
        {
            return bad(
                "initial_configuration.posture: rows of the joint count, one phase each".into(),
            );
        }
        let tau = self.dmp.tau();
        for (i, s) in self.segments.iter().enumerate() {
            let times_ok = s.t_start.is_finite()
                && s.t_end.is_finite()
                && 0.0 <= s.t_start
                && s.t_start <= s.t_end
                && s.t_end <= tau * (1.0 + 1e-9);
            let phases_ok = (0.0..=1.0).contains(&s.x_start)
                && (0.0..=1.0).contains(&s.x_end)
                && s.x_end <= s.x_start;
            if !times_ok || !phases_ok {
                return bad(format!(
                    "segments[{i}] `{}`: times must be 0 <= t_start <= t_end <= tau ({tau} s) and phases 1 >= x_start >= x_end >= 0",
                    s.label
                ));
            }
        }
        for (i, g) in self.gripper.iter().enumerate() {
            if !["left", "right", "both"].contains(&g.arm.as_str())
                || !["open", "close"].contains(&g.action.as_str())
                || !(0.0..=1.0).contains(&g.x)
                || !g.t.is_finite()
            {
                return bad(format!(
                    "gripper[{i}]: arm left/right/both, action open/close, x in [0, 1]"
                ));
            }
        }
        let sp = &self.spread;
        let m = sp.phase.len();
        let lengths = [
            sp.time.len(),
            sp.p_a.len(),
            sp.p_r.len(),
            sp.q_a.len(),
            sp.q_r.len(),
            sp.time_spread.len(),
        ];
        if lengths.iter().any(|&l| l != m) {
            return bad(format!(
                "spread: every column needs {m} entries (phase), got {lengths:?}"
            ));
        }
        let r = &self.refinement;
        for (name, signal, dim) in [
            ("nu", &r.nu, 1),
            ("force", &r.force, 12),
            ("stiffness", &r.stiffness, 6),
            ("w_a", &r.w_a, 6),
        ] {
            if let Some(s) = signal {
                if s.dim() != dim {
                    return bad(format!(
                        "refinement.{name}: {} dimensions, expected {dim}",
                        s.dim()
                    ));
                }
            }
        }
        Ok(())
    }

    /// Writes the skill file.
    pub fn save(&self, path: &std::path::Path) -> Result<(), LearnError> {
        std::fs::write(path, self.to_json()).map_err(|e| LearnError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Reads a skill file.
    pub fn load(path: &std::path::Path) -> Result<Self, LearnError> {
        let text = std::fs::read_to_string(path).map_err(|e| LearnError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text).map_err(|e| LearnError::InFile {
            path: path.display().to_string(),
            error: Box::new(e),
        })
    }
}
