//! Mode `teach`: the player around [`crate::teach::Teach`] (kinesthetic refinement, section
//! III): the skill under the per-arm teaching stiffness, its phase driven by the operator's
//! push (eq. 17-18), the path blended and re-encoded at every change of direction (eq. 19-20).

use pbd_dualarm::ControlGains;

use super::robot::{DampingSchedule, OwnLaw, Robot, VELOCITY_BRAKE};
use super::{Events, Player};
use crate::logger::{EventKind, ReferenceSample};
use crate::teach::{Teach, WorkerReport};
use crate::wire::PlantState;

/// The teach player: teach mode's state and its gains.
pub struct TeachPlayer {
    pub teach: Teach,
    gains: ControlGains,
    damping: DampingSchedule,
}

impl TeachPlayer {
    pub fn new(teach: Teach, gains: ControlGains, damping: DampingSchedule) -> Self {
        TeachPlayer {
            teach,
            gains,
            damping,
        }
    }
}

impl Player for TeachPlayer {
    fn enter(&mut self, robot: &mut Robot, _: &PlantState) {
        robot.kinematics();
        self.teach.enter(robot.data.coop.arm_pose, robot.dt);
    }

    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) -> bool {
        let teach = &mut self.teach;
        // a finished re-encoding takes over between ticks, then the DMP steps at the nu
        // inferred last tick
        if let Some(ms) = teach.take_update() {
            events.push(EventKind::DmpHandover, ms);
        }
        while let Some(r) = teach.take_report() {
            match r {
                WorkerReport::Saved { ok: true, cycles } => {
                    events.push(EventKind::SkillSaved, cycles as f64)
                }
                WorkerReport::Saved { ok: false, .. } => events.push(EventKind::SaveFailed, 0.0),
                WorkerReport::ReencodeFailed => events.push(EventKind::ReencodeFailed, 0.0),
            }
        }
        let target = teach.reference(robot.dt);
        let status = teach.status();
        reference.phase = status.phase;
        reference.nu = status.nu;
        reference.cycle = u64::from(status.cycle);
        reference.direction = f64::from(status.direction);
        let k_posture = robot.k_posture;
        let law = OwnLaw {
            gains: &mut self.gains,
            damping: &mut self.damping,
            k_posture,
            velocity_brake: VELOCITY_BRAKE,
        };
        if !robot.impedance(st, &target, Some(law), None, reference) {
            return false;
        }
        // after the law: the push, the wrenches, the recording (see crate::teach)
        let f_e = robot.environment_wrench(st);
        if let Some(cycle) = teach.after_law(&robot.data, &f_e, &target.pose, robot.dt) {
            events.push(EventKind::TeachTurn, cycle as f64);
        }
        let w = &robot.data.control.wrench;
        for i in 0..12 {
            reference.f_inferred[i] = -w[i];
        }
        let (f, sigma) = teach.measured();
        reference.f_measured = *f;
        reference.sigma = *sigma;
        true
    }
}
