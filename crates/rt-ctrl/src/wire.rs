//! The wire contract between the plant (MuJoCo simulation or, later, a hardware adapter) and the
//! controller. This file is the single source of truth for the layout; the Python plant mirrors
//! it with ctypes structures in `sim/pbd_sim/wire.py`, and `pbd-ctrl wire-layout` prints the
//! sizes and field offsets as JSON so a test (`sim/tests/test_sim_wire.py`) can compare the two.
//!
//! Rules: `#[repr(C)]`, only fixed-size `u64` / `f64` fields and arrays of them (no padding, no
//! pointers, no `usize`, no `bool`), an explicit iceoryx2 `#[type_name]` that both sides use, and
//! a `layout_version` field that changes whenever the layout does.
//!
//! Joints: the robot description's movable joints (revolute, continuous, prismatic) in the
//! order the URDF lists them, at most [`MAX_JOINTS`]; the arrays carry them in their first
//! `n_joints` entries (the rest are 0). Both sides read the count and the order from the same
//! URDF; every state carries `n_joints` and [`joint_names_hash`] so that a plant of another
//! robot is refused on its first state. For the embedded LWR robot: `torso_joint`,
//! `left_joint_1..7`, `right_joint_1..7` ([`LWR_JOINT_NAMES`]). Units SI.
//! Wrenches are `[fx, fy, fz, tx, ty, tz]` in the wrist F/T sensor frame
//! (`left_ft_sensor` / `right_ft_sensor`): the wrench that the tool side (hand, held part,
//! environment) exerts on the arm, as a real wrist sensor reads it.

use iceoryx2::prelude::ZeroCopySend;

/// Capacity of the joint arrays: the most movable joints a robot description may have.
pub const MAX_JOINTS: usize = 32;
/// Number of hands / wrist sensors / grippers (0 = left, 1 = right).
pub const N_ARMS: usize = 2;
/// Bumped whenever a field of [`PlantState`] or [`PlantCommand`] changes.
pub const LAYOUT_VERSION: u64 = 2;

/// iceoryx2 type name of [`PlantState`]; the Python mirror's `type_name()` returns the same.
pub const STATE_TYPE_NAME: &str = "pbd::PlantState";
/// iceoryx2 type name of [`PlantCommand`].
pub const COMMAND_TYPE_NAME: &str = "pbd::PlantCommand";

/// Service names are `"{prefix}/{suffix}"`; the prefix is configurable (`--prefix`) so that tests
/// and parallel runs never collide. Plant -> controller state samples (publish-subscribe).
pub const STATE_SERVICE: &str = "state";
/// Controller -> plant command samples (publish-subscribe).
pub const COMMAND_SERVICE: &str = "command";
/// Event the plant notifies after publishing a state.
pub const STATE_EVENT: &str = "state_ready";
/// Event the controller notifies after publishing a command.
pub const COMMAND_EVENT: &str = "command_ready";

/// Gripper state / command value: open (no grasp constraint).
pub const GRIPPER_OPEN: u64 = 0;
/// Gripper state / command value: closed (the part in the hand is held by a weld).
pub const GRIPPER_CLOSED: u64 = 1;

/// Command modes carried in [`PlantCommand::mode`]. The plant applies the torques whatever the
/// mode: the mode is informational (logs, plant-side diagnostics).
pub mod mode {
    /// No command computed yet / torques are zero.
    pub const ZERO_TORQUE: u64 = 0;
    /// Safe hold (damping, zero task force): what the watchdog falls back to.
    pub const HOLD: u64 = 1;
    /// Kinesthetic teaching / refinement.
    pub const TEACH: u64 = 2;
    /// A task under the Cartesian law: modes joint, cartesian, script, dmp and play (the
    /// reference channel's `mode` says which).
    pub const PLAY: u64 = 3;
    /// Plumbing test peer (`pbd-ctrl echo-hold`).
    pub const ECHO: u64 = 100;
}

/// Plant -> controller, one per tick k, published after `mj_step1`: positions and velocities of
/// tick k; the wrist wrenches and `tau_measured` come from the last completed step (tick k-1),
/// as a real sensor's reading lags one sample. The command of tick k is not applied yet.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("pbd::PlantState")]
pub struct PlantState {
    /// Tick index k, starting at 0 and incremented by exactly 1 per tick.
    pub seq: u64,
    /// [`LAYOUT_VERSION`] of the sender.
    pub layout_version: u64,
    /// Movable joints of the plant's robot, 1..=[`MAX_JOINTS`].
    pub n_joints: u64,
    /// [`joint_names_hash`] of the plant's joint names in wire order.
    pub joint_names_hash: u64,
    /// Gripper state per hand, [`GRIPPER_OPEN`] or [`GRIPPER_CLOSED`] (grasp weld active).
    pub gripper_state: [u64; N_ARMS],
    /// Simulation (or hardware) time of tick k in seconds.
    pub sim_time: f64,
    /// Joint positions [rad].
    pub q: [f64; MAX_JOINTS],
    /// Joint velocities [rad/s].
    pub qdot: [f64; MAX_JOINTS],
    /// Measured joint torques [N m]: the motor torques applied during the previous tick.
    pub tau_measured: [f64; MAX_JOINTS],
    /// Left wrist wrench [N, N m] in `left_ft_sensor`.
    pub wrench_left: [f64; 6],
    /// Right wrist wrench [N, N m] in `right_ft_sensor`.
    pub wrench_right: [f64; 6],
}

/// Controller -> plant, exactly one per received state, with the same `seq`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("pbd::PlantCommand")]
pub struct PlantCommand {
    /// Must equal the `seq` of the [`PlantState`] it answers.
    pub seq: u64,
    /// [`LAYOUT_VERSION`] of the sender.
    pub layout_version: u64,
    /// Joints the controller commands (the plant's `n_joints`).
    pub n_joints: u64,
    /// Controller mode, one of [`mode`].
    pub mode: u64,
    /// Gripper command per hand, [`GRIPPER_OPEN`] (release) or [`GRIPPER_CLOSED`] (grasp).
    pub gripper_cmd: [u64; N_ARMS],
    /// Joint torques [N m] (the plant clamps to the effort limits and reports the clamp).
    pub tau: [f64; MAX_JOINTS],
}

impl Default for PlantState {
    fn default() -> Self {
        Self {
            seq: 0,
            layout_version: LAYOUT_VERSION,
            n_joints: 0,
            joint_names_hash: 0,
            gripper_state: [GRIPPER_OPEN; N_ARMS],
            sim_time: 0.0,
            q: [0.0; MAX_JOINTS],
            qdot: [0.0; MAX_JOINTS],
            tau_measured: [0.0; MAX_JOINTS],
            wrench_left: [0.0; 6],
            wrench_right: [0.0; 6],
        }
    }
}

impl PlantState {
    /// This state with the joint count and [`joint_names_hash`] of the robot whose joints
    /// are `names` (wire order).
    pub fn for_robot<S: AsRef<str>>(mut self, names: &[S]) -> Self {
        self.n_joints = names.len() as u64;
        self.joint_names_hash = joint_names_hash(names);
        self
    }
}

impl Default for PlantCommand {
    fn default() -> Self {
        Self {
            seq: 0,
            layout_version: LAYOUT_VERSION,
            n_joints: 0,
            mode: mode::ZERO_TORQUE,
            gripper_cmd: [GRIPPER_OPEN; N_ARMS],
            tau: [0.0; MAX_JOINTS],
        }
    }
}

/// One field of a wire struct: name, byte offset, element type and element count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldLayout {
    /// Field name, identical in the ctypes mirror.
    pub name: &'static str,
    /// Byte offset from the start of the struct.
    pub offset: usize,
    /// `"u64"` or `"f64"`.
    pub elem: &'static str,
    /// Number of elements (1 for a scalar).
    pub count: usize,
}

/// Layout of one wire struct.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StructLayout {
    /// iceoryx2 type name.
    pub type_name: &'static str,
    /// `size_of` in bytes.
    pub size: usize,
    /// `align_of` in bytes.
    pub align: usize,
    /// Fields in declaration order.
    pub fields: Vec<FieldLayout>,
}

/// One [`FieldLayout`] entry of a `#[repr(C)]` struct (also used by the logger's records).
macro_rules! field {
    ($t:ty, $f:ident, $elem:literal, $count:expr) => {
        $crate::wire::FieldLayout {
            name: stringify!($f),
            offset: core::mem::offset_of!($t, $f),
            elem: $elem,
            count: $count,
        }
    };
}
pub(crate) use field;

/// Layout of [`PlantState`] as compiled.
pub fn state_layout() -> StructLayout {
    StructLayout {
        type_name: STATE_TYPE_NAME,
        size: core::mem::size_of::<PlantState>(),
        align: core::mem::align_of::<PlantState>(),
        fields: vec![
            field!(PlantState, seq, "u64", 1),
            field!(PlantState, layout_version, "u64", 1),
            field!(PlantState, n_joints, "u64", 1),
            field!(PlantState, joint_names_hash, "u64", 1),
            field!(PlantState, gripper_state, "u64", N_ARMS),
            field!(PlantState, sim_time, "f64", 1),
            field!(PlantState, q, "f64", MAX_JOINTS),
            field!(PlantState, qdot, "f64", MAX_JOINTS),
            field!(PlantState, tau_measured, "f64", MAX_JOINTS),
            field!(PlantState, wrench_left, "f64", 6),
            field!(PlantState, wrench_right, "f64", 6),
        ],
    }
}

/// Layout of [`PlantCommand`] as compiled.
pub fn command_layout() -> StructLayout {
    StructLayout {
        type_name: COMMAND_TYPE_NAME,
        size: core::mem::size_of::<PlantCommand>(),
        align: core::mem::align_of::<PlantCommand>(),
        fields: vec![
            field!(PlantCommand, seq, "u64", 1),
            field!(PlantCommand, layout_version, "u64", 1),
            field!(PlantCommand, n_joints, "u64", 1),
            field!(PlantCommand, mode, "u64", 1),
            field!(PlantCommand, gripper_cmd, "u64", N_ARMS),
            field!(PlantCommand, tau, "f64", MAX_JOINTS),
        ],
    }
}

impl StructLayout {
    /// JSON object `{"type_name":..,"size":..,"align":..,"fields":[{"name","offset","elem","count"}]}`.
    pub fn to_json(&self) -> serde_json::Value {
        let fields: Vec<serde_json::Value> = self
            .fields
            .iter()
            .map(|f| {
                serde_json::json!({
                    "name": f.name, "offset": f.offset, "elem": f.elem, "count": f.count,
                })
            })
            .collect();
        serde_json::json!({
            "type_name": self.type_name,
            "size": self.size,
            "align": self.align,
            "fields": fields,
        })
    }
}

/// `{"layout_version":2,"max_joints":32,"joint_names":[LWR names],"services":{..},"constants":{..},"state":{..},"command":{..}}`,
/// printed by `pbd-ctrl wire-layout`.
pub fn layout_json() -> String {
    serde_json::json!({
        "layout_version": LAYOUT_VERSION,
        "max_joints": MAX_JOINTS,
        "joint_names": LWR_JOINT_NAMES,
        "services": {
            "state": STATE_SERVICE,
            "command": COMMAND_SERVICE,
            "state_event": STATE_EVENT,
            "command_event": COMMAND_EVENT,
        },
        "constants": {
            "GRIPPER_OPEN": GRIPPER_OPEN,
            "GRIPPER_CLOSED": GRIPPER_CLOSED,
            "MODE_ZERO_TORQUE": mode::ZERO_TORQUE,
            "MODE_HOLD": mode::HOLD,
            "MODE_TEACH": mode::TEACH,
            "MODE_PLAY": mode::PLAY,
            "MODE_ECHO": mode::ECHO,
        },
        "state": state_layout().to_json(),
        "command": command_layout().to_json(),
    })
    .to_string()
}

/// FNV-1a (64 bit) over each name's UTF-8 bytes followed by a 0 byte, in wire order: the
/// fingerprint of a joint list that states carry (`pbd_sim.wire.joint_names_hash`).
pub fn joint_names_hash<S: AsRef<str>>(names: &[S]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for name in names {
        for b in name.as_ref().bytes().chain(std::iter::once(0)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// Joint names in wire order of the embedded robot `bimanual_lwr4` (the order its URDF lists
/// them; compared with the plant's by a test through `pbd-ctrl wire-layout`).
pub const LWR_JOINT_NAMES: [&str; 15] = [
    "torso_joint",
    "left_joint_1",
    "left_joint_2",
    "left_joint_3",
    "left_joint_4",
    "left_joint_5",
    "left_joint_6",
    "left_joint_7",
    "right_joint_1",
    "right_joint_2",
    "right_joint_3",
    "right_joint_4",
    "right_joint_5",
    "right_joint_6",
    "right_joint_7",
];

/// Test helper: no padding anywhere (each field starts where the previous one ended,
/// 8-byte elements), 8-byte aligned.
#[cfg(test)]
pub(crate) fn check_dense(l: &StructLayout) {
    let mut end = 0;
    for f in &l.fields {
        assert_eq!(f.offset, end, "{}: padding before {}", l.type_name, f.name);
        end = f.offset + 8 * f.count;
    }
    assert_eq!(end, l.size, "{}: trailing padding", l.type_name);
    assert_eq!(l.align, 8);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_dense_and_8_aligned() {
        check_dense(&state_layout());
        check_dense(&command_layout());
    }

    #[test]
    fn sizes_are_the_documented_ones() {
        assert_eq!(
            core::mem::size_of::<PlantState>(),
            8 * (6 + 1 + 3 * MAX_JOINTS + 12)
        );
        assert_eq!(core::mem::size_of::<PlantCommand>(), 8 * (6 + MAX_JOINTS));
    }

    #[test]
    fn type_names_match_the_constants() {
        use iceoryx2::prelude::ZeroCopySend;
        // SAFETY: type_name only returns the static string given in #[type_name].
        unsafe {
            assert_eq!(<PlantState as ZeroCopySend>::type_name(), STATE_TYPE_NAME);
            assert_eq!(
                <PlantCommand as ZeroCopySend>::type_name(),
                COMMAND_TYPE_NAME
            );
        }
    }

    #[test]
    fn layout_json_is_well_formed() {
        let j: serde_json::Value = serde_json::from_str(&layout_json()).unwrap();
        assert_eq!(j["layout_version"], 2);
        assert_eq!(j["joint_names"][15 - 1], "right_joint_7");
        let fields = j["state"]["fields"].as_array().unwrap();
        assert!(fields.iter().any(|f| f["name"] == "wrench_right"));
    }

    #[test]
    fn joint_names_hash_is_fnv_1a_over_nul_terminated_names() {
        // FNV-1a of the bytes "a\0" and "a\0b\0", computed by hand from the offset basis and
        // the prime
        let step = |h: u64, b: u8| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
        let a0 = step(step(0xcbf2_9ce4_8422_2325, b'a'), 0);
        assert_eq!(joint_names_hash(&["a"]), a0);
        assert_eq!(joint_names_hash(&["a", "b"]), step(step(a0, b'b'), 0));
        assert_ne!(joint_names_hash(&["ab"]), joint_names_hash(&["a", "b"]));
    }
}
