//! Scoring a learned skill against the ground truth of synthetic demonstrations.

use crate::pipeline::{arms_of, coop_branch, rollout, Segment};
use crate::synth::{DemoTruth, Task};
use nalgebra::{SVector, Vector3};
use pbd_dmp::BimanualDmp;
use pbd_dualarm::arms_from_absolute_relative;
use pbd_dualarm::{CoopPose, Pose};
use serde::{Deserialize, Serialize};

type V6 = SVector<f64, 6>;

fn v6(a: &[Pose; 2]) -> V6 {
    V6::new(a[0].p.x, a[0].p.y, a[0].p.z, a[1].p.x, a[1].p.y, a[1].p.z)
}

/// A dense reference path for closest-point distances (both wrist positions, 6-D).
pub struct PathRef {
    points: Vec<V6>,
}

impl PathRef {
    pub fn new(arms: &[[Pose; 2]]) -> Self {
        PathRef {
            points: arms.iter().map(v6).collect(),
        }
    }

    /// Distance of a 6-D point to the polyline (m, both wrists jointly).
    pub fn distance(&self, x: &V6) -> f64 {
        let mut best = f64::INFINITY;
        for w in self.points.windows(2) {
            let d = w[1] - w[0];
            let l2 = d.norm_squared();
            let u = if l2 > 0.0 {
                ((x - w[0]).dot(&d) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            best = best.min((x - (w[0] + d * u)).norm_squared());
        }
        best.sqrt()
    }

    /// Path RMSE of a wrist-pose sequence: the RMS of each sample's distance to the path,
    /// divided by sqrt(2) (per-wrist RMS).
    pub fn rmse(&self, arms: &[[Pose; 2]]) -> f64 {
        let s: f64 = arms.iter().map(|a| self.distance(&v6(a)).powi(2)).sum();
        (s / (2.0 * arms.len() as f64)).sqrt()
    }
}

/// Boundary error: GT and learned boundaries matched in order when the counts agree, else
/// each GT boundary to its nearest learned one; returns the mean absolute error (s).
pub fn boundary_error(truth: &[f64], learned: &[f64]) -> f64 {
    if truth.is_empty() {
        return 0.0;
    }
    if truth.len() == learned.len() {
        return truth
            .iter()
            .zip(learned)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / truth.len() as f64;
    }
    truth
        .iter()
        .map(|t| {
            learned
                .iter()
                .map(|l| (l - t).abs())
                .fold(f64::INFINITY, f64::min)
                .min(10.0)
        })
        .sum::<f64>()
        / truth.len() as f64
}

/// Ground-truth boundaries on the nominal time axis: the mean over demos of each boundary's
/// time from the demo's first sample (the nominal time axis is the mean aligned time).
pub fn nominal_boundaries(truth: &[DemoTruth]) -> Vec<f64> {
    let nb = truth.iter().map(|t| t.boundaries.len()).min().unwrap_or(0);
    (0..nb)
        .map(|i| {
            truth
                .iter()
                .map(|t| t.boundaries[i] - t.span[0])
                .sum::<f64>()
                / truth.len() as f64
        })
        .collect()
}

/// Error of one cooperative pose against the ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseError {
    /// Absolute position error `|p_a - p_a*|` (m).
    pub absolute_position: f64,
    /// Absolute orientation error (deg).
    pub absolute_orientation_deg: f64,
    /// Relative position error in the world frame, `|R_a p_r - R_a* p_r*|` (m).
    pub relative_position: f64,
    /// Relative orientation error (deg).
    pub relative_orientation_deg: f64,
    /// Per-arm TCP position error `|p_i - p_i*|` (m), left then right.
    #[serde(default)]
    pub arm_position: [f64; 2],
    /// Per-arm TCP orientation error (deg), left then right.
    #[serde(default)]
    pub arm_orientation_deg: [f64; 2],
}

impl PoseError {
    pub fn between(c: &CoopPose, gt: &CoopPose) -> Self {
        let w = |c: &CoopPose| -> Vector3<f64> { c.q_a.rotate(&c.p_r) };
        // the same arm poses on the branch of eq. 5 closest to the ground truth
        let (a1, a2) = arms_from_absolute_relative(c);
        let cb = coop_branch(&a1, &a2, Some(&gt.q_a));
        let (g1, g2) = arms_from_absolute_relative(gt);
        let ang = |a: &Pose, g: &Pose| (a.q.conj() * g.q).angle().to_degrees();
        PoseError {
            arm_position: [(a1.p - g1.p).norm(), (a2.p - g2.p).norm()],
            arm_orientation_deg: [ang(&a1, &g1), ang(&a2, &g2)],
            absolute_position: (c.p_a - gt.p_a).norm(),
            absolute_orientation_deg: (cb.q_a.conj() * gt.q_a).angle().to_degrees(),
            relative_position: (w(c) - w(gt)).norm(),
            relative_orientation_deg: (c.q_r.conj() * gt.q_r).angle().to_degrees(),
        }
    }
}

/// The skill's error at the two insertion points: the DMP played at nominal speed is read at
/// the end of the learned `relative insertion` and `absolute insertion` segments.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InsertionErrors {
    pub relative_insertion: Option<PoseError>,
    pub absolute_insertion: Option<PoseError>,
}

pub fn insertion_errors(
    dmp: &BimanualDmp,
    segments: &[Segment],
    task: &Task,
) -> Result<InsertionErrors, crate::LearnError> {
    insertion_errors_at(
        dmp,
        segments,
        &task.relative_insertion_point,
        &task.absolute_insertion_point,
    )
}

/// As [`insertion_errors`] with explicit ground-truth points.
pub fn insertion_errors_at(
    dmp: &BimanualDmp,
    segments: &[Segment],
    relative_point: &CoopPose,
    absolute_point: &CoopPose,
) -> Result<InsertionErrors, crate::LearnError> {
    let dt = 0.005;
    let (_, poses) = rollout(dmp, dt, dmp.tau())?;
    let at = |label: &str| {
        segments.iter().find(|s| s.label == label).map(|s| {
            let k = ((s.t_end / dt).round() as usize).min(poses.len() - 1);
            poses[k]
        })
    };
    Ok(InsertionErrors {
        relative_insertion: at("relative insertion")
            .map(|c| PoseError::between(&c, relative_point)),
        absolute_insertion: at("absolute insertion")
            .map(|c| PoseError::between(&c, absolute_point)),
    })
}

/// Path RMSE of a cooperative sequence against the canonical task path.
pub fn coop_rmse(path: &PathRef, coop: &[CoopPose]) -> f64 {
    path.rmse(&arms_of(coop))
}

/// A skill scored against a demo set's `truth.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub insertion: InsertionErrors,
    /// Mean absolute segment-boundary error (s) on the nominal time axis.
    pub segmentation_error_s: f64,
    pub truth_boundaries: Vec<f64>,
    pub learned_boundaries: Vec<f64>,
    pub labels: Vec<String>,
    /// Whether the learned labels equal the task's.
    pub labels_match: bool,
}

/// Scores `skill` against `truth` (insertion points, boundaries, labels).
pub fn evaluate(
    skill: &crate::Skill,
    truth: &crate::synth::TruthFile,
) -> Result<Evaluation, crate::LearnError> {
    let rel = truth.relative_insertion_point.to_coop()?;
    let abs = truth.absolute_insertion_point.to_coop()?;
    let insertion = insertion_errors_at(&skill.dmp, &skill.segments, &rel, &abs)?;
    let n = truth.demos.len().max(1) as f64;
    let nb = truth
        .demos
        .iter()
        .map(|d| d.boundaries.len())
        .min()
        .unwrap_or(0);
    let truth_boundaries: Vec<f64> = (0..nb)
        .map(|i| {
            truth
                .demos
                .iter()
                .map(|d| d.boundaries[i] - d.span[0])
                .sum::<f64>()
                / n
        })
        .collect();
    let learned_boundaries: Vec<f64> = skill.segments.iter().skip(1).map(|s| s.t_start).collect();
    let labels: Vec<String> = skill.segments.iter().map(|s| s.label.clone()).collect();
    Ok(Evaluation {
        insertion,
        segmentation_error_s: boundary_error(&truth_boundaries, &learned_boundaries),
        labels_match: labels == truth.labels,
        truth_boundaries,
        learned_boundaries,
        labels,
    })
}
