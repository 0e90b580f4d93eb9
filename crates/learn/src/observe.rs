//! The whole pipeline in one call (what `pbd-learn observe` runs).

use crate::config::{optimise, ConfigSettings};
use crate::format::Demo;
use crate::pipeline::{
    align, arms_of, encode, nominal, observe_demo, realign, segment, smooth, Aligned,
    LearnSettings, Nominal, Observed,
};
use crate::skill::{
    DemoInfo, InitialConfiguration, PhaseSpread, Provenance, Refinement, Skill, CONVENTIONS,
    SKILL_FORMAT, SKILL_FORMAT_VERSION,
};
use crate::LearnError;
use pbd_dualarm::Model;
use std::time::Instant;

/// Pipeline stages reported to the progress callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Observe,
    Align,
    Nominal,
    Segment,
    Encode,
    Configuration,
}

impl Stage {
    pub fn name(&self) -> &'static str {
        match self {
            Stage::Observe => "human model -> absolute/relative",
            Stage::Align => "temporal alignment (DTW + DBA)",
            Stage::Nominal => "nominal mean, spread, smoothing",
            Stage::Segment => "segmentation",
            Stage::Encode => "SS-DMP encoding (forward + reverse)",
            Stage::Configuration => "initial configuration (QP IK + global search)",
        }
    }
}

/// Everything the pipeline computed, for inspection.
#[derive(Debug, Clone)]
pub struct Learned {
    pub skill: Skill,
    pub observed: Vec<Observed>,
    pub aligned: Aligned,
    pub nominal: Nominal,
    pub smoothed: Nominal,
    /// Wall time of each stage (s), in [`Stage`] order.
    pub timings: Vec<(Stage, f64)>,
}

/// Runs steps 1-8 on `demos` and assembles the skill. `progress(stage, done, total)` is
/// called as work completes.
pub fn learn(
    demos: &[Demo],
    settings: &LearnSettings,
    config: &ConfigSettings,
    model: &Model,
    robot: &str,
    progress: &mut dyn FnMut(Stage, usize, usize),
) -> Result<Learned, LearnError> {
    settings.validate()?;
    if demos.len() < 2 {
        return Err(LearnError::TooFewDemos {
            got: demos.len(),
            min: 2,
        });
    }
    // with hand points, the alignment and the segmentation run on the arm model's observation
    // (its orientations are smooth; the points' slow noise would split pauses and pull the
    // time warping), and the nominal takes the points' orientations at the same aligned times
    let hands = settings.uses_hand_points(demos);
    let arm_only = settings.with_hand_points(false);
    let mut timings = Vec::new();
    let t = Instant::now();
    let mut observed = Vec::with_capacity(demos.len());
    let mut observed_arm = Vec::with_capacity(if hands { demos.len() } else { 0 });
    for (i, d) in demos.iter().enumerate() {
        observed.push(observe_demo(d, settings)?);
        if hands {
            observed_arm.push(observe_demo(d, &arm_only)?);
        }
        progress(Stage::Observe, i + 1, demos.len());
    }
    timings.push((Stage::Observe, t.elapsed().as_secs_f64()));
    let t = Instant::now();
    progress(Stage::Align, 0, 1);
    let (aligned, aligned_arm) = if hands {
        let arm = align(&observed_arm, &arm_only)?;
        (realign(&arm, &observed), Some(arm))
    } else {
        (align(&observed, settings)?, None)
    };
    progress(Stage::Align, 1, 1);
    timings.push((Stage::Align, t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let nom = nominal(&aligned, settings)?;
    let smoothed = smooth(&nom, settings.smoothing);
    progress(Stage::Nominal, 1, 1);
    timings.push((Stage::Nominal, t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let ds = pbd_dmp::DmpSettings::default();
    let segments = match &aligned_arm {
        Some(arm) => segment(
            &smooth(&nominal(arm, settings)?, settings.smoothing),
            settings,
            ds.alpha_x,
        ),
        None => segment(&smoothed, settings, ds.alpha_x),
    };
    progress(Stage::Segment, 1, 1);
    timings.push((Stage::Segment, t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let dmp = encode(&smoothed, settings)?;
    progress(Stage::Encode, 1, 1);
    timings.push((Stage::Encode, t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let step = ((settings.rate / config.path_rate).round() as usize).max(1);
    let arms = arms_of(&smoothed.coop);
    let mut path: Vec<_> = arms.iter().step_by(step).map(|a| [a[0], a[1]]).collect();
    let mut path_times: Vec<f64> = smoothed.times.iter().step_by(step).copied().collect();
    if let (Some(last), Some(t)) = (arms.last(), smoothed.times.last()) {
        path.push(*last);
        path_times.push(*t);
    }
    let result = optimise(model, &path, config, |d, n| {
        progress(Stage::Configuration, d, n)
    })?;
    timings.push((Stage::Configuration, t.elapsed().as_secs_f64()));
    let tau = dmp.tau();
    let alpha_x = dmp.settings().alpha_x;
    let spread = PhaseSpread {
        phase: smoothed
            .times
            .iter()
            .map(|t| (-alpha_x * t / tau).exp())
            .collect(),
        time: smoothed.times.clone(),
        p_a: nom.spread.p_a.clone(),
        p_r: nom.spread.p_r.clone(),
        q_a: nom.spread.q_a.clone(),
        q_r: nom.spread.q_r.clone(),
        time_spread: nom.spread.time.clone(),
    };
    let medoid = aligned.medoid;
    let skill = Skill {
        format: SKILL_FORMAT.into(),
        format_version: SKILL_FORMAT_VERSION,
        conventions: CONVENTIONS.into(),
        dmp,
        gripper: crate::skill::GripperEvent::from_segments(&segments),
        segments,
        spread,
        initial_configuration: InitialConfiguration::from_result(
            &result,
            config,
            path_times
                .iter()
                .map(|t| (-alpha_x * t / tau).exp())
                .collect(),
        ),
        refinement: Refinement::default(),
        provenance: Provenance {
            tool: "pbd-learn".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            created_unix: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
            demos: demos
                .iter()
                .zip(&observed)
                .zip(&aligned.costs)
                .map(|((d, o), c)| DemoInfo {
                    name: d.name.clone(),
                    subject: d.subject.clone(),
                    samples: d.times.len(),
                    duration_s: d.duration(),
                    outliers: o.outliers,
                    alignment_cost: *c,
                })
                .collect(),
            reference_demo: demos[medoid].name.clone(),
            learn_settings: *settings,
            config_settings: config.clone(),
            robot: robot.to_string(),
        },
    };
    Ok(Learned {
        skill,
        observed,
        aligned,
        nominal: nom,
        smoothed,
        timings,
    })
}
