//! What every player shares: the robot model and its workspace, the robot state in model
//! order, the commanded torques, grippers and payloads, and the bi-manual impedance law that
//! the Cartesian players run (eq. 28-32).

use nalgebra::{Vector3, Vector6};
use pbd_dualarm::{
    control_law, cooperative_jacobians, force_map, frame_pose, gravity_torques,
    joint_limit_band_velocity, ControlGains, ControlInput, Damping, Data, Model, Reference,
    Vector12,
};

use crate::logger::ReferenceSample;
use crate::wire::{PlantState, GRIPPER_CLOSED, MAX_JOINTS};

/// The modal damping of eq. 29 on the task-space inertia `Lambda(q)` ([`Damping::Ratio`])
/// designed every `every` ticks and kept as a fixed matrix in between: the design (an
/// eigen-decomposition) costs about as much as the rest of the law, and `Lambda` changes slowly.
#[derive(Debug, Clone, Copy)]
pub struct DampingSchedule {
    zeta: f64,
    every: u64,
    age: u64,
}

impl DampingSchedule {
    pub fn new(zeta: f64, every: u64) -> Self {
        DampingSchedule {
            zeta,
            every: every.max(1),
            age: 0,
        }
    }

    /// Design again on the next tick (the stiffness changed).
    pub fn refresh(&mut self) {
        self.age = 0;
    }

    fn before(&self, gains: &mut ControlGains) {
        if self.age == 0 {
            gains.damping = Damping::Ratio(self.zeta);
        }
    }

    fn after(&mut self, gains: &mut ControlGains, data: &Data) {
        if self.age == 0 {
            gains.damping = Damping::Fixed(data.control.damping_matrix);
        }
        self.age = (self.age + 1) % self.every;
    }
}

/// A player's own law (instead of the robot's `gains`, `damping` and `k_posture`): its
/// gains, their damping schedule and its null-space posture gain [1/s].
pub struct OwnLaw<'a> {
    pub gains: &'a mut ControlGains,
    pub damping: &'a mut DampingSchedule,
    pub k_posture: f64,
    /// The velocity brake's share ([`VELOCITY_BRAKE`], or [`PLAY_VELOCITY_BRAKE`]).
    pub velocity_brake: f64,
}

/// Share of a joint's speed beyond its guard that the velocity brake takes out per tick (for
/// a joint on its own: one coupled to others, `H_ii (H^-1)_ii` up to 9 on the LWR's joints 1
/// and 3, is braked harder, which the one-sided brake turns into a drop below its guard, never
/// into a swing).
pub const VELOCITY_BRAKE: f64 = 0.3;

/// The velocity brake's share in play mode, where a joint past its speed limit fails the
/// trial: at [`VELOCITY_BRAKE`] the refined skill's wrist reached 1.02 times its limit at the
/// end of the transport on 4 of 100 trials (docs/playback.md). Teaching keeps the gentler
/// brake its sessions were measured with.
pub const PLAY_VELOCITY_BRAKE: f64 = 0.9;

/// The robot as the players see it. Nothing here allocates after [`Robot::new`].
pub struct Robot {
    pub model: Model,
    pub data: Data,
    /// Cartesian gains of the impedance players (script segments may change them) and the
    /// schedule of their damping design.
    pub gains: ControlGains,
    pub damping: DampingSchedule,
    /// Loop period [s].
    pub dt: f64,
    /// Joints of the robot (the model's dofs, the first `n` entries of the wire arrays).
    pub n: usize,
    /// wire index -> model dof index (the first `n` entries)
    pub perm: [usize; MAX_JOINTS],
    /// URDF effort limits (wire order).
    pub effort: [f64; MAX_JOINTS],
    /// Joint damping of hold and safe hold [N m s/rad].
    pub hold_kd: f64,
    /// Null-space posture target (wire order) and its gain.
    pub null_q: [f64; MAX_JOINTS],
    pub k_posture: f64,
    /// Null-space joint-limit avoidance near the limits (added to the posture pull): gain
    /// [1/s] and band [rad].
    pub k_limit: f64,
    pub limit_margin: f64,
    pub gripper_cmd: [u64; 2],
    pub payload_mass: [f64; 2],
    pub payload_com: [Vector3<f64>; 2],
    /// Model frames of the wrist F/T sensors (left, right).
    pub sensors: [usize; 2],
    /// Commanded torques (wire order), before saturation.
    pub tau: [f64; MAX_JOINTS],
    /// Joint speeds above which the velocity brake of the Cartesian law acts (wire order,
    /// `gains.velocity_guard` times the URDF velocity limits) [rad/s].
    pub velocity_guard: [f64; MAX_JOINTS],
    /// The brake also caps the speed towards a URDF limit at the distance to it over this
    /// time [s] (0: off; `gains.limit_brake_s`).
    pub limit_brake_s: f64,
    /// URDF position limits (wire order; infinite for an unlimited joint) [rad or m].
    pub lower: [f64; MAX_JOINTS],
    pub upper: [f64; MAX_JOINTS],
    /// Ticks on which the brake acted on some joint (the run summary's `velocity_braked`).
    pub velocity_braked: u64,
    // state and scratch in model order
    q: Vec<f64>,
    qd: Vec<f64>,
    qd0: Vec<f64>,
    qd_limit: Vec<f64>,
    zero12: Vector12,
}

impl Robot {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Model,
        gains: ControlGains,
        damping: DampingSchedule,
        dt: f64,
        perm: [usize; MAX_JOINTS],
        effort: [f64; MAX_JOINTS],
        hold_kd: f64,
        k_posture: f64,
        payload_mass: [f64; 2],
        payload_com: [Vector3<f64>; 2],
        sensors: [usize; 2],
        velocity_guard: f64,
        (k_limit, limit_margin): (f64, f64),
        limit_brake_s: f64,
    ) -> Self {
        let n = model.nv();
        // entries past `n` are never read: the guard 0, the limits unbounded
        let joint = |i: usize| (i < n).then(|| &model.joints[perm[i]]);
        let guard = std::array::from_fn(|i| joint(i).map_or(0.0, |j| velocity_guard * j.velocity));
        let lower = std::array::from_fn(|i| match joint(i) {
            Some(j) if j.limited => j.lower,
            _ => f64::NEG_INFINITY,
        });
        let upper = std::array::from_fn(|i| match joint(i) {
            Some(j) if j.limited => j.upper,
            _ => f64::INFINITY,
        });
        Robot {
            data: Data::new(&model),
            model,
            gains,
            damping,
            dt,
            n,
            perm,
            effort,
            hold_kd,
            null_q: [0.0; MAX_JOINTS],
            k_posture,
            k_limit,
            limit_margin,
            gripper_cmd: [0; 2],
            payload_mass,
            payload_com,
            sensors,
            tau: [0.0; MAX_JOINTS],
            velocity_guard: guard,
            limit_brake_s,
            lower,
            upper,
            velocity_braked: 0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qd0: vec![0.0; n],
            qd_limit: vec![0.0; n],
            zero12: Vector12::zeros(),
        }
    }

    /// Loads a state (wire order) into the model-order buffers.
    pub fn load_state(&mut self, q: &[f64; MAX_JOINTS], qd: &[f64; MAX_JOINTS]) {
        for i in 0..self.n {
            self.q[self.perm[i]] = q[i];
            self.qd[self.perm[i]] = qd[i];
        }
    }

    /// FK and the TCP Jacobians at the loaded state (`data.coop.arm_pose` etc.).
    pub fn kinematics(&mut self) {
        // inputs are checked by the watchdog, so this cannot fail
        let _ = cooperative_jacobians(&self.model, &mut self.data, &self.q);
    }

    /// Gravity + payload torques at the loaded state into `tau` (wire order); also runs FK
    /// and the TCP Jacobians.
    pub fn compensation(&mut self, gripper: [u64; 2]) {
        self.kinematics();
        let _ = gravity_torques(&self.model, &mut self.data, &self.q);
        for i in 0..self.n {
            self.tau[i] = self.data.gravity[self.perm[i]];
        }
        self.add_payload(gripper);
    }

    /// Adds the weight of each closed gripper's payload at its centre of mass
    /// (`-J_i^T [m g; r x m g]`, what the motors must hold up).
    pub fn add_payload(&mut self, gripper: [u64; 2]) {
        for arm in 0..2 {
            let m = self.payload_mass[arm];
            if m <= 0.0 || gripper[arm] != GRIPPER_CLOSED {
                continue;
            }
            let pose = self.data.coop.arm_pose[arm];
            let r = pose.q.rotate(&self.payload_com[arm]);
            let f = Vector3::new(0.0, 0.0, m * 9.81);
            let mom = r.cross(&f);
            let j = &self.data.coop.j_tcp;
            for i in 0..self.n {
                let c = self.perm[i];
                let mut acc = 0.0;
                for k in 0..3 {
                    acc += j[(6 * arm + k, c)] * f[k] + j[(6 * arm + 3 + k, c)] * mom[k];
                }
                self.tau[i] += acc;
            }
        }
    }

    /// The measured absolute and relative wrench the robot exerts on the environment,
    /// `[F_a, M_a, F_r, M_r]` (eq. 21-24): each wrist sensor's reading (in its frame) turned
    /// into the hand's wrench at its TCP in world axes, the weight of a closed gripper's
    /// payload removed, mapped by `force_map`. Needs the kinematics of the loaded state.
    pub fn environment_wrench(&self, st: &PlantState) -> Vector12 {
        let mut f_tcp = Vector12::zeros();
        let [a1, a2] = self.data.coop.arm_pose;
        let readings = [&st.wrench_left, &st.wrench_right];
        for arm in 0..2 {
            let s = frame_pose(&self.data, self.sensors[arm]);
            let ws = readings[arm];
            let f_s = s.q.rotate(&Vector3::new(ws[0], ws[1], ws[2]));
            let m_s = s.q.rotate(&Vector3::new(ws[3], ws[4], ws[5]));
            let tcp = if arm == 0 { a1 } else { a2 };
            let m = if st.gripper_state[arm] == GRIPPER_CLOSED {
                self.payload_mass[arm]
            } else {
                0.0
            };
            let g = Vector3::new(0.0, 0.0, -9.81 * m);
            let r = tcp.q.rotate(&self.payload_com[arm]);
            let f = g - f_s;
            let mom = r.cross(&g) - (m_s + (s.p - tcp.p).cross(&f_s));
            f_tcp.fixed_rows_mut::<3>(6 * arm).copy_from(&f);
            f_tcp.fixed_rows_mut::<3>(6 * arm + 3).copy_from(&mom);
        }
        force_map(&a1, &a2, &f_tcp)
    }

    /// The velocity brake: a joint faster than its guard gets the damping torque
    /// `-share H_ii / dt (|qdot| - guard) sign(qdot)`, which takes that share of the
    /// excess out per tick (a task the arm can only follow by outrunning a joint's limit, such
    /// as a wrist turning through its alignment, then lags instead; see docs/playback.md).
    /// Moving towards a position limit, the guard is at most the distance to that limit over
    /// `limit_brake_s`: the joint slows down as it nears the limit and stops at it, whatever
    /// the task asks (the task lags instead).
    fn brake_velocity(&mut self, st: &PlantState, share: f64) {
        let mut braked = false;
        for i in 0..self.n {
            let mut guard = self.velocity_guard[i];
            if self.limit_brake_s > 0.0 {
                let room = if st.qdot[i] > 0.0 {
                    self.upper[i] - st.q[i]
                } else {
                    st.q[i] - self.lower[i]
                };
                guard = guard.min(room.max(0.0) / self.limit_brake_s);
            }
            let excess = st.qdot[i].abs() - guard;
            if excess > 0.0 {
                let c = self.perm[i];
                let gain = share * self.data.mass_matrix[(c, c)] / self.dt;
                self.tau[i] -= gain * excess * st.qdot[i].signum();
                braked = true;
            }
        }
        self.velocity_braked += u64::from(braked);
    }

    /// Gravity (and payload) compensation at `q` plus joint damping: hold and safe hold.
    pub fn hold(&mut self, q: &[f64; MAX_JOINTS], qdot: &[f64; MAX_JOINTS], gripper: [u64; 2]) {
        self.load_state(q, qdot);
        self.compensation(gripper);
        for i in 0..self.n {
            self.tau[i] -= self.hold_kd * qdot[i];
        }
    }

    /// The bi-manual impedance law (eq. 28-32) tracking `target` with the player's own `law`
    /// (the robot's gains, damping and posture gain when `None`), the null space pulled
    /// towards `null_q` and away from the joint limits (eq. 30's `qdot_0`);
    /// `forces` = (`F_d`, `F_e`) of eq. 29 (zero when `None`: pure impedance); payload
    /// compensation; fills the Cartesian part of `reference` (reference arm positions, the
    /// nominal cooperative pose, stiffness, `W_a`, tracking error). `false` when the law
    /// rejected its input.
    pub fn impedance(
        &mut self,
        st: &PlantState,
        target: &Reference,
        law: Option<OwnLaw<'_>>,
        forces: Option<(&Vector12, &Vector12)>,
        reference: &mut ReferenceSample,
    ) -> bool {
        let (gains, schedule, k_posture, brake) = match law {
            Some(l) => (l.gains, l.damping, l.k_posture, l.velocity_brake),
            None => (
                &mut self.gains,
                &mut self.damping,
                self.k_posture,
                VELOCITY_BRAKE,
            ),
        };
        // `self.q` holds this tick's state in model order (the controller loads it first);
        // the lengths match and the settings are range-checked, so this cannot fail
        let _ = joint_limit_band_velocity(
            &self.model,
            &self.q,
            self.k_limit,
            self.limit_margin,
            &mut self.qd_limit,
        );
        for i in 0..self.n {
            let c = self.perm[i];
            self.qd0[c] = k_posture * (self.null_q[i] - st.q[i]) + self.qd_limit[c];
        }
        schedule.before(gains);
        let (f_desired, f_measured) = forces.unwrap_or((&self.zero12, &self.zero12));
        let input = ControlInput {
            q: &self.q,
            qd: &self.qd,
            reference: target,
            f_desired,
            f_measured,
            qd0: &self.qd0,
        };
        if control_law(&self.model, &mut self.data, gains, &input).is_err() {
            return false;
        }
        schedule.after(gains, &self.data);
        for i in 0..self.n {
            self.tau[i] = self.data.control.tau_raw[self.perm[i]];
        }
        for i in 0..12 {
            reference.stiffness[i] = gains.k[(i, i)];
        }
        let w: Vector6<f64> = gains.w_a;
        reference.w_a = w.into();
        self.add_payload(st.gripper_state);
        self.brake_velocity(st, brake);
        let (a, b) = pbd_dualarm::arms_from_absolute_relative(&target.pose);
        reference.ref_left = a.p.into();
        reference.ref_right = b.p.into();
        let [pl, pr] = self.data.coop.arm_pose;
        let el = (a.p - pl.p).norm();
        let er = (b.p - pr.p).norm();
        reference.tracking_error = el.max(er);
        let pose = &target.pose;
        reference.absolute_position = pose.p_a.into();
        reference.absolute_orientation = pose.q_a.to_array();
        reference.relative_position = pose.p_r.into();
        reference.relative_orientation = pose.q_r.to_array();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{DEFAULT_URDF, WIRE_JOINTS};

    #[test]
    fn a_joint_faster_than_its_guard_is_braked() {
        let model = Model::from_urdf_str(DEFAULT_URDF, "left_tcp", "right_tcp")
            .unwrap()
            .with_armature(0.01)
            .unwrap();
        let perm: [usize; MAX_JOINTS] = std::array::from_fn(|i| {
            WIRE_JOINTS
                .get(i)
                .map_or(0, |name| model.joint_index(name).unwrap())
        });
        let gains = ControlGains::diagonal(&model, 1000.0, 60.0, 10.0);
        let dt = 5e-4;
        let mut robot = Robot::new(
            model,
            gains,
            DampingSchedule::new(1.0, 1),
            dt,
            perm,
            [100.0; MAX_JOINTS],
            2.0,
            2.0,
            [0.0; 2],
            [Vector3::zeros(); 2],
            [0, 0],
            0.85,
            (0.0, 0.15),
            0.1,
        );
        let q = [0.3; MAX_JOINTS];
        let mut model_q = vec![0.0; robot.model.nv()];
        for i in 0..WIRE_JOINTS.len() {
            model_q[perm[i]] = q[i];
        }
        pbd_dualarm::crba(&robot.model, &mut robot.data, &model_q).unwrap();
        let limits: Vec<f64> = perm
            .iter()
            .map(|&c| robot.model.joints[c].velocity)
            .collect();
        let limit = |i: usize| limits[i];
        let mut st = PlantState {
            q,
            ..Default::default()
        };
        // joint 6 (left_joint_6) 1.5 times over its limit, backwards; joint 3 below its guard
        st.qdot[6] = -1.5 * limit(6);
        st.qdot[3] = 0.8 * limit(3);
        robot.tau = [0.0; MAX_JOINTS];
        robot.brake_velocity(&st, VELOCITY_BRAKE);
        let h = robot.data.mass_matrix[(perm[6], perm[6])];
        let want = 0.3 * h / dt * (1.5 - 0.85) * limit(6);
        assert!(
            (robot.tau[6] - want).abs() < 1e-9 * want,
            "{} vs {want}",
            robot.tau[6]
        );
        assert!(robot
            .tau
            .iter()
            .enumerate()
            .all(|(i, t)| i == 6 || *t == 0.0));
        assert_eq!(robot.velocity_braked, 1);
        // play's share: three times the torque
        robot.tau = [0.0; MAX_JOINTS];
        robot.brake_velocity(&st, PLAY_VELOCITY_BRAKE);
        assert!((robot.tau[6] - 3.0 * want).abs() < 1e-9 * want);
        assert_eq!(robot.velocity_braked, 2);
        robot.velocity_braked = 1;
        // below every guard: nothing, and the count stays
        st.qdot[6] = 0.84 * limit(6);
        robot.tau = [0.0; MAX_JOINTS];
        robot.brake_velocity(&st, VELOCITY_BRAKE);
        assert_eq!(robot.tau, [0.0; MAX_JOINTS]);
        assert_eq!(robot.velocity_braked, 1);

        // 0.05 rad above the lower limit of joint 2 and moving down at 1 rad/s: the guard is
        // 0.05 / limit_brake_s = 0.5 rad/s; moving up (away) it is the plain guard
        let (lower, h2) = (robot.lower[2], robot.data.mass_matrix[(perm[2], perm[2])]);
        assert!(lower.is_finite() && robot.lower[2] < robot.upper[2]);
        st.qdot = [0.0; MAX_JOINTS];
        st.q[2] = lower + 0.05;
        st.qdot[2] = -1.0;
        robot.tau = [0.0; MAX_JOINTS];
        robot.brake_velocity(&st, VELOCITY_BRAKE);
        let want = 0.3 * h2 / dt * (1.0 - 0.05 / 0.1);
        assert!(
            (robot.tau[2] - want).abs() < 1e-6 * want,
            "{} vs {want}",
            robot.tau[2]
        );
        assert_eq!(robot.velocity_braked, 2);
        st.qdot[2] = 1.0;
        robot.tau = [0.0; MAX_JOINTS];
        robot.brake_velocity(&st, VELOCITY_BRAKE);
        assert_eq!(robot.tau, [0.0; MAX_JOINTS]);
        // past the limit, towards it: stopped (guard 0); off with limit_brake_s = 0
        st.q[2] = lower - 0.01;
        st.qdot[2] = -0.1;
        robot.brake_velocity(&st, VELOCITY_BRAKE);
        assert!((robot.tau[2] - 0.3 * h2 / dt * 0.1).abs() < 1e-6 * h2 / dt);
        robot.limit_brake_s = 0.0;
        robot.tau = [0.0; MAX_JOINTS];
        robot.brake_velocity(&st, VELOCITY_BRAKE);
        assert_eq!(robot.tau, [0.0; MAX_JOINTS]);
    }
}
