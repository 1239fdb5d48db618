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

/// Both example robots, plus the humanoid on a fixed base (a plain kinematic tree).
pub fn all_models() -> Vec<(&'static str, RobotModel)> {
    let fixed = RobotModel::from_urdf_file(
        urdf_path("humanoid_3d.urdf"),
        BaseKind::Fixed,
        &humanoid_joints(),
    )
    .expect("fixed humanoid builds");
    vec![
        ("c_runner planar", c_runner()),
        ("humanoid floating", humanoid()),
        ("humanoid fixed", fixed),
    ]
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
