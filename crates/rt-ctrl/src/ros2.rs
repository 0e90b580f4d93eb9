//! The standard ROS 2 messages of the log's `ros2` profile (`docs/architecture.md`, "The
//! log"), so that Foxglove and ROS 2 tools show the robot in 3D: `sensor_msgs/msg/JointState`
//! with joint names, `tf2_msgs/msg/TFMessage` for every link and both parts,
//! `visualization_msgs/msg/MarkerArray` drawing the parts, `geometry_msgs/msg/WrenchStamped`
//! per wrist and the URDF as `std_msgs/msg/String`. Each message is encoded as little-endian
//! CDR (XCDR1, what ROS 2's default middleware writes) with its `ros2msg` schema text, the
//! dependent definitions appended as rosbag2 does.

use nalgebra::Vector3;
use pbd_dualarm::{algorithms, Data, Model, Pose};
use pbd_quat::Quat;

/// The separator between a schema's main definition and each dependency.
const SEPARATOR: &str =
    "================================================================================\n";

const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";

fn schema(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.to_string();
    for (name, def) in deps {
        s.push_str(SEPARATOR);
        s.push_str(&format!("MSG: {name}\n{def}"));
    }
    s
}

/// `(schema name, schema text)` of `sensor_msgs/msg/JointState`.
pub fn joint_state_schema() -> (&'static str, String) {
    let main = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n";
    let deps = [
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ];
    ("sensor_msgs/msg/JointState", schema(main, &deps))
}

/// `(schema name, schema text)` of `tf2_msgs/msg/TFMessage`.
pub fn tf_schema() -> (&'static str, String) {
    let deps = [
        (
            "geometry_msgs/TransformStamped",
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
        ),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        (
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
        ),
        ("geometry_msgs/Vector3", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
    ];
    (
        "tf2_msgs/msg/TFMessage",
        schema("geometry_msgs/TransformStamped[] transforms\n", &deps),
    )
}

/// `(schema name, schema text)` of `geometry_msgs/msg/WrenchStamped`.
pub fn wrench_schema() -> (&'static str, String) {
    let deps = [
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        (
            "geometry_msgs/Wrench",
            "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
        ),
        ("geometry_msgs/Vector3", VECTOR3),
    ];
    (
        "geometry_msgs/msg/WrenchStamped",
        schema(
            "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
            &deps,
        ),
    )
}

/// `(schema name, schema text)` of `visualization_msgs/msg/MarkerArray` (the ROS 2 Humble
/// definition of `Marker`).
pub fn marker_array_schema() -> (&'static str, String) {
    let marker = "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
std_msgs/ColorRGBA[] colors\nstring text\nstring mesh_resource\nbool mesh_use_embedded_materials\n";
    let deps = [
        ("visualization_msgs/Marker", marker),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        (
            "geometry_msgs/Pose",
            "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        ),
        ("geometry_msgs/Point", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
        ("geometry_msgs/Vector3", VECTOR3),
        (
            "std_msgs/ColorRGBA",
            "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
        ),
        ("builtin_interfaces/Duration", TIME),
    ];
    (
        "visualization_msgs/msg/MarkerArray",
        schema("visualization_msgs/Marker[] markers\n", &deps),
    )
}

/// `(schema name, schema text)` of `std_msgs/msg/String`.
pub fn string_schema() -> (&'static str, String) {
    ("std_msgs/msg/String", "string data\n".into())
}

/// The CDR encapsulation header: plain CDR, little-endian.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Simulation time `t` [s] as the nanoseconds of MCAP log times and ROS stamps (negative: 0).
pub fn sim_nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// A little-endian CDR message being written: the 4-byte encapsulation header, then fields
/// aligned to their size counted from the end of the header.
pub struct Cdr<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> Cdr<'a> {
    /// Clears `buf` and writes the encapsulation header (CDR, little-endian).
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&CDR_LE);
        Cdr { buf }
    }
    /// The bytes of a dense record of 8-byte fields, written as they are (its fields are
    /// aligned: it starts right after the header).
    pub fn dense(&mut self, bytes: &[u8]) {
        debug_assert_eq!(self.buf.len(), CDR_LE.len(), "a dense record comes first");
        self.buf.extend_from_slice(bytes);
    }
    pub fn u64(&mut self, v: u64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A string: its length with the terminating NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        for &x in v {
            self.f64(x);
        }
    }
    pub fn strings<S: AsRef<str>>(&mut self, v: &[S]) {
        self.u32(v.len() as u32);
        for s in v {
            self.string(s.as_ref());
        }
    }
    /// `std_msgs/Header` at simulation time `t` [s].
    pub fn header(&mut self, t: f64, frame_id: &str) {
        let ns = sim_nanos(t);
        self.i32((ns / 1_000_000_000) as i32);
        self.u32((ns % 1_000_000_000) as u32);
        self.string(frame_id);
    }
    fn vector3(&mut self, v: &[f64]) {
        for &x in &v[..3] {
            self.f64(x);
        }
    }
    /// One `geometry_msgs/TransformStamped`: `child` in `parent` at `pose`.
    pub fn transform(&mut self, t: f64, parent: &str, child: &str, pose: &Pose) {
        self.header(t, parent);
        self.string(child);
        self.vector3(pose.p.as_slice());
        let [w, x, y, z] = pose.q.to_array();
        for v in [x, y, z, w] {
            self.f64(v);
        }
    }
    /// The body of a `geometry_msgs/WrenchStamped`: `[fx, fy, fz, tx, ty, tz]` in `frame`.
    pub fn wrench(&mut self, t: f64, frame: &str, w: &[f64; 6]) {
        self.header(t, frame);
        self.vector3(&w[..3]);
        self.vector3(&w[3..]);
    }
}

/// A part drawn in the hand that holds it: its frame relative to the tool frame while the hand
/// is closed, left where it was when the hand opened; a cylinder along its frame's z axis
/// from `-length` to 0.
pub struct HeldPart {
    pub name: &'static str,
    pub tool_frame: usize,
    /// The part's frame in the tool frame.
    pub hold: Pose,
    /// Outer radius and length [m].
    pub radius: f64,
    pub length: f64,
    /// Colour (red, green, blue, alpha in 0..1).
    pub rgba: [f32; 4],
    /// The part's world pose when its hand last opened.
    released_at: Option<Pose>,
}

/// The held parts of the project's scene: tube A (39 mm outer diameter) in the left hand, tube
/// B (32 mm) in the right, both 200 mm long, each with its axis along the tool's x axis and the
/// tool 60 mm from its far end (the plant's nominal scene and grasp, `pbd_sim.scene` and
/// `pbd_sim.plant.default_hold`; the controller never sees where the parts really are, so this
/// is where it believes them).
pub fn scene_parts(model: &Model) -> Vec<HeldPart> {
    let hold = Pose {
        p: Vector3::new(0.14, 0.0, 0.0),
        q: Quat::from_axis_angle(&Vector3::y(), std::f64::consts::FRAC_PI_2)
            .expect("the y axis is a unit axis"),
    };
    [
        ("tube_a", model.arms[0].tcp, 0.0195, [0.85, 0.45, 0.15, 1.0]),
        ("tube_b", model.arms[1].tcp, 0.016, [0.2, 0.45, 0.85, 1.0]),
    ]
    .into_iter()
    .map(|(name, tool_frame, radius, rgba)| HeldPart {
        name,
        tool_frame,
        hold,
        radius,
        length: 0.2,
        rgba,
        released_at: None,
    })
    .collect()
}

/// Encodes the `MarkerArray` that draws `parts` as cylinders locked to their frames.
pub fn encode_parts(buf: &mut Vec<u8>, t: f64, parts: &[HeldPart]) {
    let mut cdr = Cdr::new(buf);
    cdr.u32(parts.len() as u32);
    for (id, part) in parts.iter().enumerate() {
        cdr.header(t, part.name);
        cdr.string("parts");
        cdr.i32(id as i32);
        cdr.i32(3); // CYLINDER
        cdr.i32(0); // ADD
        for v in [0.0, 0.0, -0.5 * part.length, 0.0, 0.0, 0.0, 1.0] {
            cdr.f64(v); // centre in the part's frame, no rotation (x, y, z, w)
        }
        let d = 2.0 * part.radius;
        for v in [d, d, part.length] {
            cdr.f64(v);
        }
        for c in part.rgba {
            cdr.f32(c);
        }
        cdr.i32(0); // lifetime 0: until replaced
        cdr.u32(0);
        cdr.bool(true); // frame_locked: moves with its frame
        cdr.u32(0); // points
        cdr.u32(0); // colors
        cdr.string("");
        cdr.string("");
        cdr.bool(false);
    }
}

/// `a * b`: the pose `b` given in the frame at `a`.
fn compose(a: &Pose, b: &Pose) -> Pose {
    Pose::new(a.p + a.q.rotate(&b.p), a.q * b.q)
}

/// `a^-1 * b`: the pose `b` in the frame at `a`.
fn relative(a: &Pose, b: &Pose) -> Pose {
    let inv = a.q.conj();
    Pose::new(inv.rotate(&(b.p - a.p)), inv * b.q)
}

/// Writes the `/tf` message of one state: every link in its parent link, the parts in the
/// root link.
pub struct TfWriter {
    model: Model,
    data: Data,
    q: Vec<f64>,
    /// Model dof of each wire joint.
    dof_of_wire: Vec<usize>,
    names: Vec<String>,
    /// The link fixed to the world (the tree's root).
    root: usize,
    parts: Vec<HeldPart>,
}

impl TfWriter {
    /// For `model` with the wire's joints `wire_joints` (each must be in the model), placing
    /// the assembly scene's tubes in the hands when `parts`.
    pub fn new<S: AsRef<str>>(
        model: Model,
        wire_joints: &[S],
        parts: bool,
    ) -> Result<TfWriter, String> {
        let dof_of_wire = wire_joints
            .iter()
            .map(|n| {
                let n = n.as_ref();
                model
                    .joint_index(n)
                    .ok_or_else(|| format!("joint `{n}` is not in the robot description"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let parts = if parts {
            scene_parts(&model)
        } else {
            Vec::new()
        };
        let root = model
            .links
            .iter()
            .position(|l| l.parent.is_none())
            .unwrap_or(0);
        Ok(TfWriter {
            root,
            data: Data::new(&model),
            q: vec![0.0; model.nv()],
            names: model.frame_names(),
            dof_of_wire,
            parts,
            model,
        })
    }

    /// The parts it places.
    pub fn parts(&self) -> &[HeldPart] {
        &self.parts
    }

    /// Encodes the `TFMessage` of wire joint positions `q` at time `t`; `closed[i]` says
    /// whether hand `i` holds its part. False (nothing encoded) for a non-finite `q`.
    pub fn encode(&mut self, buf: &mut Vec<u8>, t: f64, q: &[f64], closed: [bool; 2]) -> bool {
        for (w, &dof) in self.dof_of_wire.iter().enumerate() {
            self.q[dof] = q[w];
        }
        if algorithms::forward_kinematics(&self.model, &mut self.data, &self.q).is_err() {
            return false; // a non-finite state: no transforms (the state channel has it)
        }
        let links = &self.model.links;
        let mut cdr = Cdr::new(buf);
        let n_links = links.iter().filter(|l| l.parent.is_some()).count();
        cdr.u32((n_links + self.parts.len()) as u32);
        for (k, link) in links.iter().enumerate() {
            let Some(parent) = link.parent else { continue };
            let pose = relative(
                &algorithms::frame_pose(&self.data, parent),
                &algorithms::frame_pose(&self.data, k),
            );
            cdr.transform(t, &self.names[parent], &self.names[k], &pose);
        }
        for (i, part) in self.parts.iter_mut().enumerate() {
            let in_hand = compose(
                &algorithms::frame_pose(&self.data, part.tool_frame),
                &part.hold,
            );
            let pose = if closed[i] {
                part.released_at = None;
                in_hand
            } else {
                *part.released_at.get_or_insert(in_hand)
            };
            cdr.transform(t, &self.names[self.root], part.name, &pose);
        }
        true
    }
}
