//! Mode `dmp`: the bi-manual impedance law tracking a `pbd_dmp::BimanualDmp` (absolute and
//! relative pose on one phase) stepped every tick at speed scale `nu` (negative: backwards,
//! footnote 2's reverse DMP), with a skill's gripper events given when the phase passes them.

use nalgebra::Vector3;
use pbd_dmp::{BimanualDmp, BimanualSystem, DmpState};
use pbd_dualarm::{CoopPose, Reference, Vector12};

use super::robot::Robot;
use super::{Events, Player};
use crate::logger::ReferenceSample;
use crate::wire::PlantState;

/// A gripper command of a skill, given when the DMP phase reaches `phase` (eq. 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperStep {
    pub phase: f64,
    /// Which hands the command applies to (left, right).
    pub hands: [bool; 2],
    /// `GRIPPER_OPEN` or `GRIPPER_CLOSED`.
    pub command: u64,
}

/// The reference of a `[dmp] path`: a skill file (`pbd-learn`, format `pbd-skill`: its `dmp`
/// and its gripper events) or a bare `BimanualDmp` JSON (`pbd-dmp`, no gripper events).
pub fn reference_dmp(text: &str) -> Result<(BimanualDmp, Vec<GripperStep>), String> {
    let format = serde_json::from_str::<serde_json::Value>(text)
        .map_err(|e| e.to_string())?
        .get("format")
        .and_then(|f| f.as_str().map(str::to_owned));
    if format.as_deref() != Some(pbd_learn::skill::SKILL_FORMAT) {
        return Ok((
            BimanualDmp::from_json(text).map_err(|e| e.to_string())?,
            Vec::new(),
        ));
    }
    let skill = pbd_learn::Skill::from_json(text).map_err(|e| e.to_string())?;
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
    Ok((skill.dmp, steps))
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
    let pose = CoopPose {
        p_a: Vector3::new(pa.y[0], pa.y[1], pa.y[2]),
        q_a: oa.q,
        p_r: Vector3::new(pr.y[0], pr.y[1], pr.y[2]),
        q_r: or.q,
    };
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
}

impl Dmp {
    pub fn new(dmp: BimanualDmp, gripper: Vec<GripperStep>, nu: f64) -> Self {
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
            // the skill's gripper commands, each once, when the phase passes it
            while let Some(g) = self.gripper.get(self.gripper_done) {
                if self.state.phase() > g.phase {
                    break;
                }
                for (cmd, &hand) in robot.gripper_cmd.iter_mut().zip(&g.hands) {
                    if hand {
                        *cmd = g.command;
                    }
                }
                self.gripper_done += 1;
            }
            self.target = dmp_state_reference(&self.state, &self.v_prev, robot.dt, self.first);
            self.v_prev = self.target.velocity;
            self.first = false;
        }
        reference.phase = self.state.phase();
        reference.nu = self.nu;
        robot.impedance(st, &self.target, None, reference)
    }
}
