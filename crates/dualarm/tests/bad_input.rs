//! Malformed descriptions and arguments get typed errors naming the element.
#![allow(clippy::needless_range_loop)]

mod common;
use pbd_dualarm::*;

fn base() -> String {
    std::fs::read_to_string(common::repo().join("tests/golden/two_arm6.urdf")).unwrap()
}

fn load(text: &str) -> Result<Model, DualArmError> {
    Model::from_urdf_str(text, "arm_a_tcp", "arm_b_tcp")
}

fn replace_once(s: &str, from: &str, to: &str) -> String {
    assert!(s.contains(from), "test fixture: {from}");
    s.replacen(from, to, 1)
}

#[test]
fn good_description_loads() {
    let m = load(&base()).unwrap();
    assert_eq!(m.nv(), 12);
    assert_eq!(m.arms[0].dofs.len(), 6);
    assert!(m.shared_dofs.is_empty());
    let lwr = common::lwr();
    assert_eq!(lwr.nv(), 15);
    assert_eq!(
        lwr.shared_dofs,
        vec![lwr.joint_index("torso_joint").unwrap()]
    );
    assert_eq!(lwr.arms[0].dofs.len(), 8);
    assert!((lwr.joints[lwr.joint_index("left_joint_1").unwrap()].effort - 176.0).abs() < 1e-12);
}

#[test]
fn missing_link() {
    let t = replace_once(
        &base(),
        r#"<child link="a_link4"/>"#,
        r#"<child link="a_link_missing"/>"#,
    );
    let e = load(&t).unwrap_err();
    assert_eq!(
        e,
        DualArmError::MissingLink {
            joint: "a_j4".into(),
            link: "a_link_missing".into()
        }
    );
    assert!(e.to_string().contains("a_link_missing"));
}

#[test]
fn loops_and_multiple_parents() {
    // a second parent for a_link2
    let extra = r#"<joint name="extra" type="fixed"><parent link="b_link3"/><child link="a_link2"/></joint></robot>"#;
    let t = replace_once(&base(), "</robot>", extra);
    match load(&t).unwrap_err() {
        DualArmError::MultipleParents {
            link,
            first,
            second,
        } => {
            assert_eq!(
                (link.as_str(), first.as_str(), second.as_str()),
                ("a_link2", "a_j2", "extra")
            )
        }
        e => panic!("{e}"),
    }
    // a closed cycle: the root becomes the child of a leaf
    let cyc = r#"<joint name="cycle" type="fixed"><parent link="arm_b_tcp"/><child link="base_link"/></joint></robot>"#;
    let t = replace_once(&base(), "</robot>", cyc);
    match load(&t).unwrap_err() {
        DualArmError::Loop { link } => assert!(
            link.starts_with("b_") || link == "base_link" || link == "arm_b_tcp",
            "{link}"
        ),
        e => panic!("{e}"),
    }
    // two roots
    let t = replace_once(
        &base(),
        "</robot>",
        r#"<link name="floating_thing"/></robot>"#,
    );
    assert!(matches!(load(&t).unwrap_err(), DualArmError::Root { .. }));
}

#[test]
fn joint_types() {
    let t = replace_once(
        &base(),
        r#"name="a_j3" type="prismatic""#,
        r#"name="a_j3" type="hinge""#,
    );
    assert_eq!(
        load(&t).unwrap_err(),
        DualArmError::UnknownJointType {
            joint: "a_j3".into(),
            kind: "hinge".into()
        }
    );
    let t = replace_once(
        &base(),
        r#"name="a_j3" type="prismatic""#,
        r#"name="a_j3" type="floating""#,
    );
    assert_eq!(
        load(&t).unwrap_err(),
        DualArmError::UnsupportedJointType {
            joint: "a_j3".into(),
            kind: "floating".into()
        }
    );
}

fn link_block(text: &str, link: &str) -> (usize, usize) {
    let start = text.find(&format!(r#"<link name="{link}">"#)).unwrap();
    let end = start + text[start..].find("</link>").unwrap() + "</link>".len();
    (start, end)
}

#[test]
fn links_on_fixed_joints_are_checked_with_their_body() {
    // what public descriptions have (Baxter's massless gripper frame, TIAGo's point-mass tool
    // link, PR2's placeholder sensor mount): each hangs on a fixed joint and is lumped into
    // the moving body it is attached to, as pinocchio and MuJoCo do
    let b = base();
    let extra = r#"
  <link name="frame_only"/>
  <link name="point_mass"><inertial><mass value="0.1"/><origin xyz="0 0 0.01"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="inconsistent"><inertial><mass value="0.05"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.001"/></inertial></link>
  <link name="indefinite"><inertial><mass value="0.000001"/>
    <inertia ixx="0.00000002371" ixy="0.00000006119" ixz="0.00000001179" iyy="0.00000002833" iyz="0.00000000774" izz="0.00000003849"/></inertial></link>
  <joint name="f1" type="fixed"><parent link="a_link5"/><child link="frame_only"/></joint>
  <joint name="f2" type="fixed"><parent link="a_link5"/><child link="point_mass"/></joint>
  <joint name="f3" type="fixed"><parent link="a_link5"/><child link="inconsistent"/></joint>
  <joint name="f4" type="fixed"><parent link="a_link5"/><child link="indefinite"/></joint>
</robot>"#;
    let t = replace_once(&b, "</robot>", extra);
    let m = load(&t).unwrap();
    let plain = load(&b).unwrap();
    // the lumped body is a_link5's with the extra masses
    let body = |m: &Model| {
        m.bodies
            .iter()
            .find(|x| m.links[x.link].name == "a_link5")
            .unwrap()
            .mass
    };
    assert!((body(&m) - body(&plain) - 0.150001).abs() < 1e-12);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    // elements the dynamics does not read never stop a load, even malformed ones
    let t = replace_once(
        &b,
        "</robot>",
        r#"<material name="m"><texture/></material><transmission name="t"><x/></transmission>
  <gazebo><plugin/></gazebo></robot>"#,
    );
    let t = replace_once(
        &t,
        r#"<link name="a_link5">"#,
        r#"<link name="a_link5"><visual><geometry><mesh/></geometry></visual><collision/>"#,
    );
    assert!(load(&t).is_ok(), "{:?}", load(&t).err());
}

#[test]
fn inertial_checks() {
    let b = base();
    // moving link without <inertial>
    let (s, e) = link_block(&b, "a_link5");
    let t = format!("{}<link name=\"a_link5\"/>{}", &b[..s], &b[e..]);
    assert_eq!(
        load(&t).unwrap_err(),
        DualArmError::MissingInertial {
            link: "a_link5".into(),
            joint: "a_j5".into()
        }
    );
    let block = &b[s..e];
    let with =
        |from: &str, to: &str| format!("{}{}{}", &b[..s], replace_once(block, from, to), &b[e..]);
    // non-positive mass
    let t = with(r#"<mass value="0.8"/>"#, r#"<mass value="-0.8"/>"#);
    assert!(
        matches!(load(&t).unwrap_err(), DualArmError::NonPositiveMass { link, .. } if link == "a_link5")
    );
    // a moving body without mass (pinocchio would give a singular mass matrix here)
    let t = with(r#"<mass value="0.8"/>"#, r#"<mass value="0"/>"#);
    assert!(
        matches!(load(&t).unwrap_err(), DualArmError::MissingInertial { link, .. } if link == "a_link5")
    );
    // not positive definite
    let t = with(r#"ixx="0.004""#, r#"ixx="-0.004""#);
    assert!(
        matches!(load(&t).unwrap_err(), DualArmError::InertiaNotPositiveDefinite { link, .. } if link == "a_link5")
    );
    // rounding in the file: a negative moment within the tolerance loads
    let t = with(
        r#"ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.005" iyz="-0.0003" izz="0.003""#,
        r#"ixx="-0.000000000001" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005""#,
    );
    let m = load(&t).unwrap();
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    // triangle inequality (izz > ixx + iyy): loaded with a warning naming the link, refused
    // when strict
    let t = with(r#"izz="0.003""#, r#"izz="0.02""#);
    let m = load(&t).unwrap();
    assert!(
        matches!(&m.warnings[..], [LoadWarning::TriangleInequality { link, .. }] if link == "a_link5"),
        "{:?}",
        m.warnings
    );
    assert!(m.warnings[0].to_string().contains("a_link5"));
    let strict = LoadOptions { strict: true };
    let err = Model::from_urdf_str_with(&t, "arm_a_tcp", "arm_b_tcp", strict).unwrap_err();
    assert!(
        matches!(&err, DualArmError::InertiaTriangleInequality { link, .. } if link == "a_link5"),
        "{err}"
    );
    assert!(err.to_string().contains("a_link5"));
    // NaN
    let t = with(r#"<mass value="0.8"/>"#, r#"<mass value="nan"/>"#);
    assert!(load(&t).is_err());
    // finite but absurd: an inertia of 1e200, a centre of mass 3e299 m away (they gave NaN
    // from crba before they were bounded)
    for (from, to) in [
        (r#"ixx="0.004""#, r#"ixx="1e200""#),
        (
            r#"<origin xyz="0 0 0.05" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 0 3e299" rpy="0 0 0"/>"#,
        ),
    ] {
        let err = load(&with(from, to)).unwrap_err();
        assert!(
            matches!(&err, DualArmError::NonFiniteElement { name, field: "inertial", .. } if name == "a_link5"),
            "{to}: {err}"
        );
    }
    // a joint origin 3e299 m away
    let t = replace_once(
        &b,
        r#"<origin xyz="0.03 0 0.2" rpy="0 0 0"/>"#,
        r#"<origin xyz="3e299 0 0.2" rpy="0 0 0"/>"#,
    );
    let err = load(&t).unwrap_err();
    assert!(
        matches!(&err, DualArmError::NonFiniteElement { name, field: "origin", .. } if name == "a_j5"),
        "{err}"
    );
}

#[test]
fn a_description_without_links_is_an_error() {
    let err = load(r#"<robot name="r"/>"#).unwrap_err();
    assert_eq!(err, DualArmError::Root { found: vec![] });
    assert!(err.to_string().contains("exactly one root link"));
}

#[test]
fn tcp_frames_and_axes() {
    let b = base();
    assert_eq!(
        Model::from_urdf_str(&b, "arm_a_tcp", "no_such_tcp").unwrap_err(),
        DualArmError::FrameNotFound("no_such_tcp".into())
    );
    assert!(matches!(
        Model::from_urdf_str(&b, "arm_a_tcp", "arm_a_tcp").unwrap_err(),
        DualArmError::BadArms(_)
    ));
    assert!(matches!(
        Model::from_urdf_str(&b, "a_link3", "arm_a_tcp").unwrap_err(),
        DualArmError::BadArms(_)
    ));
    let t = replace_once(&b, r#"<axis xyz="0.6 0.8 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert!(
        matches!(load(&t).unwrap_err(), DualArmError::BadAxis { joint, .. } if joint == "a_j5")
    );
    let t = replace_once(
        &b,
        r#"lower="-2.5" upper="2.5" effort="40""#,
        r#"lower="2.5" upper="-2.5" effort="40""#,
    );
    assert!(
        matches!(load(&t).unwrap_err(), DualArmError::BadLimits { joint, .. } if joint == "a_j4")
    );
    assert!(matches!(
        load("<robot name='x'><link").unwrap_err(),
        DualArmError::Parse(_)
    ));
}

#[test]
fn wrong_lengths_and_nan_arguments() {
    let m = common::lwr();
    let mut d = Data::new(&m);
    assert_eq!(
        forward_kinematics(&m, &mut d, &[0.0; 3]).unwrap_err(),
        DualArmError::WrongLength {
            what: "q",
            expected: 15,
            got: 3
        }
    );
    let mut q = vec![0.0; 15];
    q[4] = f64::NAN;
    assert_eq!(
        crba(&m, &mut d, &q).unwrap_err(),
        DualArmError::NonFinite("q")
    );
    assert!(rnea(&m, &mut d, &[0.0; 15], &[0.0; 14], &[0.0; 15]).is_err());
    assert!(compute_frame_jacobian(&m, &mut d, &[0.0; 15], 999).is_err());
    let mut g = ControlGains::diagonal(&m, 100.0, 10.0, 1.0);
    g.lambda = -1.0;
    let z = Vector12::zeros();
    cooperative_jacobians(&m, &mut d, &[0.0; 15]).unwrap();
    let r = Reference::at_rest(d.coop.geometry.pose);
    let qz = [0.0; 15];
    let input = ControlInput {
        q: &qz,
        qd: &qz,
        reference: &r,
        f_desired: &z,
        f_measured: &z,
        qd0: &qz,
    };
    assert!(matches!(
        control_law(&m, &mut d, &g, &input).unwrap_err(),
        DualArmError::InvalidArgument { what: "lambda", .. }
    ));
    let g = ControlGains::diagonal(&m, 100.0, 10.0, 1.0);
    let short = [0.0; 14];
    let bad = ControlInput {
        qd0: &short,
        ..input
    };
    assert!(matches!(
        control_law(&m, &mut d, &g, &bad).unwrap_err(),
        DualArmError::WrongLength { what: "qdot_0", .. }
    ));
}

#[test]
fn stiffness_adaptation_rule() {
    // eq. 33-34: K = kappa - Sigma, floored; the paper's playback: kappa 1000, floor 100
    let mut k = [0.0; 4];
    adapt_stiffness(1000.0, &[0.0, 250.0, 950.0, 5000.0], 100.0, &mut k).unwrap();
    assert_eq!(k, [1000.0, 750.0, 100.0, 100.0]);
    assert!(adapt_stiffness(1000.0, &[0.0], 0.0, &mut [0.0]).is_err());
    assert!(adapt_stiffness(1000.0, &[0.0, 1.0], 10.0, &mut [0.0]).is_err());
    assert!(adapt_stiffness(-1.0, &[0.0], 10.0, &mut [0.0]).is_err());
    assert!(adapt_stiffness(1000.0, &[f64::NAN], 10.0, &mut [0.0]).is_err());
}

#[test]
fn adapted_stiffness_matrix_follows_eq_34() {
    // the paper's relative peg-in-hole: low stiffness in x and z, high along the insertion y
    let k = adapted_stiffness_matrix(
        1000.0,
        &[0.0; 3],
        &[2000.0, 250.0, 950.0],
        100.0,
        300.0,
        200.0,
    )
    .unwrap();
    let d: Vec<f64> = (0..12).map(|i| k[(i, i)]).collect();
    assert_eq!(
        d,
        vec![1000.0, 1000.0, 1000.0, 300.0, 300.0, 300.0, 100.0, 750.0, 100.0, 200.0, 200.0, 200.0]
    );
    assert_eq!(k.iter().filter(|v| **v != 0.0).count(), 12);
    assert!(adapted_stiffness_matrix(1000.0, &[0.0; 3], &[0.0; 3], 100.0, -1.0, 1.0).is_err());
}

#[test]
fn parser_errors_name_line_column_element_and_attribute() {
    // urdf-rs alone says "invalid float literal" or "Elements not properly nested", nowhere
    let t = replace_once(&base(), r#"<mass value=""#, r#"<mass value="x"#);
    let e = load(&t).unwrap_err().to_string();
    assert!(
        e.contains("line ") && e.contains("<mass> attribute `value`"),
        "{e}"
    );
    let t = replace_once(&base(), r#"xyz=""#, r#"xyz="1 2 "#);
    let e = load(&t).unwrap_err().to_string();
    assert!(
        e.contains("attribute `xyz`") && e.contains("expected 3 numbers"),
        "{e}"
    );
    let t = replace_once(&base(), "</link>", "");
    let e = load(&t).unwrap_err().to_string();
    assert!(e.contains("opened at line"), "{e}");
}
