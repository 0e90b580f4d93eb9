//! Synthetic demonstrations of the reference task (docs/architecture.md section 10) with their ground
//! truth, for tests, the benchmark and the embedded default demo set.
//!
//! The ground-truth task is defined in the robot's task space from the scene geometry
//! ([`SceneGeometry`], mirroring `sim/pbd_sim/scene.py::SceneParams` and the plant's grasp
//! `default_hold`): TCP poses holding tube A (left) and tube B (right), then
//! 1. *approach*: the tubes come coaxial, B's tip 10 mm before A's mouth;
//! 2. *relative insertion*: 50 mm along the tube axis (40 mm insertion depth);
//! 3. *transport*: the joined tube is carried above the pedestal and turned upright;
//! 4. *absolute insertion*: 50 mm down onto the peg, A seated on the pedestal;
//! 5. *release*: the grippers open (a pause), then both hands retreat 60 mm.
//!
//! Segments are separated by short pauses; a ground-truth segment boundary is the middle of
//! the pause. The task is mapped through the calibrated tracker transform to human wrist
//! targets, the human IK (wrist position, elbow swivel chosen for the closest forearm
//! orientation) gives noiseless joint angles, and each demo then gets its own speed, time
//! warps, pause lengths, small path deviations, tracker noise (white + correlated,
//! ~1-3 cm at the wrist) and dropped frames.
//!
//! The tracker's hand tip and thumb points (demo format v2) are generated from the *intended*
//! TCP pose of each sample through the tracker calibration and the hand-point offsets of the
//! model ([`crate::human::HumanArm::tip`]), with Kinect-like noise on each coordinate: white
//! (`hand_point_noise`, 8 mm per axis) plus correlated AR(1) (`hand_point_correlated`, 6 mm
//! per axis, correlation time `hand_point_correlation_time` = 0.3 s), i.e. ~17 mm 3-D RMS per
//! point, which gives a per-sample orientation error of ~10 deg from the points alone (the
//! tip-thumb distance is ~8 cm). Dropped frames drop the hand points with the angles. The
//! hand points use their own random stream (derived from the demo's state without advancing
//! it), so the joint angles, timing and ground truth are those of a set without hand points.

use crate::format::Demo;
use crate::human::HumanModel;
use crate::pipeline::coop_branch;
use nalgebra::{Matrix3, Vector3};
use pbd_dualarm::arms_from_absolute_relative;
use pbd_dualarm::{CoopPose, Pose};
use pbd_quat::Quat;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Scene numbers the task is built from (defaults = `SceneParams()` and the plant's holds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneGeometry {
    /// Pedestal centre (x, y) in the robot base frame.
    pub pedestal_xy: [f64; 2],
    /// Pedestal top height (table height + pedestal height).
    pub pedestal_top_z: f64,
    /// Length of tube A (its bottom rests on the pedestal when seated).
    pub length_a: f64,
    /// Insertion depth of B into A.
    pub depth: f64,
    /// Distance from a TCP to its part's frame origin along the TCP x axis
    /// (`length - grasp_from_end` of the plant's `default_hold`).
    pub grasp_offset: f64,
    /// Peg length (the absolute insertion starts above it).
    pub peg_length: f64,
}

impl Default for SceneGeometry {
    fn default() -> Self {
        SceneGeometry {
            pedestal_xy: [0.55, 0.30],
            pedestal_top_z: 0.70,
            length_a: 0.20,
            depth: 0.040,
            grasp_offset: 0.14,
            peg_length: 0.030,
        }
    }
}

/// Segment labels of the reference task, in order.
pub const TASK_LABELS: [&str; 5] = [
    "approach",
    "relative insertion",
    "transport",
    "absolute insertion",
    "release",
];

/// A task waypoint in absolute/relative coordinates (eq. 1-4).
#[derive(Debug, Clone, Copy)]
struct Waypoint {
    p_a: Vector3<f64>,
    q_a: Quat,
    /// Relative position in the absolute frame.
    p_r: Vector3<f64>,
}

/// The reference task: waypoints and nominal durations.
#[derive(Debug, Clone)]
pub struct Task {
    waypoints: Vec<Waypoint>,
    q_r: Quat,
    /// Nominal motion duration of each of the 5 segments' moves (s); release also has a
    /// gripper pause before its move.
    pub move_durations: [f64; 5],
    /// Nominal pause between segments and at both ends (s).
    pub pause: f64,
    /// The absolute/relative pose at the end of the relative insertion (ground truth).
    pub relative_insertion_point: CoopPose,
    /// The absolute/relative pose at the end of the absolute insertion (ground truth).
    pub absolute_insertion_point: CoopPose,
}

fn mat_cols(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Quat {
    let m = Matrix3::from_columns(&[Vector3::from(a), Vector3::from(b), Vector3::from(c)]);
    pbd_dualarm::quat_from_rotation(&m)
}

impl Task {
    /// The reference task for a scene (see the module docs).
    pub fn reference(scene: &SceneGeometry) -> Task {
        // TCPs pointing down, x axes facing each other (the plant's DEFAULT_Q0 pose)
        let q1 = mat_cols([0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        let q2 = mat_cols([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        let start = coop_branch(
            &Pose::new(Vector3::new(0.45, 0.14, 0.95), q1),
            &Pose::new(Vector3::new(0.45, -0.19, 0.95), q2),
            None,
        );
        let q_r = start.q_r;
        let u = start.p_r.normalize(); // from the left TCP to the right TCP, absolute frame
        let q_a0 = start.q_a;
        // the absolute-frame axis that is world up at the start
        let up_a = q_a0.conj().rotate(&Vector3::z());
        let gap = |g: f64| 2.0 * scene.grasp_offset + g;
        // upright: A's axis (the TCP distance direction) vertical, TCP z axes forward
        let turn = Quat::from_axis_angle(&Vector3::z(), 0.5 * PI).expect("axis")
            * Quat::from_axis_angle(&Vector3::x(), -0.5 * PI).expect("axis");
        let q_af = turn * q_a0;
        let d_in = gap(-scene.depth);
        // seated: A's mouth at pedestal top + length_a, left TCP grasp_offset below it
        let mouth = Vector3::new(
            scene.pedestal_xy[0],
            scene.pedestal_xy[1],
            scene.pedestal_top_z + scene.length_a,
        );
        let p_a_seated = mouth + Vector3::z() * (0.5 * d_in - scene.grasp_offset);
        let lift = Vector3::z() * (scene.peg_length + 0.02);
        let wp = |p_a: Vector3<f64>, q_a: Quat, d: f64, lat: f64| Waypoint {
            p_a,
            q_a,
            p_r: u * d + up_a * lat,
        };
        let pre = Vector3::new(0.58, -0.05, 1.0);
        let waypoints = vec![
            wp(Vector3::new(0.50, -0.06, 1.05), q_a0, gap(0.12), 0.03),
            wp(pre, q_a0, gap(0.010), 0.0),
            wp(pre, q_a0, d_in, 0.0),
            wp(p_a_seated + lift, q_af, d_in, 0.0),
            wp(p_a_seated, q_af, d_in, 0.0),
            wp(p_a_seated - Vector3::x() * 0.06, q_af, d_in, 0.0),
        ];
        let coop = |w: &Waypoint| CoopPose {
            p_a: w.p_a,
            q_a: w.q_a,
            p_r: w.p_r,
            q_r,
        };
        Task {
            relative_insertion_point: coop(&waypoints[2]),
            absolute_insertion_point: coop(&waypoints[4]),
            waypoints,
            q_r,
            move_durations: [1.6, 1.4, 2.4, 1.2, 1.0],
            pause: 0.4,
        }
    }
}

/// A small deterministic generator (SplitMix64 + Box-Muller): no dependency, same numbers
/// on every platform.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
    pub fn normal3(&mut self, s: f64) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal()) * s
    }
}

/// How demonstrations differ from each other and how noisy the tracker is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SynthSettings {
    /// Number of demonstrations.
    pub n_demos: usize,
    /// Tracker rate (Hz).
    pub rate: f64,
    /// Overall speed factor range (duration multiplier).
    pub speed_range: [f64; 2],
    /// Per-segment duration jitter (relative, uniform +-).
    pub segment_jitter: f64,
    /// Pause length range (s).
    pub pause_range: [f64; 2],
    /// Time-warp amplitude within a move (0: none; < 1 keeps it monotone).
    pub warp: f64,
    /// Path deviation of a move's middle (m, standard deviation per axis).
    pub path_deviation: f64,
    /// White tracker noise on each joint angle (rad, standard deviation).
    pub angle_noise: f64,
    /// Correlated (AR(1)) tracker noise on each joint angle (rad, stationary std).
    pub correlated_noise: f64,
    /// Correlation time of the correlated noise (s).
    pub correlation_time: f64,
    /// Probability that a frame is dropped.
    pub drop_probability: f64,
    /// Time-stamp jitter (s, standard deviation).
    pub time_jitter: f64,
    /// Whether the tracker reports the hands' tip and thumb points (demo format v2).
    #[serde(default)]
    pub hand_points: bool,
    /// White noise on each hand-point coordinate (m, standard deviation).
    #[serde(default)]
    pub hand_point_noise: f64,
    /// Correlated (AR(1)) noise on each hand-point coordinate (m, stationary std).
    #[serde(default)]
    pub hand_point_correlated: f64,
    /// Correlation time of the hand points' correlated noise (s).
    #[serde(default = "default_hand_correlation_time")]
    pub hand_point_correlation_time: f64,
}

fn default_hand_correlation_time() -> f64 {
    0.3
}

impl Default for SynthSettings {
    fn default() -> Self {
        SynthSettings {
            n_demos: 5,
            rate: 30.0,
            speed_range: [0.8, 1.25],
            segment_jitter: 0.12,
            pause_range: [0.3, 0.6],
            warp: 0.35,
            path_deviation: 0.006,
            angle_noise: 0.02,
            correlated_noise: 0.02,
            correlation_time: 0.25,
            drop_probability: 0.03,
            time_jitter: 0.002,
            hand_points: true,
            hand_point_noise: 0.008,
            hand_point_correlated: 0.006,
            hand_point_correlation_time: default_hand_correlation_time(),
        }
    }
}

/// The ground truth of one demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoTruth {
    /// The demo's time stamps (s, tracker clock; equal to the demo's).
    pub times: Vec<f64>,
    /// Intended TCP poses per sample: `[p1 (3), q1 (4), p2 (3), q2 (4)]` (robot base frame).
    pub tcp: Vec<[f64; 14]>,
    /// Segment boundaries (s, tracker clock): the middles of the 4 pauses between segments.
    pub boundaries: Vec<f64>,
    /// Start and end of the demonstrated motion (s, tracker clock; the first and last sample).
    pub span: [f64; 2],
}

/// A set of synthetic demonstrations with its ground truth.
#[derive(Debug, Clone)]
pub struct DemoSet {
    pub demos: Vec<Demo>,
    pub truth: Vec<DemoTruth>,
    pub task: Task,
    pub seed: u64,
}

/// One timed piece of a demo: a move between two waypoints or a pause at one.
#[derive(Debug, Clone, Copy)]
struct Piece {
    t0: f64,
    t1: f64,
    from: usize,
    to: usize,
    warp: f64,
    bump_a: Vector3<f64>,
    bump_r: Vector3<f64>,
}

fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// The intended absolute/relative pose of a demo at time `t` (relative to its start).
fn pose_at(task: &Task, pieces: &[Piece], t: f64) -> CoopPose {
    let p = pieces
        .iter()
        .find(|p| t <= p.t1)
        .unwrap_or(pieces.last().expect("pieces"));
    let (a, b) = (&task.waypoints[p.from], &task.waypoints[p.to]);
    let u = ((t - p.t0) / (p.t1 - p.t0).max(1e-9)).clamp(0.0, 1.0);
    let uw = u - p.warp * (2.0 * PI * u).sin() / (2.0 * PI);
    let s = min_jerk(uw);
    let bump = (PI * s).sin();
    CoopPose {
        p_a: a.p_a + (b.p_a - a.p_a) * s + p.bump_a * bump,
        q_a: a.q_a.slerp(&b.q_a, s),
        p_r: a.p_r + (b.p_r - a.p_r) * s + p.bump_r * bump,
        q_r: task.q_r,
    }
}

/// The human model with hand frames calibrated at the task's start pose (natural elbow).
pub fn calibrated_model(task: &Task) -> HumanModel {
    let mut model = HumanModel::default();
    let w0 = &task.waypoints[0];
    let (l, r) = arms_from_absolute_relative(&CoopPose {
        p_a: w0.p_a,
        q_a: w0.q_a,
        p_r: w0.p_r,
        q_r: task.q_r,
    });
    let down = model.down();
    for (i, pose) in [l, r].iter().enumerate() {
        let (p, q) = model.to_tracker(pose);
        let a = model.arms[i].inverse_position(&p, 0.0, &down);
        let f = model.arms[i].forearm_frame(&a);
        model.arms[i].hand = f.conj() * q;
    }
    model
}

/// Human IK of one wrist pose (tracker frame): position exact, swivel chosen for the closest
/// orientation near the previous swivel.
fn human_ik(
    model: &HumanModel,
    arm: usize,
    p: &Vector3<f64>,
    q: &Quat,
    prev: f64,
) -> ([f64; 4], f64) {
    let down = model.down();
    let h = &model.arms[arm];
    let cost = |phi: f64| {
        let a = h.inverse_position(p, phi, &down);
        let (_, qw) = h.forward(&a);
        (qw.conj() * *q).angle() + 0.2 * (phi - prev).abs()
    };
    let mut best = (f64::INFINITY, prev);
    for k in -20..=20 {
        let phi = prev + k as f64 * 3f64.to_radians();
        let c = cost(phi);
        if c < best.0 {
            best = (c, phi);
        }
    }
    for k in -6..=6 {
        let phi = best.1 + k as f64 * 0.5f64.to_radians();
        let c = cost(phi);
        if c < best.0 {
            best = (c, phi);
        }
    }
    (h.inverse_position(p, best.1, &down), best.1)
}

fn pose14(l: &Pose, r: &Pose) -> [f64; 14] {
    let (a, b) = (l.q.to_array(), r.q.to_array());
    [
        l.p.x, l.p.y, l.p.z, a[0], a[1], a[2], a[3], r.p.x, r.p.y, r.p.z, b[0], b[1], b[2], b[3],
    ]
}

/// Options for one demo beyond the settings (used by robustness tests).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DemoOptions {
    /// Add one outlier spike (a tracker glitch of ~0.5 rad on one joint).
    pub spike: bool,
    /// Drop a burst of consecutive frames in the middle (count).
    pub drop_burst: usize,
    /// Add one bad hand-point sample (the tracker puts one hand's tip 15 cm off).
    pub hand_glitch: bool,
}

/// Generates one demonstration and its ground truth.
pub fn generate_demo(
    task: &Task,
    model: &HumanModel,
    s: &SynthSettings,
    rng: &mut Rng,
    name: &str,
    options: DemoOptions,
) -> (Demo, DemoTruth) {
    let speed = rng.range(s.speed_range[0], s.speed_range[1]);
    let mut pieces = Vec::new();
    let mut boundaries = Vec::new();
    let mut t = rng.range(0.2, 0.4); // initial rest
    pieces.push(Piece {
        t0: 0.0,
        t1: t,
        from: 0,
        to: 0,
        warp: 0.0,
        bump_a: Vector3::zeros(),
        bump_r: Vector3::zeros(),
    });
    for (seg, &d) in task.move_durations.iter().enumerate() {
        let dur = d * speed * (1.0 + rng.range(-s.segment_jitter, s.segment_jitter));
        let constrained = seg == 1 || seg == 3; // insertions follow the part geometry
        let bump_a = if constrained {
            Vector3::zeros()
        } else {
            rng.normal3(s.path_deviation)
        };
        let bump_r = if seg == 0 {
            rng.normal3(0.5 * s.path_deviation)
        } else {
            Vector3::zeros()
        };
        // release: the gripper pause sits between absolute insertion and the retreat
        let (from, to) = (seg, seg + 1);
        let (from, to) = if seg == 4 { (4, 5) } else { (from, to) };
        pieces.push(Piece {
            t0: t,
            t1: t + dur,
            from,
            to,
            warp: rng.range(-s.warp, s.warp),
            bump_a,
            bump_r,
        });
        t += dur;
        let pause = if seg < 4 {
            rng.range(s.pause_range[0], s.pause_range[1])
        } else {
            rng.range(0.2, 0.4)
        };
        if seg < 4 {
            boundaries.push(t + 0.5 * pause);
        }
        pieces.push(Piece {
            t0: t,
            t1: t + pause,
            from: to,
            to,
            warp: 0.0,
            bump_a: Vector3::zeros(),
            bump_r: Vector3::zeros(),
        });
        t += pause;
    }
    let duration = t;
    let clock0 = rng.range(5.0, 50.0); // tracker clock at the demo start
    let dt = 1.0 / s.rate;
    let n = (duration / dt).floor() as usize + 1;
    let burst_at = n / 2;
    let down_alpha = (-dt / s.correlation_time.max(1e-9)).exp();
    let mut corr = [0.0f64; 8];
    let mut phi = [0.0f64; 2];
    let mut times = Vec::new();
    let mut angles = Vec::new();
    let mut tcp = Vec::new();
    let spike_at = if options.spike {
        Some(rng.range(0.3, 0.7))
    } else {
        None
    };
    let spike_joint = (rng.next_u64() % 8) as usize;
    let mut spiked = false;
    // the hand points' own stream: the joint angles stay those of a set without hand points
    let mut hrng = Rng(rng.0 ^ 0x5DEE_CE66_D1CE_4E5B);
    let hand_alpha = (-dt / s.hand_point_correlation_time.max(1e-9)).exp();
    let mut hand_corr = [0.0f64; 12];
    let mut hands = Vec::new();
    let glitch_at = options.hand_glitch.then(|| hrng.range(0.3, 0.7));
    let glitch_side = (hrng.next_u64() % 2) as usize;
    let mut glitched = false;
    for k in 0..n {
        let tk = k as f64 * dt;
        let c = pose_at(task, &pieces, tk);
        let (l, r) = arms_from_absolute_relative(&c);
        let mut a = [0.0; 8];
        let mut h = [0.0; 12];
        for (i, pose) in [l, r].iter().enumerate() {
            let (p, q) = model.to_tracker(pose);
            let (ai, ph) = human_ik(model, i, &p, &q, phi[i]);
            phi[i] = ph;
            a[4 * i..4 * i + 4].copy_from_slice(&ai);
            for (j, x) in model.arms[i].hand_points(&p, &q).iter().enumerate() {
                h[6 * i + 3 * j..6 * i + 3 * j + 3].copy_from_slice(x.as_slice());
            }
        }
        if s.hand_points {
            for (j, v) in h.iter_mut().enumerate() {
                hand_corr[j] = hand_alpha * hand_corr[j]
                    + (1.0 - hand_alpha * hand_alpha).sqrt()
                        * s.hand_point_correlated
                        * hrng.normal();
                *v += hand_corr[j] + s.hand_point_noise * hrng.normal();
            }
        }
        for (j, v) in a.iter_mut().enumerate() {
            corr[j] = down_alpha * corr[j]
                + (1.0 - down_alpha * down_alpha).sqrt() * s.correlated_noise * rng.normal();
            *v += corr[j] + s.angle_noise * rng.normal();
        }
        let dropped = rng.uniform() < s.drop_probability
            || (options.drop_burst > 0 && k >= burst_at && k < burst_at + options.drop_burst);
        if dropped && k > 0 && k + 1 < n {
            continue;
        }
        if let Some(f) = spike_at {
            if !spiked && tk >= f * duration {
                a[spike_joint] += 0.5;
                spiked = true;
            }
        }
        if let Some(f) = glitch_at {
            if !glitched && tk >= f * duration {
                // one hand's tip jumps 15 cm (e.g. to the other hand or the part)
                h[6 * glitch_side] += 0.12;
                h[6 * glitch_side + 2] -= 0.09;
                glitched = true;
            }
        }
        let jitter = (s.time_jitter * rng.normal()).clamp(-0.3 * dt, 0.3 * dt);
        let stamp = clock0 + tk + if k == 0 { 0.0 } else { jitter };
        times.push(stamp);
        angles.push(a);
        hands.push(h);
        tcp.push(pose14(&l, &r));
    }
    let span = [times[0], *times.last().expect("samples")];
    let demo = Demo {
        name: name.to_string(),
        subject: format!("synthetic {name}"),
        model: *model,
        times: times.clone(),
        angles,
        hands: s.hand_points.then_some(hands),
    };
    let truth = DemoTruth {
        times,
        tcp,
        boundaries: boundaries.iter().map(|b| b + clock0).collect(),
        span,
    };
    (demo, truth)
}

/// `settings.n_demos` demonstrations of the reference task with a fixed `seed`.
pub fn generate(seed: u64, settings: &SynthSettings) -> DemoSet {
    let task = Task::reference(&SceneGeometry::default());
    let model = calibrated_model(&task);
    let mut rng = Rng::new(seed);
    let mut demos = Vec::new();
    let mut truth = Vec::new();
    for i in 0..settings.n_demos {
        let (d, t) = generate_demo(
            &task,
            &model,
            settings,
            &mut rng,
            &format!("demo_{i:02}"),
            DemoOptions::default(),
        );
        demos.push(d);
        truth.push(t);
    }
    DemoSet {
        demos,
        truth,
        task,
        seed,
    }
}

impl Task {
    /// The canonical task (nominal durations, no warps or deviations) sampled at `rate`:
    /// times from 0, cooperative poses, and the 4 boundary times.
    pub fn canonical(&self, rate: f64) -> (Vec<f64>, Vec<CoopPose>, Vec<f64>) {
        let mut pieces = Vec::new();
        let mut boundaries = Vec::new();
        let z = Vector3::zeros();
        let mut t = self.pause;
        pieces.push(Piece {
            t0: 0.0,
            t1: t,
            from: 0,
            to: 0,
            warp: 0.0,
            bump_a: z,
            bump_r: z,
        });
        for (seg, &d) in self.move_durations.iter().enumerate() {
            pieces.push(Piece {
                t0: t,
                t1: t + d,
                from: seg,
                to: seg + 1,
                warp: 0.0,
                bump_a: z,
                bump_r: z,
            });
            t += d;
            if seg < 4 {
                boundaries.push(t + 0.5 * self.pause);
            }
            pieces.push(Piece {
                t0: t,
                t1: t + self.pause,
                from: seg + 1,
                to: seg + 1,
                warp: 0.0,
                bump_a: z,
                bump_r: z,
            });
            t += self.pause;
        }
        let n = (t * rate).floor() as usize + 1;
        let times: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let coop = times.iter().map(|tk| pose_at(self, &pieces, *tk)).collect();
        (times, coop, boundaries)
    }
}

/// A cooperative pose as plain arrays (for JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoopArrays {
    pub p_a: [f64; 3],
    pub q_a: [f64; 4],
    pub p_r: [f64; 3],
    pub q_r: [f64; 4],
}

impl From<&CoopPose> for CoopArrays {
    fn from(c: &CoopPose) -> Self {
        CoopArrays {
            p_a: [c.p_a.x, c.p_a.y, c.p_a.z],
            q_a: c.q_a.to_array(),
            p_r: [c.p_r.x, c.p_r.y, c.p_r.z],
            q_r: c.q_r.to_array(),
        }
    }
}

impl CoopArrays {
    pub fn to_coop(&self) -> Result<CoopPose, crate::LearnError> {
        let q = |a: [f64; 4]| {
            Quat::new(a[0], a[1], a[2], a[3]).map_err(|e| crate::LearnError::Skill(e.to_string()))
        };
        Ok(CoopPose {
            p_a: Vector3::from(self.p_a),
            q_a: q(self.q_a)?,
            p_r: Vector3::from(self.p_r),
            q_r: q(self.q_r)?,
        })
    }
}

/// Segment boundaries and span of one demo (the scoring part of [`DemoTruth`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoTruthSummary {
    pub name: String,
    pub boundaries: Vec<f64>,
    pub span: [f64; 2],
}

/// `truth.json` next to a generated demo set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthFile {
    pub format: String,
    pub format_version: u32,
    pub seed: u64,
    pub settings: SynthSettings,
    pub labels: Vec<String>,
    pub relative_insertion_point: CoopArrays,
    pub absolute_insertion_point: CoopArrays,
    pub demos: Vec<DemoTruthSummary>,
}

impl DemoSet {
    /// The ground truth needed to score a skill learned from this set.
    pub fn truth_file(&self, settings: &SynthSettings) -> TruthFile {
        TruthFile {
            format: "pbd-demo-truth".into(),
            format_version: 1,
            seed: self.seed,
            settings: *settings,
            labels: TASK_LABELS.iter().map(|s| s.to_string()).collect(),
            relative_insertion_point: (&self.task.relative_insertion_point).into(),
            absolute_insertion_point: (&self.task.absolute_insertion_point).into(),
            demos: self
                .demos
                .iter()
                .zip(&self.truth)
                .map(|(d, t)| DemoTruthSummary {
                    name: d.name.clone(),
                    boundaries: t.boundaries.clone(),
                    span: t.span,
                })
                .collect(),
        }
    }

    /// Writes `demo_XX.demo` files and `truth.json` into `dir`.
    pub fn save(
        &self,
        dir: &std::path::Path,
        settings: &SynthSettings,
    ) -> Result<(), crate::LearnError> {
        let io = |e: std::io::Error| crate::LearnError::Io {
            path: dir.display().to_string(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        for d in &self.demos {
            crate::format::save_demo(d, &dir.join(format!("{}.demo", d.name)))?;
        }
        let t = serde_json::to_string_pretty(&self.truth_file(settings)).expect("serialises");
        let truth = dir.join("truth.json");
        std::fs::write(&truth, t).map_err(|e| crate::LearnError::Io {
            path: truth.display().to_string(),
            message: e.to_string(),
        })
    }
}

impl TruthFile {
    /// Reads a `truth.json`.
    pub fn load(path: &std::path::Path) -> Result<Self, crate::LearnError> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::LearnError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// Parses `truth.json` text (`source` names it in errors).
    pub fn from_json(text: &str, source: &str) -> Result<Self, crate::LearnError> {
        serde_json::from_str(text).map_err(|e| crate::LearnError::Truth {
            path: source.to_string(),
            message: e.to_string(),
        })
    }
}
