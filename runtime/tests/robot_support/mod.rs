//! Shared helpers of the robot model tests: the example URDFs, random states and finite
//! differences along the model's own configuration increment.
#![allow(dead_code)]

use mpc_runtime::robot::{BaseKind, RobotModel, RobotState};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub const C_RUNNER_JOINTS: [&str; 6] = [
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_hip",
    "right_knee",
    "right_ankle",
];

pub fn humanoid_joints() -> Vec<String> {
    let mut names = Vec::new();
    for side in ["left", "right"] {
        for j in [
            "hip_yaw",
            "hip_roll",
            "hip_pitch",
            "knee",
            "ankle_pitch",
            "ankle_roll",
        ] {
            names.push(format!("{side}_{j}"));
        }
    }
    names
}

pub fn urdf_path(file: &str) -> String {
    format!("{}/../examples/robots/{file}", env!("CARGO_MANIFEST_DIR"))
}

pub fn urdf_text(file: &str) -> String {
    std::fs::read_to_string(urdf_path(file)).expect("example URDF is readable")
}

pub fn c_runner() -> RobotModel {
    RobotModel::from_urdf_file(
        urdf_path("c_runner.urdf"),
        BaseKind::Planar,
        &C_RUNNER_JOINTS,
    )
    .expect("c_runner.urdf builds")
}

pub fn humanoid() -> RobotModel {
    RobotModel::from_urdf_file(
        urdf_path("humanoid_3d.urdf"),
        BaseKind::Floating,
        &humanoid_joints(),
    )
    .expect("humanoid_3d.urdf builds")
}

/// A general tree exercising what the example robots do not: prismatic and continuous joints,
/// non-unit and skew axes, rotated joint and inertial origins, products of inertia, fixed
/// joints in the middle of a chain, two branches and a joint list out of tree order.
pub const GENERIC_TREE: &str = r#"<?xml version="1.0"?>
<robot name="generic_tree">
  <link name="root">
    <inertial><origin xyz="0.02 -0.01 0.05" rpy="0.1 0.2 0.3"/><mass value="3"/>
      <inertia ixx="0.05" ixy="0.004" ixz="-0.003" iyy="0.06" iyz="0.002" izz="0.07"/></inertial>
  </link>
  <joint name="slide" type="prismatic"><parent link="root"/><child link="carriage"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="1 0.5 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
  <link name="carriage">
    <inertial><origin xyz="0 0.05 0" rpy="0 0 0.4"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial>
  </link>
  <joint name="spin" type="continuous"><parent link="carriage"/><child link="rotor"/>
    <origin xyz="0 0 0.1" rpy="0 0.5 0"/><axis xyz="0 0 2"/></joint>
  <link name="rotor">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="bracket" type="fixed"><parent link="rotor"/><child link="mount"/>
    <origin xyz="0.2 0 0" rpy="-0.4 0.3 1.0"/></joint>
  <link name="mount">
    <inertial><origin xyz="0 0 0.03" rpy="0.2 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0.0002" iyy="0.001" iyz="0" izz="0.0008"/></inertial>
  </link>
  <joint name="elbow" type="revolute"><parent link="mount"/><child link="forearm"/>
    <origin xyz="0 0.05 0.1" rpy="0 0 0"/><axis xyz="1 1 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <link name="forearm">
    <inertial><origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed"><parent link="forearm"/><child link="tool"/>
    <origin xyz="0 0 -0.3" rpy="0.7 0 -0.2"/></joint>
  <link name="tool"/>
  <joint name="hip" type="revolute"><parent link="root"/><child link="leg"/>
    <origin xyz="0 -0.1 -0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <link name="leg">
    <inertial><origin xyz="0 0 -0.2" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="hip2" type="revolute"><parent link="leg"/><child link="leg2"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <link name="leg2">
    <inertial><origin xyz="0.01 0 -0.2" rpy="0 0.1 0"/><mass value="1"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial>
  </link>
</robot>
"#;

pub const GENERIC_JOINTS: [&str; 5] = ["elbow", "hip", "slide", "hip2", "spin"];

/// One robot under test: its URDF text, the model, the root link and frames to probe.
pub struct Case {
    pub label: &'static str,
    pub urdf: String,
    pub model: RobotModel,
    pub root: &'static str,
    pub frames: Vec<&'static str>,
}

/// Both example robots (the humanoid also on a fixed base) and the general tree on a fixed
/// and a floating base.
pub fn cases() -> Vec<Case> {
    let biped_frames = vec!["left_sole", "right_sole", "left_thigh", "pelvis"];
    let generic_frames = vec!["tool", "mount", "carriage", "leg2", "root"];
    let humanoid_fixed = RobotModel::from_urdf_file(
        urdf_path("humanoid_3d.urdf"),
        BaseKind::Fixed,
        &humanoid_joints(),
    )
    .expect("fixed humanoid builds");
    let generic = |base| {
        RobotModel::from_urdf_str(GENERIC_TREE, base, &GENERIC_JOINTS).expect("generic tree")
    };
    vec![
        Case {
            label: "c_runner planar",
            urdf: urdf_text("c_runner.urdf"),
            model: c_runner(),
            root: "pelvis",
            frames: biped_frames.clone(),
        },
        Case {
            label: "humanoid floating",
            urdf: urdf_text("humanoid_3d.urdf"),
            model: humanoid(),
            root: "pelvis",
            frames: biped_frames.clone(),
        },
        Case {
            label: "humanoid fixed",
            urdf: urdf_text("humanoid_3d.urdf"),
            model: humanoid_fixed,
            root: "pelvis",
            frames: biped_frames,
        },
        Case {
            label: "generic tree fixed",
            urdf: GENERIC_TREE.to_string(),
            model: generic(BaseKind::Fixed),
            root: "root",
            frames: generic_frames.clone(),
        },
        Case {
            label: "generic tree floating",
            urdf: GENERIC_TREE.to_string(),
            model: generic(BaseKind::Floating),
            root: "root",
            frames: generic_frames,
        },
    ]
}

/// The models of [`cases`] with their labels.
pub fn all_models() -> Vec<(&'static str, RobotModel)> {
    cases().into_iter().map(|c| (c.label, c.model)).collect()
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random configuration: joints and base coordinates in [-1, 1], a random unit quaternion.
pub fn random_y(model: &RobotModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut y: Vec<f64> = (0..model.n_config())
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    if model.base_kind() == BaseKind::Floating {
        let n = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]).sqrt();
        for k in 3..7 {
            y[k] /= n;
        }
    }
    y
}

pub fn random_nu(model: &RobotModel, rng: &mut ChaCha8Rng, scale: f64) -> Vec<f64> {
    (0..model.n_dof())
        .map(|_| scale * rng.random_range(-1.0..1.0))
        .collect()
}

/// y (+) eps e_k, the configuration moved by eps along velocity coordinate k.
pub fn perturbed(model: &RobotModel, y: &[f64], k: usize, eps: f64) -> Vec<f64> {
    let mut e = vec![0.0; model.n_dof()];
    e[k] = 1.0;
    let mut out = vec![0.0; model.n_config()];
    model.integrate(y, &e, eps, &mut out).expect("integrate");
    out
}

pub fn state_at(model: &RobotModel, y: &[f64], nu: &[f64]) -> RobotState {
    let mut s = RobotState::new(model);
    s.update(y, nu).expect("valid state");
    s
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
