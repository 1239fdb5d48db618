//! Bad robots and bad inputs give a clear error, never a panic.

use crate::robot_support;

use mpc_runtime::robot::planar::planar_rows;
use mpc_runtime::robot::{BaseKind, JacobianFrame, RobotError, RobotModel, RobotState};
use nalgebra::DMatrix;
use robot_support::*;

fn link(name: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"#
    )
}

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="t">{body}</robot>"#)
}

fn two_link(kind: &str, axis: &str) -> String {
    robot(&format!(
        "{}{}{}",
        link("a"),
        link("b"),
        joint("j", kind, "a", "b", axis)
    ))
}

fn build(urdf: &str, base: BaseKind, joints: &[&str]) -> Result<RobotModel, RobotError> {
    RobotModel::from_urdf_str(urdf, base, joints)
}

#[test]
fn planar_base_rejects_axes_off_the_plane() {
    let err = build(&two_link("revolute", "0 0.1 1"), BaseKind::Planar, &["j"]).unwrap_err();
    let RobotError::NonPlanarAxis { joint: name, axis } = &err else {
        panic!("wrong error {err}")
    };
    assert_eq!(name, "j");
    assert!((axis[2] - 1.0 / 1.01f64.sqrt()).abs() < 1e-12);
    assert!(err.to_string().contains("parallel to y"), "{err}");
    // A prismatic joint along y leaves the plane too; along x it is fine.
    assert!(matches!(
        build(&two_link("prismatic", "0 1 0"), BaseKind::Planar, &["j"]),
        Err(RobotError::NonPlanarAxis { .. })
    ));
    let ok = build(&two_link("prismatic", "1 0 0"), BaseKind::Planar, &["j"]).unwrap();
    assert_eq!(ok.n_dof(), 4);
    // The same tilted axis is fine on a floating base, and the spatial humanoid is not planar.
    assert!(build(&two_link("revolute", "0 0.1 1"), BaseKind::Floating, &["j"]).is_ok());
    let err = RobotModel::from_urdf_file(
        urdf_path("humanoid_3d.urdf"),
        BaseKind::Planar,
        &humanoid_joints(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, RobotError::NonPlanarAxis { joint, .. } if joint.ends_with("hip_yaw")),
        "{err}"
    );
    // An axis that is y only after a fixed rotation upstream counts as parallel.
    let fixed = r#"<joint name="f" type="fixed"><parent link="a"/><child link="m"/><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/></joint>"#;
    let rotated = robot(&format!(
        "{}{}{}{fixed}{}",
        link("a"),
        link("m"),
        link("b"),
        joint("j", "revolute", "m", "b", "0 0 1")
    ));
    let err = build(&rotated, BaseKind::Planar, &["j"]);
    assert!(err.is_ok(), "{err:?}");
}

/// Predicate on the expected error of a case.
type Expect = fn(&RobotError) -> bool;

#[test]
fn malformed_and_inconsistent_urdfs_are_errors() {
    let cases: Vec<(String, Expect)> = vec![
        ("<robot name=".into(), |e| matches!(e, RobotError::Parse(_))),
        ("not xml at all".into(), |e| {
            matches!(e, RobotError::Parse(_))
        }),
        (
            robot(&format!(
                "{}{}",
                link("a"),
                joint("j", "revolute", "a", "nope", "0 1 0")
            )),
            |e| matches!(e, RobotError::MissingLink { link, .. } if link == "nope"),
        ),
        (
            two_link("revolute", "0 0 0"),
            |e| matches!(e, RobotError::ZeroAxis(j) if j == "j"),
        ),
        (
            two_link("floating", "0 1 0"),
            |e| matches!(e, RobotError::UnsupportedJointType { kind, .. } if kind == "floating"),
        ),
        (two_link("spherical", "0 1 0"), |e| {
            matches!(e, RobotError::UnsupportedJointType { .. })
        }),
        (
            robot(&format!(
                "{}{}{}{}",
                link("a"),
                link("b"),
                joint("j", "revolute", "a", "b", "0 1 0"),
                joint("k", "revolute", "b", "a", "0 1 0")
            )),
            |e| matches!(e, RobotError::KinematicLoop(_)),
        ),
        (
            robot(&format!(
                "{}{}{}{}{}",
                link("r"),
                link("a"),
                link("b"),
                joint("j", "revolute", "a", "b", "0 1 0"),
                joint("k", "revolute", "b", "a", "0 1 0")
            )),
            |e| matches!(e, RobotError::KinematicLoop(m) if m.contains("not reachable")),
        ),
        (
            robot(&format!(
                "{}{}{}{}{}",
                link("a"),
                link("b"),
                link("c"),
                joint("j", "revolute", "a", "c", "0 1 0"),
                joint("k", "revolute", "b", "c", "0 1 0")
            )),
            |e| matches!(e, RobotError::KinematicLoop(m) if m.contains("child of both")),
        ),
        (
            robot(&format!("{}{}", link("a"), link("b"))),
            |e| matches!(e, RobotError::MultipleRoots(r) if r.len() == 2),
        ),
        (robot(&format!("{}{}", link("a"), link("a"))), |e| {
            matches!(e, RobotError::DuplicateLink(_))
        }),
        (
            two_link("revolute", "0 1 0").replace(r#"<mass value="1"/>"#, r#"<mass value="-1"/>"#),
            |e| matches!(e, RobotError::InvalidInertia { .. }),
        ),
        (
            two_link("revolute", "0 1 0").replace(r#"ixx="0.1""#, r#"ixx="-5""#),
            |e| matches!(e, RobotError::InvalidInertia { reason, .. } if reason.contains("semidefinite")),
        ),
        (two_link("revolute", "0 1 0").replace("-0.3", "NaN"), |e| {
            matches!(e, RobotError::NonFinite(_))
        }),
        (
            two_link("revolute", "0 1 0").replace(r#"value="1""#, r#"value="0""#),
            |e| matches!(e, RobotError::ZeroMass),
        ),
    ];
    for (urdf, expected) in cases {
        let err = build(&urdf, BaseKind::Floating, &["j"]).unwrap_err();
        assert!(expected(&err), "unexpected error `{err}` for {urdf}");
        assert!(!err.to_string().is_empty());
    }
    let err =
        RobotModel::from_urdf_file("/nonexistent/robot.urdf", BaseKind::Fixed, &["j"]).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/robot.urdf"), "{err}");
}

#[test]
fn joint_list_must_match_the_movable_joints() {
    let urdf = urdf_text("c_runner.urdf");
    let mut names = C_RUNNER_JOINTS.to_vec();
    names.pop();
    assert_eq!(
        build(&urdf, BaseKind::Planar, &names).unwrap_err(),
        RobotError::JointNotListed("right_ankle".into())
    );
    names.push("right_sole_joint");
    assert_eq!(
        build(&urdf, BaseKind::Planar, &names).unwrap_err(),
        RobotError::UnknownJoint("right_sole_joint".into())
    );
    names.pop();
    names.push("left_hip");
    assert_eq!(
        build(&urdf, BaseKind::Planar, &names).unwrap_err(),
        RobotError::DuplicateJointName("left_hip".into())
    );
    // The caller's order is the order of q.
    let reversed: Vec<&str> = C_RUNNER_JOINTS.iter().rev().copied().collect();
    let model = build(&urdf, BaseKind::Planar, &reversed).unwrap();
    assert_eq!(model.joint_index("right_ankle"), Some(0));
    assert_eq!(model.joint_index("left_hip"), Some(5));
    assert_eq!(model.joint_index("left_sole"), None);
    assert_eq!(model.joint_effort_limit(0), Some(200.0));
}

#[test]
fn bad_inputs_are_errors_and_leave_the_state_unchanged() {
    let model = humanoid();
    let n = model.n_dof();
    let mut s = RobotState::new(&model);
    let mut rng = rng(21);
    let y = random_y(&model, &mut rng);
    let nu = random_nu(&model, &mut rng, 1.0);
    s.update(&y, &nu).unwrap();
    let com = s.com();
    let m = s.mass_matrix().clone();

    let mut bad = y.clone();
    bad[9] = f64::NAN;
    assert_eq!(
        s.update(&bad, &nu),
        Err(RobotError::NonFiniteInput {
            what: "y",
            index: 9
        })
    );
    let mut bad_nu = nu.clone();
    bad_nu[2] = f64::INFINITY;
    assert!(matches!(
        s.update(&y, &bad_nu),
        Err(RobotError::NonFiniteInput {
            what: "nu",
            index: 2
        })
    ));
    assert!(matches!(
        s.update(&y[1..], &nu),
        Err(RobotError::DimensionMismatch { what: "y", .. })
    ));
    let mut unnormal = y.clone();
    unnormal[6] += 0.5;
    assert!(matches!(
        s.update(&unnormal, &nu),
        Err(RobotError::NonUnitQuaternion(_))
    ));
    assert_eq!(s.com(), com);
    assert_eq!(s.mass_matrix(), &m);
    assert_eq!(s.y(), y.as_slice());

    assert!(s.inverse_dynamics(&vec![f64::NAN; n]).is_err());
    assert!(s.inverse_dynamics(&[0.0]).is_err());
    let mut out = vec![0.0; n - 1];
    assert!(s.forward_dynamics(&vec![0.0; n], &mut out).is_err());
    let mut y_out = vec![0.0; model.n_config()];
    assert!(model.integrate(&y, &nu, f64::NAN, &mut y_out).is_err());

    let sole = model.frame("left_sole").unwrap();
    let mut wrong = DMatrix::zeros(6, n - 1);
    assert!(matches!(
        s.frame_jacobian(sole, JacobianFrame::World, &mut wrong),
        Err(RobotError::DimensionMismatch {
            expected: (6, _),
            ..
        })
    ));
    let mut wrong = DMatrix::zeros(2, n);
    assert!(s.com_jacobian(&mut wrong).is_err());
    assert!(planar_rows(&DMatrix::zeros(5, n), &mut DMatrix::zeros(3, n)).is_err());
    assert!(model.split_columns(&DMatrix::zeros(6, 3)).is_err());
    assert_eq!(
        model.frame("nope"),
        Err(RobotError::UnknownFrame("nope".into()))
    );
    // A frame id of a bigger model is out of range here.
    let small = build(&two_link("revolute", "0 1 0"), BaseKind::Fixed, &["j"]).unwrap();
    let s_small = RobotState::new(&small);
    assert!(matches!(
        s_small.frame_pose(sole),
        Err(RobotError::InvalidFrameId(_))
    ));
}
