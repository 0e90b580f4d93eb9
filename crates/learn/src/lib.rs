//! `pbd-learn`: learning from observation (paper section II) — skeleton-tracker
//! demonstrations to an aligned, segmented, SS-DMP-encoded bi-manual skill with an optimised
//! initial robot configuration, and the skill file.
//!
//! | step | module | paper |
//! |---|---|---|
//! | demonstration files (time + 8 joint angles, subject metadata) | [`format`] | II, `Theta in R^{4x2xk}` |
//! | human arm model: joint angles -> wrist poses | [`human`] | II, ref. [11] |
//! | absolute/relative coordinates | [`pipeline::observe_demo`] | eq. 1-5 |
//! | alignment, nominal + spread, smoothing, segmentation | [`pipeline`] | II |
//! | SS-DMP encoding, forward + time-reversed | [`pipeline::encode`] (`pbd-dmp`) | eq. 6-16, footnote 2 |
//! | initial configuration (QP differential IK + global search) | [`config`] | II, ref. [12] |
//! | the skill file | [`skill`] | |
//! | synthetic demonstrations with ground truth, scoring | [`synth`], [`evaluate`] | docs/architecture.md 10 |
//!
//! One-way dependencies: `pbd-quat`, `pbd-dmp`, `pbd-dualarm`; nothing about IPC or time.

// numerical code indexes several arrays with one loop variable
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod embedded;
pub mod error;
pub mod evaluate;
pub mod format;
pub mod human;
pub mod observe;
pub mod pipeline;
pub mod refine;
pub mod skill;
pub mod synth;

pub use error::LearnError;
pub use format::{parse_demo, read_demo, read_demo_dir, write_demo, Demo};
pub use observe::{learn, Learned, Stage};
pub use skill::Skill;
