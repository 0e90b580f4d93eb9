//! Mode `dmp`: the bi-manual impedance law tracking a `pbd_dmp::BimanualDmp` (absolute and
//! relative pose on one phase) stepped every tick at speed scale `nu` (negative: backwards,
//! footnote 2's reverse DMP), with a skill's gripper events given when the phase passes them
//! and its null space steered along the skill's posture path (the joint path the
//! configuration search tracked, `initial_configuration.posture`).

use pbd_dmp::{BimanualDmp, BimanualSystem, DmpState};
use pbd_dualarm::{Reference, Vector12};

use super::robot::Robot;
use super::{Events, Player};
use crate::logger::ReferenceSample;
use crate::wire::{PlantState, MAX_JOINTS};

/// A gripper command of a skill, given when the DMP phase reaches `phase` (eq. 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperStep {
    pub phase: f64,
    /// Which hands the command applies to (left, right).
    pub hands: [bool; 2],
    /// `GRIPPER_OPEN` or `GRIPPER_CLOSED`.
    pub command: u64,
}

/// A joint path along the phase (wire order) the null space follows (eq. 30's `qdot_0`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PosturePath {
    /// Decreasing phases.
    pub phases: Vec<f64>,
    pub q: Vec<[f64; MAX_JOINTS]>,
    /// The largest speed scale `nu` at each sample ([`PosturePath::limit_speed`]); empty:
    /// unlimited.
    pub speed_limit: Vec<f64>,
}

/// How fast the speed limit of a posture path may change along it [1/s of nominal time], so
/// that `nu` never steps: where the joints' velocity limits bind, either way.
pub const JOINT_SPEED_SLEW: f64 = 4.0;
/// How fast the speed limit falls before a contact's speed cap [1/s of nominal time].
pub const CONTACT_SPEED_FALL: f64 = 4.0;
/// How fast the speed limit rises after a contact's speed cap [1/s of nominal time]: slower
/// than it falls, since the latch comes at the end of the relative insertion's window (at 4
/// the median relative peak rose from 8.4 to 11.2 N; docs/playback.md, the speed limit).
pub const CONTACT_SPEED_RISE: f64 = 2.0;

/// The nominal time [s] at which a DMP of duration `tau` and phase rate `alpha_x` reaches
/// phase `x` (eq. 10: `tau / alpha_x ln(1 / x)`).
pub(super) fn nominal_time(x: f64, tau: f64, alpha_x: f64) -> f64 {
    tau / alpha_x * (1.0 / x.max(1e-12)).ln()
}

impl PosturePath {
    /// The samples around phase `x` and the share `u` of the way between them (the same
    /// sample twice, `u = 0`, beyond the ends); `None` when empty.
    fn locate(&self, x: f64) -> Option<(usize, usize, f64)> {
        let n = self.phases.len();
        if n == 0 {
            return None;
        }
        // phases decrease: the first sample at or below x
        let k = self.phases.partition_point(|p| *p > x);
        if k == 0 || k == n {
            let k = k.min(n - 1);
            return Some((k, k, 0.0));
        }
        let (x0, x1) = (self.phases[k - 1], self.phases[k]);
        let u = if x0 > x1 { (x0 - x) / (x0 - x1) } else { 0.0 };
        Some((k - 1, k, u))
    }

    /// The posture at phase `x` (linear between the samples, held beyond them) into `out`.
    pub(super) fn at(&self, x: f64, out: &mut [f64; MAX_JOINTS]) {
        if let Some((a, b, u)) = self.locate(x) {
            for i in 0..MAX_JOINTS {
                out[i] = self.q[a][i] + (self.q[b][i] - self.q[a][i]) * u;
            }
        }
    }

    /// The speed limit at phase `x` (linear between the samples; infinite without a limit).
    pub(super) fn speed_limit_at(&self, x: f64) -> f64 {
        match self.locate(x) {
            Some((a, b, u)) if !self.speed_limit.is_empty() => {
                self.speed_limit[a] + (self.speed_limit[b] - self.speed_limit[a]) * u
            }
            _ => f64::INFINITY,
        }
    }

    /// Off the loop: the speed limits for a DMP of duration `tau` and phase rate `alpha_x`
    /// (eq. 10: phase `x` is reached at nominal time `tau / alpha_x ln(1 / x)`) and the joint
    /// velocity limits `v_max` (wire order). Between two samples the path moves joint `j` by
    /// `dq_j` in the nominal time `dt`; played at `nu` that is the speed `nu |dq_j| / dt`, so
    /// the stretch allows `nu <= fraction min_j v_j dt / |dq_j|`. A sample takes the lower
    /// limit of its two stretches and of its entry of `caps` (one per sample, or empty: none).
    /// Each of the two limits is lowered so that it changes by at most its slew per nominal
    /// second: [`JOINT_SPEED_SLEW`] for the stretches', [`CONTACT_SPEED_FALL`] before a cap
    /// and [`CONTACT_SPEED_RISE`] after it for the caps'.
    pub(super) fn limit_speed(
        &mut self,
        tau: f64,
        alpha_x: f64,
        v_max: &[f64; MAX_JOINTS],
        fraction: f64,
        caps: &[f64],
    ) {
        let n = self.phases.len();
        if n < 2 {
            self.speed_limit.clear();
            return;
        }
        let time = |x: f64| nominal_time(x, tau, alpha_x);
        let stretch: Vec<f64> = (0..n - 1)
            .map(|k| {
                let dt = time(self.phases[k + 1]) - time(self.phases[k]);
                (0..MAX_JOINTS)
                    .map(|j| {
                        let dq = (self.q[k + 1][j] - self.q[k][j]).abs();
                        if dq > 0.0 {
                            fraction * v_max[j] * dt / dq
                        } else {
                            f64::INFINITY
                        }
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let joint: Vec<f64> = (0..n)
            .map(|k| {
                let before = if k > 0 { stretch[k - 1] } else { f64::INFINITY };
                before.min(stretch.get(k).copied().unwrap_or(f64::INFINITY))
            })
            .collect();
        let cap: Vec<f64> = (0..n)
            .map(|k| caps.get(k).copied().unwrap_or(f64::INFINITY))
            .collect();
        let joint = self.slewed(joint, JOINT_SPEED_SLEW, JOINT_SPEED_SLEW, &time);
        let cap = self.slewed(cap, CONTACT_SPEED_RISE, CONTACT_SPEED_FALL, &time);
        self.speed_limit = joint.iter().zip(&cap).map(|(j, c)| j.min(*c)).collect();
    }

    /// `limit` (one per sample) lowered so that along the path it rises by at most `rise` and
    /// falls by at most `fall` per second of nominal time.
    fn slewed(
        &self,
        mut limit: Vec<f64>,
        rise: f64,
        fall: f64,
        time: &dyn Fn(f64) -> f64,
    ) -> Vec<f64> {
        let dt = |k: usize| time(self.phases[k + 1]) - time(self.phases[k]);
        for k in 0..limit.len() - 1 {
            limit[k + 1] = limit[k + 1].min(limit[k] + rise * dt(k));
        }
        for k in (0..limit.len() - 1).rev() {
            limit[k] = limit[k].min(limit[k + 1] + fall * dt(k));
        }
        limit
    }
}

/// A skill's posture path in the order of the `wire` joint names (empty when the skill has
/// none).
pub(super) fn posture_path<S: AsRef<str>>(
    ic: &pbd_learn::skill::InitialConfiguration,
    wire: &[S],
) -> Result<PosturePath, String> {
    if ic.posture.is_empty() {
        return Ok(PosturePath::default());
    }
    let index: Vec<usize> = wire
        .iter()
        .map(AsRef::as_ref)
        .map(|w| {
            ic.joint_names.iter().position(|n| n == w).ok_or_else(|| {
                format!(
                    "initial_configuration: no joint {w:?} (joint names {:?})",
                    ic.joint_names
                )
            })
        })
        .collect::<Result<_, _>>()?;
    if ic.posture_phases.len() != ic.posture.len()
        || ic
            .posture
            .iter()
            .any(|r| r.len() != ic.joint_names.len() || r.iter().any(|v| !v.is_finite()))
        || ic.posture_phases.iter().any(|x| !x.is_finite())
        || ic.posture_phases.windows(2).any(|w| w[1] > w[0])
    {
        return Err(
            "initial_configuration: posture path malformed (lengths, NaN or phases not decreasing)"
                .into(),
        );
    }
    Ok(PosturePath {
        speed_limit: Vec::new(),
        phases: ic.posture_phases.clone(),
        q: ic
            .posture
            .iter()
            .map(|r| std::array::from_fn(|i| index.get(i).map_or(0.0, |&k| r[k])))
            .collect(),
    })
}

/// The reference of a `[dmp] path`: a skill file (`pbd-learn`, format `pbd-skill`: its `dmp`,
/// its gripper events and its posture path, in the order of the `wire` joint names) or a bare
/// `BimanualDmp` JSON (`pbd-dmp`, neither).
pub fn reference_dmp<S: AsRef<str>>(
    text: &str,
    wire: &[S],
) -> Result<(BimanualDmp, Vec<GripperStep>, PosturePath), String> {
    let format = serde_json::from_str::<serde_json::Value>(text)
        .map_err(|e| e.to_string())?
        .get("format")
        .and_then(|f| f.as_str().map(str::to_owned));
    if format.as_deref() != Some(pbd_learn::skill::SKILL_FORMAT) {
        return Ok((
            BimanualDmp::from_json(text).map_err(|e| e.to_string())?,
            Vec::new(),
            PosturePath::default(),
        ));
    }
    let skill = pbd_learn::Skill::from_json(text).map_err(|e| e.to_string())?;
    let steps = gripper_steps(&skill)?;
    let posture = posture_path(&skill.initial_configuration, wire)?;
    Ok((skill.dmp, steps, posture))
}

/// A skill's gripper events in the order the phase reaches them.
pub(super) fn gripper_steps(skill: &pbd_learn::Skill) -> Result<Vec<GripperStep>, String> {
    let mut steps = skill
        .gripper
        .iter()
        .map(|g| {
            let hands = match g.arm.as_str() {
                "left" => [true, false],
                "right" => [false, true],
                "both" => [true, true],
                other => return Err(format!("gripper event: unknown arm {other:?}")),
            };
            let command = match g.action.as_str() {
                "open" => crate::wire::GRIPPER_OPEN,
                "close" => crate::wire::GRIPPER_CLOSED,
                other => return Err(format!("gripper event: unknown action {other:?}")),
            };
            if !g.x.is_finite() {
                return Err("gripper event: phase is not finite".into());
            }
            Ok(GripperStep {
                phase: g.x,
                hands,
                command,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    // the phase decreases along the movement: events in the order they are reached
    steps.sort_by(|a, b| b.phase.total_cmp(&a.phase));
    Ok(steps)
}

/// Gives the gripper commands of `steps[*done..]` the phase `x` has passed, each once, into
/// `cmd`; `true` when one of them opened a hand.
pub(super) fn give_gripper_events(
    steps: &[GripperStep],
    done: &mut usize,
    x: f64,
    cmd: &mut [u64; 2],
) -> bool {
    let mut opened = false;
    while let Some(g) = steps.get(*done) {
        if x > g.phase {
            break;
        }
        for (c, &hand) in cmd.iter_mut().zip(&g.hands) {
            if hand {
                *c = g.command;
            }
        }
        opened |= g.command == crate::wire::GRIPPER_OPEN;
        *done += 1;
    }
    opened
}

/// The reference of a DMP state: pose, velocity `|nu| / tau` times the scaled velocities
/// (eq. 6-9), acceleration by difference from `v_prev` (zero on the `first` step).
pub fn dmp_state_reference(
    state: &DmpState<BimanualSystem>,
    v_prev: &Vector12,
    dt: f64,
    first: bool,
) -> Reference {
    let ((pa, oa), (pr, or)) = state.system();
    let k = state.speed_over_tau();
    let pose = pbd_learn::pipeline::dmp_pose(state);
    let mut v = Vector12::zeros();
    for i in 0..3 {
        v[i] = k * pa.z[i];
        v[3 + i] = k * oa.eta[i];
        v[6 + i] = k * pr.z[i];
        v[9 + i] = k * or.eta[i];
    }
    let acceleration = if first {
        Vector12::zeros()
    } else {
        (v - v_prev) / dt
    };
    Reference {
        pose,
        velocity: v,
        acceleration,
    }
}

/// The DMP player.
pub struct Dmp {
    dmp: BimanualDmp,
    state: DmpState<BimanualSystem>,
    nu: f64,
    /// The skill's gripper events and how many of them were given (forward playback).
    gripper: Vec<GripperStep>,
    gripper_done: usize,
    v_prev: Vector12,
    first: bool,
    target: Reference,
    posture: PosturePath,
}

impl Dmp {
    pub fn new(dmp: BimanualDmp, gripper: Vec<GripperStep>, posture: PosturePath, nu: f64) -> Self {
        let state = dmp.start_state();
        Dmp {
            dmp,
            state,
            nu,
            gripper,
            gripper_done: 0,
            v_prev: Vector12::zeros(),
            first: true,
            target: Reference::at_rest(Default::default()),
            posture,
        }
    }
}

impl Player for Dmp {
    /// A re-entry (after a safe hold) continues from the current phase.
    fn enter(&mut self, _: &mut Robot, _: &PlantState) {
        self.first = true;
    }

    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
        _: &mut Events,
    ) -> bool {
        if self.dmp.step(&mut self.state, robot.dt, self.nu).is_ok() {
            give_gripper_events(
                &self.gripper,
                &mut self.gripper_done,
                self.state.phase(),
                &mut robot.gripper_cmd,
            );
            self.target = dmp_state_reference(&self.state, &self.v_prev, robot.dt, self.first);
            // the redundancy follows the joint path the configuration search tracked
            self.posture.at(self.state.phase(), &mut robot.null_q);
            self.v_prev = self.target.velocity;
            self.first = false;
        }
        reference.phase = self.state.phase();
        reference.nu = self.nu;
        robot.impedance(st, &self.target, None, None, reference)
    }
}
