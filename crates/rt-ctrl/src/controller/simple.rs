//! The players without a reference of their own: zero torque, hold, the joint move home and
//! the Cartesian hold of the pose at entry.

use pbd_dualarm::{absolute_relative, Reference};

use super::robot::Robot;
use super::{Events, Player};
use crate::logger::ReferenceSample;
use crate::wire::{PlantState, MAX_JOINTS};

/// Mode `zero`: zero torque.
pub struct Zero;

impl Player for Zero {
    fn tick(
        &mut self,
        robot: &mut Robot,
        _: &PlantState,
        _: &mut ReferenceSample,
        _: &mut Events,
    ) -> bool {
        robot.tau = [0.0; MAX_JOINTS];
        robot.kinematics();
        true
    }
}

/// Mode `hold`: gravity (and payload) compensation plus joint damping.
pub struct Hold;

impl Player for Hold {
    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        _: &mut ReferenceSample,
        _: &mut Events,
    ) -> bool {
        robot.hold(&st.q, &st.qdot, st.gripper_state);
        true
    }
}

/// Mode `joint`: joint impedance `kp (q_d - q) + kd (qdot_d - qdot)` plus compensation, `q_d`
/// a minimum-jerk move from the posture at entry to `home`.
pub struct Joint {
    pub kp: f64,
    pub kd: f64,
    pub move_time: f64,
    pub home: [f64; MAX_JOINTS],
    entry: [f64; MAX_JOINTS],
    ticks: u64,
}

impl Joint {
    pub fn new(kp: f64, kd: f64, move_time: f64, home: [f64; MAX_JOINTS]) -> Self {
        Joint {
            kp,
            kd,
            move_time: move_time.max(1e-3),
            home,
            entry: [0.0; MAX_JOINTS],
            ticks: 0,
        }
    }
}

impl Player for Joint {
    fn enter(&mut self, _: &mut Robot, st: &PlantState) {
        self.entry = st.q;
        self.ticks = 0;
    }

    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        _: &mut ReferenceSample,
        _: &mut Events,
    ) -> bool {
        robot.compensation(st.gripper_state);
        let t = self.ticks as f64 * robot.dt;
        let (s, sd, _) = super::script::min_jerk(t / self.move_time);
        for i in 0..robot.n {
            let d = self.home[i] - self.entry[i];
            let qd_ref = d * sd / self.move_time;
            robot.tau[i] +=
                self.kp * (self.entry[i] + d * s - st.q[i]) + self.kd * (qd_ref - st.qdot[i]);
        }
        self.ticks += 1;
        true
    }
}

/// Mode `cartesian`: the bi-manual impedance law holding the cooperative pose at entry.
pub struct Cartesian {
    target: Reference,
}

impl Default for Cartesian {
    fn default() -> Self {
        Cartesian {
            target: Reference::at_rest(Default::default()),
        }
    }
}

impl Player for Cartesian {
    fn enter(&mut self, robot: &mut Robot, _: &PlantState) {
        robot.kinematics();
        let [p1, p2] = robot.data.coop.arm_pose;
        self.target = Reference::at_rest(absolute_relative(&p1, &p2));
    }

    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
        _: &mut Events,
    ) -> bool {
        robot.impedance(st, &self.target, None, None, reference)
    }
}
