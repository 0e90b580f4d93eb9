//! Mode `script`: the bi-manual impedance law tracking the `[[script]]` reference: per-arm TCP
//! targets joined by minimum-jerk segments, mapped to the absolute/relative pose of eq. 1-4
//! with exact task velocity and acceleration; gripper, payload and stiffness switches at
//! segment starts.

use nalgebra::Vector3;
use pbd_dualarm::{CoopGeometry, Pose, Reference, Vector12};
use pbd_quat::{rotation_error, Quat};

use super::robot::Robot;
use super::{Events, Player};
use crate::config::Segment;
use crate::logger::{EventKind, ReferenceSample};
use crate::wire::{PlantState, MAX_JOINTS};

/// Minimum-jerk position, velocity and acceleration of `s` in [0, 1] (per unit duration).
pub fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let s2 = s * s;
    let s3 = s2 * s;
    (
        10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2,
        30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2,
        60.0 * s - 180.0 * s2 + 120.0 * s3,
    )
}

#[derive(Debug, Clone, Copy)]
struct ArmTarget {
    p: Vector3<f64>,
    q: Quat,
}

#[derive(Debug, Clone, Copy)]
struct ResolvedSegment {
    start: f64,
    duration: f64,
    from: [ArmTarget; 2],
    to: [ArmTarget; 2],
    gripper: Option<[u64; 2]>,
    payload_mass: Option<[f64; 2]>,
    left_com: Option<[f64; 3]>,
    k_pos: Option<f64>,
    k_rot: Option<f64>,
    posture_from: [f64; MAX_JOINTS],
    posture_to: [f64; MAX_JOINTS],
}

/// The buffers of a script, built off the real-time thread and swapped in by
/// [`super::Controller::swap_script`] (no allocation on the loop).
pub struct ScriptBuffers {
    cfg: Vec<Segment>,
    resolved: Vec<ResolvedSegment>,
}

impl ScriptBuffers {
    /// Buffers for `segments`.
    pub fn new(segments: Vec<Segment>) -> Self {
        let n = segments.len();
        ScriptBuffers {
            cfg: segments,
            resolved: Vec::with_capacity(n),
        }
    }
}

/// The script player.
pub struct Script {
    bufs: ScriptBuffers,
    time: f64,
    segment: usize,
    started: bool,
}

impl Script {
    pub fn new(segments: Vec<Segment>) -> Self {
        Script {
            bufs: ScriptBuffers::new(segments),
            time: 0.0,
            segment: usize::MAX,
            started: false,
        }
    }

    /// No segments to play.
    pub fn is_empty(&self) -> bool {
        self.bufs.cfg.is_empty()
    }

    /// Start from the first segment at the next entry.
    pub fn restart(&mut self) {
        self.started = false;
    }

    /// Replaces the script by `bufs` (the old buffers are left in `bufs`, to be freed off the
    /// loop); it restarts at the next entry.
    pub fn swap(&mut self, bufs: &mut ScriptBuffers) {
        core::mem::swap(&mut self.bufs, bufs);
        self.bufs.resolved.clear();
        self.started = false;
    }

    /// Progress: (time, segment index, done).
    pub fn progress(&self) -> (f64, usize, bool) {
        let total: f64 = self.bufs.cfg.iter().map(|s| s.duration).sum();
        (self.time, self.segment, self.started && self.time >= total)
    }

    fn start(&mut self, p1: Pose, p2: Pose, posture: [f64; MAX_JOINTS]) {
        let resolved = &mut self.bufs.resolved;
        resolved.clear();
        let mut cur = [
            ArmTarget { p: p1.p, q: p1.q },
            ArmTarget { p: p2.p, q: p2.q },
        ];
        let mut posture = posture;
        let mut start = 0.0;
        for s in &self.bufs.cfg {
            let mut to = cur;
            if let Some(p) = s.left_pos {
                to[0].p = Vector3::from(p);
            }
            if let Some(q) = s.left_quat {
                to[0].q = Quat::normalize(q[0], q[1], q[2], q[3])
                    .unwrap_or(cur[0].q)
                    .aligned_with(&cur[0].q);
            }
            if let Some(p) = s.right_pos {
                to[1].p = Vector3::from(p);
            }
            if let Some(q) = s.right_quat {
                to[1].q = Quat::normalize(q[0], q[1], q[2], q[3])
                    .unwrap_or(cur[1].q)
                    .aligned_with(&cur[1].q);
            }
            let mut posture_to = posture;
            if let Some(p) = &s.posture {
                // the length is the robot's joint count (checked by `Controller::new`)
                if p.len() <= MAX_JOINTS {
                    posture_to[..p.len()].copy_from_slice(p);
                }
            }
            resolved.push(ResolvedSegment {
                posture_from: posture,
                posture_to,
                start,
                duration: s.duration,
                from: cur,
                to,
                gripper: s.gripper,
                payload_mass: s.payload_mass,
                left_com: s.left_com,
                k_pos: s.k_pos,
                k_rot: s.k_rot,
            });
            start += s.duration;
            cur = to;
            posture = posture_to;
        }
        self.time = 0.0;
        self.segment = usize::MAX;
        self.started = true;
    }
}

/// Sets the translational (`block` 0) or rotational (1) stiffness of both tasks (the damping
/// follows from its ratio).
fn set_k(robot: &mut Robot, block: usize, k: f64) {
    for i in 0..12 {
        if (i / 3) % 2 == block {
            robot.gains.k[(i, i)] = k;
        }
    }
    robot.damping.refresh();
}

impl Player for Script {
    fn enter(&mut self, robot: &mut Robot, _: &PlantState) {
        robot.kinematics();
        let [p1, p2] = robot.data.coop.arm_pose;
        if !self.started {
            let posture = robot.null_q;
            self.start(p1, p2, posture);
        } else if let Some(seg) = self.bufs.resolved.get_mut(self.segment) {
            // resumed after a safe hold: the current segment continues from here
            seg.from = [
                ArmTarget { p: p1.p, q: p1.q },
                ArmTarget { p: p2.p, q: p2.q },
            ];
            let el = self.time - seg.start;
            seg.start = self.time;
            seg.duration = (seg.duration - el).max(0.05);
        }
    }

    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) -> bool {
        let segs = &self.bufs.resolved;
        let n = segs.len();
        if n == 0 {
            // nothing to track (set_mode refuses an empty script): hold
            robot.hold(&st.q, &st.qdot, st.gripper_state);
            return true;
        }
        let t = self.time;
        let mut i = 0;
        while i + 1 < n && t >= segs[i].start + segs[i].duration {
            i += 1;
        }
        let seg = segs[i];
        if i != self.segment {
            self.segment = i;
            events.push(EventKind::Segment, i as f64);
            if let Some(g) = seg.gripper {
                robot.gripper_cmd = g;
            }
            if let Some(m) = seg.payload_mass {
                robot.payload_mass = m;
            }
            if let Some(c) = seg.left_com {
                robot.payload_com[0] = Vector3::from(c);
            }
            if let Some(k) = seg.k_pos {
                set_k(robot, 0, k);
            }
            if let Some(k) = seg.k_rot {
                set_k(robot, 1, k);
            }
        }
        let (s, sd, sdd) = min_jerk((t - seg.start) / seg.duration);
        let inv = 1.0 / seg.duration;
        let mut poses = [Pose::new(Vector3::zeros(), Quat::IDENTITY); 2];
        let mut tw = Vector12::zeros();
        let mut acc = Vector12::zeros();
        for arm in 0..2 {
            let (a, b) = (seg.from[arm], seg.to[arm]);
            let dp = b.p - a.p;
            let rv = rotation_error(&b.q, &a.q);
            poses[arm] = Pose::new(a.p + dp * s, Quat::from_rotation_vector(&(rv * s)) * a.q);
            tw.fixed_rows_mut::<3>(6 * arm)
                .copy_from(&(dp * (sd * inv)));
            tw.fixed_rows_mut::<3>(6 * arm + 3)
                .copy_from(&(rv * (sd * inv)));
            acc.fixed_rows_mut::<3>(6 * arm)
                .copy_from(&(dp * (sdd * inv * inv)));
            acc.fixed_rows_mut::<3>(6 * arm + 3)
                .copy_from(&(rv * (sdd * inv * inv)));
        }
        for j in 0..MAX_JOINTS {
            robot.null_q[j] = seg.posture_from[j] + (seg.posture_to[j] - seg.posture_from[j]) * s;
        }
        let g = CoopGeometry::new(&poses[0], &poses[1]);
        let target = Reference {
            pose: g.pose,
            velocity: g.velocity_map() * tw,
            acceleration: g.task_acceleration(&tw, &acc),
        };
        reference.phase = t;
        reference.nu = 1.0;
        self.time += robot.dt;
        robot.impedance(st, &target, None, None, reference)
    }
}
