//! The immutable robot model (pinocchio's `Model`): a tree of links built from any URDF.
//!
//! Links are stored in topological order (every parent before its children, depth first in
//! the URDF's joint order). Every moving joint (revolute, continuous or prismatic) owns one
//! degree of freedom; dof `i` moves *body* `i`, the link it drives together with every link
//! rigidly attached to it by fixed joints (their inertias are lumped at load time).

use crate::error::DualArmError;
use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};
use std::collections::HashMap;

/// Joint models supported by the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid attachment, no dof.
    Fixed,
    /// Rotation about the axis (URDF `revolute`, or `continuous` without position limits).
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// One link of the tree with the joint that connects it to its parent.
#[derive(Debug, Clone)]
pub struct Link {
    pub name: String,
    /// Parent link; `None` for the root (fixed to the world).
    pub parent: Option<usize>,
    /// Name of the joint from the parent (empty for the root).
    pub joint_name: String,
    pub kind: JointKind,
    /// Rotation of the joint frame in the parent link frame (URDF `<origin rpy>`).
    pub origin_rot: Matrix3<f64>,
    /// Position of the joint frame in the parent link frame (URDF `<origin xyz>`).
    pub origin_pos: Vector3<f64>,
    /// Unit joint axis in this link's frame (zero for fixed joints).
    pub axis: Vector3<f64>,
    /// The axis as a signed coordinate axis when it is one (fast path of FK).
    pub axis_kind: AxisKind,
    /// Whether `origin_rot` is exactly the identity (fast path of FK).
    pub origin_is_identity: bool,
    /// Links from the root to this one (inclusive), in order.
    pub support: Vec<usize>,
    /// The dof moved by this link's joint.
    pub dof: Option<usize>,
    /// The body (dof) this link is rigidly part of; `None` if fixed to the world.
    pub body: Option<usize>,
    /// Mass of the link alone (kg).
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, link-frame axes.
    pub inertia: Matrix3<f64>,
}

/// A joint axis classified for the forward-kinematics fast path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisKind {
    /// `sign * e_i` for coordinate index `i`.
    Coordinate {
        index: usize,
        sign: Sign,
    },
    General,
}

/// The sign of a coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    Plus,
    Minus,
}

fn classify_axis(a: &Vector3<f64>) -> AxisKind {
    for i in 0..3 {
        let others_zero = (0..3).filter(|&k| k != i).all(|k| a[k] == 0.0);
        if others_zero && a[i] == 1.0 {
            return AxisKind::Coordinate {
                index: i,
                sign: Sign::Plus,
            };
        }
        if others_zero && a[i] == -1.0 {
            return AxisKind::Coordinate {
                index: i,
                sign: Sign::Minus,
            };
        }
    }
    AxisKind::General
}

/// One degree of freedom with its URDF limits.
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    /// The link moved by the joint.
    pub link: usize,
    pub kind: JointKind,
    /// `false` for URDF `continuous` joints (no position limits).
    pub limited: bool,
    pub lower: f64,
    pub upper: f64,
    /// Effort limit (N m or N); `f64::INFINITY` when the URDF gives none (0).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s); `f64::INFINITY` when the URDF gives none (0).
    pub velocity: f64,
    /// Reflected rotor inertia added to `H`'s diagonal (kg m^2 or kg); 0 from the URDF,
    /// which has no such field. Set it with [`Model::with_armature`] to match a plant that
    /// models it (the MuJoCo plant adds `PlantConfig.armature` to every joint).
    pub armature: f64,
}

/// A rigid body of the dynamics: the link moved by dof `i` plus its fixed descendants.
#[derive(Debug, Clone)]
pub struct Body {
    /// Parent body; `None` when the parent is fixed to the world.
    pub parent: Option<usize>,
    /// The link whose frame the lumped inertia is expressed in.
    pub link: usize,
    pub mass: f64,
    /// First moment `m c` in the link frame.
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the *link origin*, link-frame axes.
    pub inertia_origin: Matrix3<f64>,
    /// Centre of mass in the link frame (zero for a massless body).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, link-frame axes.
    pub inertia_com: Matrix3<f64>,
}

/// One arm, identified by its TCP frame.
#[derive(Debug, Clone)]
pub struct Arm {
    /// Link index of the TCP frame.
    pub tcp: usize,
    /// Dofs on the chain from the root to the TCP (ascending), including shared ones.
    pub dofs: Vec<usize>,
}

/// The immutable model. Build it with [`Model::from_urdf_str`] or [`Model::from_urdf_file`].
#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    /// Links in topological order (parents first).
    pub links: Vec<Link>,
    /// Dofs in topological order; `joints[i]` moves `bodies[i]`.
    pub joints: Vec<Joint>,
    pub bodies: Vec<Body>,
    /// Arms 1 (`arms[0]`, "left") and 2 (`arms[1]`, "right") of eq. 1-5.
    pub arms: [Arm; 2],
    /// Dofs on both arms' chains (e.g. the torso).
    pub shared_dofs: Vec<usize>,
    /// Links whose poses the dynamics needs (supports of the moving links), in order.
    pub dynamics_links: Vec<usize>,
    /// Gravity in the world frame (default `(0, 0, -9.81)` like MuJoCo).
    pub gravity: Vector3<f64>,
    /// What the description got away with ([`LoadWarning`]).
    pub warnings: Vec<LoadWarning>,
    /// Dofs in the order the URDF lists their joints (the order of the controller's wire).
    pub urdf_order: Vec<usize>,
}

const KNOWN_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Largest coordinate of a URDF origin [m] or angle of its `rpy` [rad] the loader accepts.
pub const URDF_ORIGIN_MAX: f64 = 1e3;
/// Largest link mass [kg] and moment of inertia [kg m^2] the loader accepts.
pub const URDF_MASS_MAX: f64 = 1e5;

/// Finite and within `bound` in every coordinate.
fn bounded3(v: &[f64; 3], bound: f64) -> bool {
    v.iter().all(|x| x.is_finite() && x.abs() <= bound)
}

fn rpy_matrix(rpy: &[f64; 3]) -> Matrix3<f64> {
    // URDF: fixed-axis roll (x), pitch (y), yaw (z): R = Rz(yaw) Ry(pitch) Rx(roll).
    *Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix()
}

/// Finds `<joint ... type="X">` with an unknown X in the raw text, so that the error names the
/// joint even though the URDF parser refused the whole file.
fn scan_unknown_joint_type(text: &str) -> Option<DualArmError> {
    let mut rest = text;
    while let Some(start) = rest.find("<joint") {
        let after = &rest[start + 6..];
        let end = after.find('>')?;
        let tag = &after[..end];
        rest = &after[end..];
        if !tag.starts_with(|c: char| c.is_whitespace()) {
            continue;
        }
        let attr = |key: &str| -> Option<String> {
            let mut s = tag;
            loop {
                let i = s.find(key)?;
                let before_ok = i == 0 || s[..i].ends_with(|c: char| c.is_whitespace());
                let t = s[i + key.len()..].trim_start();
                if before_ok && t.starts_with('=') {
                    let t = t[1..].trim_start();
                    let q = t.chars().next()?;
                    if q != '"' && q != '\'' {
                        return None;
                    }
                    let v = &t[1..];
                    let e = v.find(q)?;
                    return Some(v[..e].to_string());
                }
                s = &s[i + key.len()..];
            }
        };
        if let Some(kind) = attr("type") {
            if !KNOWN_TYPES.contains(&kind.as_str()) {
                let joint = attr("name").unwrap_or_default();
                return Some(DualArmError::UnknownJointType { joint, kind });
            }
        }
    }
    None
}

/// The URDF's tree: link indices by name, the depth-first order and each link's new index.
struct Tree<'a> {
    link_idx: HashMap<&'a str, usize>,
    order: Vec<(usize, Option<usize>)>,
    new_index: Vec<usize>,
}

/// Step 1: names, parents and children, one root, no loops; the links in depth-first order
/// from the root (children in URDF joint order) as `(URDF link, its parent joint)`, and each
/// URDF link's index in that order.
fn tree(robot: &urdf_rs::Robot) -> Result<Tree<'_>, DualArmError> {
    let mut link_idx: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_idx.insert(l.name.as_str(), i).is_some() {
            return Err(DualArmError::DuplicateName {
                element: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    // parent joint of each URDF link
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(DualArmError::DuplicateName {
                element: "joint",
                name: j.name.clone(),
            });
        }
        let p = *link_idx
            .get(j.parent.link.as_str())
            .ok_or_else(|| DualArmError::MissingLink {
                joint: j.name.clone(),
                link: j.parent.link.clone(),
            })?;
        let c = *link_idx
            .get(j.child.link.as_str())
            .ok_or_else(|| DualArmError::MissingLink {
                joint: j.name.clone(),
                link: j.child.link.clone(),
            })?;
        if p == c {
            return Err(DualArmError::Loop {
                link: j.child.link.clone(),
            });
        }
        if let Some(prev) = parent_joint[c] {
            return Err(DualArmError::MultipleParents {
                link: j.child.link.clone(),
                first: robot.joints[prev].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    if robot.links.is_empty() {
        return Err(DualArmError::Root { found: Vec::new() });
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    if roots.len() != 1 {
        if roots.is_empty() {
            // every link has a parent: walk up from any link until a link repeats
            return Err(DualArmError::Loop {
                link: robot.links[loop_link(&parent_joint, robot, &link_idx, 0)]
                    .name
                    .clone(),
            });
        }
        return Err(DualArmError::Root {
            found: roots.iter().map(|&i| robot.links[i].name.clone()).collect(),
        });
    }
    // Depth-first traversal from the root, children in URDF joint order.
    let mut order: Vec<(usize, Option<usize>)> = Vec::new(); // (urdf link, joint)
    let mut stack: Vec<(usize, Option<usize>)> = vec![(roots[0], None)];
    let mut visited = vec![false; robot.links.len()];
    while let Some((l, j)) = stack.pop() {
        visited[l] = true;
        order.push((l, j));
        for &cj in children[l].iter().rev() {
            let c = link_idx[robot.joints[cj].child.link.as_str()];
            stack.push((c, Some(cj)));
        }
    }
    if let Some(i) = visited.iter().position(|v| !v) {
        // links not reachable from the root but all with parents: a detached loop
        return Err(DualArmError::Loop {
            link: robot.links[loop_link(&parent_joint, robot, &link_idx, i)]
                .name
                .clone(),
        });
    }
    let mut new_index = vec![usize::MAX; robot.links.len()];
    for (k, (l, _)) in order.iter().enumerate() {
        new_index[*l] = k;
    }

    Ok(Tree {
        link_idx,
        order,
        new_index,
    })
}

/// Step 2: the links (inertia in the link frame, joint origin and axis) and the moving joints
/// (kind, limits), checked for plausible values, in tree order.
fn links_and_joints(
    robot: &urdf_rs::Robot,
    tree: &Tree<'_>,
) -> Result<(Vec<Link>, Vec<Joint>), DualArmError> {
    let Tree {
        link_idx,
        order,
        new_index,
    } = tree;
    let mut links: Vec<Link> = Vec::with_capacity(order.len());
    let mut joints: Vec<Joint> = Vec::new();
    for (l, j) in order.iter() {
        let ul = &robot.links[*l];
        let Inertial { mass, inertia, com } = inertial(ul)?;
        let (kind, parent, joint_name, origin_rot, origin_pos, axis, dof) = match j {
            None => (
                JointKind::Fixed,
                None,
                String::new(),
                Matrix3::identity(),
                Vector3::zeros(),
                Vector3::zeros(),
                None,
            ),
            Some(ji) => {
                let uj = &robot.joints[*ji];
                let kind = match uj.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        JointKind::Revolute
                    }
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    urdf_rs::JointType::Fixed => JointKind::Fixed,
                    ref other => {
                        return Err(DualArmError::UnsupportedJointType {
                            joint: uj.name.clone(),
                            kind: format!("{other:?}").to_lowercase(),
                        })
                    }
                };
                if !bounded3(&uj.origin.xyz, URDF_ORIGIN_MAX)
                    || !bounded3(&uj.origin.rpy, URDF_ORIGIN_MAX)
                {
                    return Err(DualArmError::NonFiniteElement {
                        element: "joint",
                        name: uj.name.clone(),
                        field: "origin",
                    });
                }
                let mut axis = Vector3::zeros();
                let mut dof = None;
                if kind != JointKind::Fixed {
                    let a = Vector3::from(*uj.axis.xyz);
                    let n = a.norm();
                    if !n.is_finite() || n < 1e-12 {
                        return Err(DualArmError::BadAxis {
                            joint: uj.name.clone(),
                            axis: *uj.axis.xyz,
                        });
                    }
                    axis = a / n;
                    let (limited, lower, upper, effort, velocity) = limits(uj)?;
                    dof = Some(joints.len());
                    joints.push(Joint {
                        name: uj.name.clone(),
                        link: links.len(),
                        kind,
                        limited,
                        lower,
                        upper,
                        effort,
                        velocity,
                        armature: 0.0,
                    });
                }
                (
                    kind,
                    Some(new_index[link_idx[uj.parent.link.as_str()]]),
                    uj.name.clone(),
                    rpy_matrix(&uj.origin.rpy),
                    Vector3::from(*uj.origin.xyz),
                    axis,
                    dof,
                )
            }
        };
        // a negative mass never; massless links and point masses are lumped into their
        // moving body, whose mass and inertia `check_bodies` checks (as pinocchio and MuJoCo)
        if mass < 0.0 {
            return Err(DualArmError::NonPositiveMass {
                link: ul.name.clone(),
                mass,
            });
        }
        links.push(Link {
            name: ul.name.clone(),
            parent,
            joint_name,
            kind,
            origin_is_identity: origin_rot == Matrix3::identity(),
            origin_rot,
            origin_pos,
            axis_kind: classify_axis(&axis),
            axis,
            support: match parent {
                Some(p) => {
                    let mut v = links[p].support.clone();
                    v.push(links.len());
                    v
                }
                None => vec![links.len()],
            },
            dof,
            body: None,
            mass,
            com,
            inertia,
        });
    }
    Ok((links, joints))
}

/// A link's inertial element: mass, inertia about the com rotated into the link frame, and the
/// com in the link frame.
struct Inertial {
    mass: f64,
    inertia: Matrix3<f64>,
    com: Vector3<f64>,
}

/// Reads and bounds-checks a link's `<inertial>` ([`URDF_MASS_MAX`], [`URDF_ORIGIN_MAX`]).
fn inertial(ul: &urdf_rs::Link) -> Result<Inertial, DualArmError> {
    let inert = &ul.inertial;
    let mass = inert.mass.value;
    let ii = &inert.inertia;
    let i_in = Matrix3::new(
        ii.ixx, ii.ixy, ii.ixz, ii.ixy, ii.iyy, ii.iyz, ii.ixz, ii.iyz, ii.izz,
    );
    let in_mass_range = |x: f64| x.is_finite() && x.abs() <= URDF_MASS_MAX;
    let plausible = in_mass_range(mass)
        && i_in.iter().all(|x| in_mass_range(*x))
        && bounded3(&inert.origin.xyz, URDF_ORIGIN_MAX)
        && bounded3(&inert.origin.rpy, URDF_ORIGIN_MAX);
    if !plausible {
        return Err(DualArmError::NonFiniteElement {
            element: "link",
            name: ul.name.clone(),
            field: "inertial",
        });
    }
    let r_in = rpy_matrix(&inert.origin.rpy);
    Ok(Inertial {
        mass,
        inertia: r_in * i_in * r_in.transpose(),
        com: Vector3::from(*inert.origin.xyz),
    })
}

/// A moving joint's `<limit>`: `(limited, lower, upper, effort, velocity)`, unlimited ones as
/// infinities (URDF: 0 effort or velocity means not given).
fn limits(uj: &urdf_rs::Joint) -> Result<(bool, f64, f64, f64, f64), DualArmError> {
    let continuous = uj.joint_type == urdf_rs::JointType::Continuous;
    let lim = &uj.limit;
    if lim.lower.is_nan() || lim.upper.is_nan() {
        return Err(DualArmError::BadLimits {
            joint: uj.name.clone(),
            reason: "NaN position limit".into(),
        });
    }
    if !continuous && lim.lower > lim.upper {
        return Err(DualArmError::BadLimits {
            joint: uj.name.clone(),
            reason: format!("lower {} > upper {}", lim.lower, lim.upper),
        });
    }
    if lim.effort.is_nan() || lim.effort < 0.0 {
        return Err(DualArmError::BadLimits {
            joint: uj.name.clone(),
            reason: format!("effort {}", lim.effort),
        });
    }
    if lim.velocity.is_nan() || lim.velocity < 0.0 {
        return Err(DualArmError::BadLimits {
            joint: uj.name.clone(),
            reason: format!("velocity {}", lim.velocity),
        });
    }
    // URDF 1.0: lower = upper = 0 means "not given" only for continuous;
    // a revolute joint with both zero would be locked: treat as unlimited.
    let limited = !continuous && lim.lower < lim.upper;
    let unlimited = |v: f64| if v == 0.0 { f64::INFINITY } else { v };
    Ok((
        limited,
        if limited {
            lim.lower
        } else {
            f64::NEG_INFINITY
        },
        if limited { lim.upper } else { f64::INFINITY },
        unlimited(lim.effort),
        unlimited(lim.velocity),
    ))
}

/// Step 3: the rigid bodies of the dynamics: each dof's link plus its fixed descendants,
/// inertia lumped about the moving link's origin in its frame (sets `Link::body`).
fn lump_bodies(links: &mut [Link], joints: &[Joint]) -> Vec<Body> {
    // Bodies: each dof's link plus its fixed descendants; lumped inertia about the
    // moving link's origin in its frame.
    let mut bodies: Vec<Body> = joints
        .iter()
        .map(|j| Body {
            parent: None,
            link: j.link,
            mass: 0.0,
            first_moment: Vector3::zeros(),
            inertia_origin: Matrix3::zeros(),
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        })
        .collect();
    // relative pose of each link in its body's frame
    let mut rel: Vec<(Matrix3<f64>, Vector3<f64>)> =
        vec![(Matrix3::identity(), Vector3::zeros()); links.len()];
    for k in 0..links.len() {
        let body = if let Some(d) = links[k].dof {
            Some(d)
        } else {
            match links[k].parent {
                Some(p) => {
                    let (pr, pp) = rel[p];
                    rel[k] = (pr * links[k].origin_rot, pp + pr * links[k].origin_pos);
                    links[p].body
                }
                None => None,
            }
        };
        links[k].body = body;
        if let Some(d) = links[k].dof {
            bodies[d].parent = links[k].parent.and_then(|p| links[p].body);
        }
        if let Some(b) = body {
            let (r, t) = rel[k];
            let l = &links[k];
            let c = t + r * l.com; // link com in the body frame
            let m = l.mass;
            let i_c = r * l.inertia * r.transpose();
            let bb = &mut bodies[b];
            bb.mass += m;
            bb.first_moment += m * c;
            bb.inertia_origin += i_c + m * (Matrix3::identity() * c.dot(&c) - c * c.transpose());
        }
    }
    for b in bodies.iter_mut() {
        if b.mass > 0.0 {
            let c = b.first_moment / b.mass;
            b.com = c;
            b.inertia_com =
                b.inertia_origin - b.mass * (Matrix3::identity() * c.dot(&c) - c * c.transpose());
        }
    }
    bodies
}

/// Step 4: the two arms: the dofs from the root to each TCP frame (on separate branches) and
/// the dofs they share.
fn arms(links: &[Link], tcp1: &str, tcp2: &str) -> Result<([Arm; 2], Vec<usize>), DualArmError> {
    let find = |name: &str| -> Result<usize, DualArmError> {
        links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| DualArmError::FrameNotFound(name.to_string()))
    };
    let t1 = find(tcp1)?;
    let t2 = find(tcp2)?;
    if t1 == t2 {
        return Err(DualArmError::BadArms(format!(
            "both TCP frames are '{tcp1}'"
        )));
    }
    let chain = |f: usize| -> (Vec<usize>, Vec<usize>) {
        let mut dofs = Vec::new();
        let mut lks = Vec::new();
        let mut k = Some(f);
        while let Some(i) = k {
            lks.push(i);
            if let Some(d) = links[i].dof {
                dofs.push(d);
            }
            k = links[i].parent;
        }
        dofs.reverse();
        (dofs, lks)
    };
    let (d1, l1) = chain(t1);
    let (d2, l2) = chain(t2);
    if l1.contains(&t2) || l2.contains(&t1) {
        return Err(DualArmError::BadArms(format!(
            "TCP frames '{tcp1}' and '{tcp2}' lie on one chain"
        )));
    }
    let shared: Vec<usize> = d1.iter().copied().filter(|d| d2.contains(d)).collect();
    Ok((
        [Arm { tcp: t1, dofs: d1 }, Arm { tcp: t2, dofs: d2 }],
        shared,
    ))
}

/// A link on the cycle reached by walking up the parent joints from `start`.
fn loop_link(
    parent_joint: &[Option<usize>],
    robot: &urdf_rs::Robot,
    link_idx: &HashMap<&str, usize>,
    start: usize,
) -> usize {
    let mut seen = vec![false; parent_joint.len()];
    let mut k = start;
    while !seen[k] {
        seen[k] = true;
        match parent_joint[k] {
            Some(j) => k = link_idx[robot.joints[j].parent.link.as_str()],
            None => return start,
        }
    }
    k
}

/// Principal moments of a moving body below `-INERTIA_NEGATIVE_TOL` times its largest are an
/// error (an indefinite tensor); above it they are rounding in the file and accepted.
pub const INERTIA_NEGATIVE_TOL: f64 = 1e-6;

/// How strictly [`Model::from_urdf_str_with`] judges a description's inertias.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Refuse physically inconsistent inertias (the triangle inequality) instead of warning.
    pub strict: bool,
}

/// Something a loaded description gets away with (returned, never printed, by the loader).
#[derive(Debug, Clone, PartialEq)]
pub enum LoadWarning {
    /// A moving body's principal moments violate `I1 + I2 >= I3` (no real body has them).
    TriangleInequality { link: String, moments: [f64; 3] },
    /// A moving body has mass but no rotational inertia (a point mass on its joint).
    PointMass { link: String, mass: f64 },
}

impl std::fmt::Display for LoadWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadWarning::TriangleInequality { link, moments } => write!(
                f,
                "link '{link}' (with the links fixed to it): principal moments {moments:?} \
                 violate the triangle inequality (physically inconsistent; loaded as written)"
            ),
            LoadWarning::PointMass { link, mass } => write!(
                f,
                "link '{link}' (with the links fixed to it): mass {mass:?} kg without rotational \
                 inertia (a point mass)"
            ),
        }
    }
}

/// Step 3b: the moving bodies (each with the links fixed to it, as pinocchio and MuJoCo see
/// them) must have mass and a positive semi-definite inertia about their centre of mass
/// (within [`INERTIA_NEGATIVE_TOL`]); the triangle inequality and point masses are warnings
/// (the first an error when `strict`). Massless or inertia-free links on fixed joints are
/// lumped and never checked alone.
fn check_bodies(
    links: &[Link],
    joints: &[Joint],
    bodies: &[Body],
    options: LoadOptions,
) -> Result<Vec<LoadWarning>, DualArmError> {
    let mut warnings = Vec::new();
    for (b, joint) in bodies.iter().zip(joints) {
        let link = links[b.link].name.clone();
        if b.mass <= 0.0 {
            return Err(DualArmError::MissingInertial {
                link,
                joint: joint.name.clone(),
            });
        }
        let eig = SymmetricEigen::new(b.inertia_com);
        let mut m = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
        m.sort_by(|a, b| a.total_cmp(b));
        let scale = m[0].abs().max(m[2].abs());
        // moments at the level of rounding (e.g. 1e-20 written for 0): no rotational inertia
        let negligible = 1e-12 * b.mass * (1.0 + b.com.norm_squared());
        if scale <= negligible {
            warnings.push(LoadWarning::PointMass { link, mass: b.mass });
        } else if m[0] < -INERTIA_NEGATIVE_TOL * scale {
            return Err(DualArmError::InertiaNotPositiveDefinite { link, moments: m });
        } else if m[0] + m[1] < m[2] * (1.0 - 1e-9) {
            if options.strict {
                return Err(DualArmError::InertiaTriangleInequality { link, moments: m });
            }
            warnings.push(LoadWarning::TriangleInequality { link, moments: m });
        }
    }
    Ok(warnings)
}

impl Model {
    /// The same model with `armature` (finite, >= 0) on every joint: [`crate::crba`] adds it
    /// to the diagonal of `H` and [`crate::rnea`] adds `armature * qddot`, as MuJoCo does.
    pub fn with_armature(mut self, armature: f64) -> Result<Self, DualArmError> {
        if !(armature.is_finite() && armature >= 0.0) {
            return Err(DualArmError::InvalidArgument {
                what: "armature",
                reason: format!("must be finite and >= 0, got {armature:?}"),
            });
        }
        self.joints.iter_mut().for_each(|j| j.armature = armature);
        Ok(self)
    }

    /// Loads a URDF file; the arms are the chains ending at the frames `tcp1` and `tcp2`.
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        tcp1: &str,
        tcp2: &str,
    ) -> Result<Self, DualArmError> {
        Self::from_urdf_file_with(path, tcp1, tcp2, LoadOptions::default())
    }

    /// [`Model::from_urdf_file`] with `options` (e.g. strict inertia checks).
    pub fn from_urdf_file_with(
        path: impl AsRef<std::path::Path>,
        tcp1: &str,
        tcp2: &str,
        options: LoadOptions,
    ) -> Result<Self, DualArmError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| DualArmError::Parse(format!("cannot read {}: {e}", path.display())))?;
        Self::from_urdf_str_with(&text, tcp1, tcp2, options)
    }

    /// Loads a URDF from text; the arms are the chains ending at the frames `tcp1` and `tcp2`.
    ///
    /// ```
    /// use pbd_dualarm::{crba, Data, Model};
    /// let urdf = r#"<robot name="two_pendulums">
    ///   <link name="base"/>
    ///   <link name="a"><inertial><mass value="1"/><origin xyz="0 0 -0.5"/>
    ///     <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
    ///   <link name="b"><inertial><mass value="2"/><origin xyz="0 0 -0.5"/>
    ///     <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
    ///   <joint name="ja" type="revolute"><parent link="base"/><child link="a"/>
    ///     <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
    ///   <joint name="jb" type="revolute"><parent link="base"/><child link="b"/>
    ///     <origin xyz="0 1 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
    /// </robot>"#;
    /// let model = Model::from_urdf_str(urdf, "a", "b").unwrap();
    /// let mut data = Data::new(&model);
    /// crba(&model, &mut data, &[0.0, 0.0]).unwrap();
    /// // a point mass m at 0.5 m plus its own inertia about the axis: m 0.25 + 0.01
    /// assert!((data.mass_matrix[(0, 0)] - 0.26).abs() < 1e-12);
    /// assert!((data.mass_matrix[(1, 1)] - 0.51).abs() < 1e-12);
    /// ```
    pub fn from_urdf_str(text: &str, tcp1: &str, tcp2: &str) -> Result<Self, DualArmError> {
        Self::from_urdf_str_with(text, tcp1, tcp2, LoadOptions::default())
    }

    /// [`Model::from_urdf_str`] with `options` (e.g. strict inertia checks).
    pub fn from_urdf_str_with(
        text: &str,
        tcp1: &str,
        tcp2: &str,
        options: LoadOptions,
    ) -> Result<Self, DualArmError> {
        let robot = match urdf_rs::read_from_string(&crate::urdf_locate::dynamics_only(text)) {
            Ok(r) => r,
            Err(e) => {
                return Err(scan_unknown_joint_type(text).unwrap_or_else(|| {
                    DualArmError::Parse(match crate::urdf_locate::locate(text) {
                        Some(place) => format!("{place} ({e})"),
                        None => e.to_string(),
                    })
                }))
            }
        };
        Self::from_urdf_with(&robot, tcp1, tcp2, options)
    }

    /// Builds the model from a parsed `urdf_rs::Robot`.
    pub fn from_urdf(robot: &urdf_rs::Robot, tcp1: &str, tcp2: &str) -> Result<Self, DualArmError> {
        Self::from_urdf_with(robot, tcp1, tcp2, LoadOptions::default())
    }

    /// [`Model::from_urdf`] with `options`.
    pub fn from_urdf_with(
        robot: &urdf_rs::Robot,
        tcp1: &str,
        tcp2: &str,
        options: LoadOptions,
    ) -> Result<Self, DualArmError> {
        let tree = tree(robot)?;
        let (mut links, joints) = links_and_joints(robot, &tree)?;
        let bodies = lump_bodies(&mut links, &joints);
        let warnings = check_bodies(&links, &joints, &bodies, options)?;
        // links whose poses the dynamics needs: the supports of the moving links
        let mut needed = vec![false; links.len()];
        for b in &bodies {
            for &k in &links[b.link].support {
                needed[k] = true;
            }
        }
        let dynamics_links: Vec<usize> = (0..links.len()).filter(|&k| needed[k]).collect();
        let (arms, shared) = arms(&links, tcp1, tcp2)?;
        let urdf_order = robot
            .joints
            .iter()
            .filter_map(|j| joints.iter().position(|d| d.name == j.name))
            .collect();
        Ok(Model {
            name: robot.name.clone(),
            links,
            joints,
            bodies,
            arms,
            shared_dofs: shared,
            dynamics_links,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            warnings,
            urdf_order,
        })
    }

    /// Number of degrees of freedom (= configuration size: every joint has one coordinate).
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// Index of a frame (link) by name.
    pub fn frame_index(&self, name: &str) -> Result<usize, DualArmError> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| DualArmError::FrameNotFound(name.to_string()))
    }

    /// Index of a dof by joint name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Joint names in dof order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Joint names in the order the URDF lists them ([`Model::urdf_order`]).
    pub fn joint_names_in_urdf_order(&self) -> Vec<String> {
        self.urdf_order
            .iter()
            .map(|&i| self.joints[i].name.clone())
            .collect()
    }

    /// Frame names in link order.
    pub fn frame_names(&self) -> Vec<String> {
        self.links.iter().map(|l| l.name.clone()).collect()
    }

    /// Effort limits (saturation bounds of the control law), dof order.
    pub fn effort_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.effort).collect()
    }
}
