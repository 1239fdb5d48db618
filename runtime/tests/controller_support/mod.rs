//! Shared setup of the controller tests: the C-Runner model and a controller configuration
//! built from a shipped spec, stance configurations, and the eq. 11 problem solved with
//! clarabel as an independent reference.
#![allow(dead_code)]

pub mod mock;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mpc_runtime::balancer::{BalanceReference, BalancerGains, FootGains};
use mpc_runtime::controller::{
    ContactConfig, ControllerConfig, FootReference, JointConfig, Measurement,
};
use mpc_runtime::distribution::ContactLimits;
use mpc_runtime::joint_control::JointParams;
use mpc_runtime::mpc::ContactMode;
use mpc_runtime::robot::{BaseKind, RobotModel};

pub const NJ: usize = 6;
pub const JOINTS: [&str; NJ] = [
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_hip",
    "right_knee",
    "right_ankle",
];

pub fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

pub fn model() -> RobotModel {
    RobotModel::from_urdf_file(
        root("examples/robots/c_runner.urdf"),
        BaseKind::Planar,
        &JOINTS,
    )
    .unwrap()
}

/// The controller configuration of a spec file (`c_runner_sea` or `c_runner_vea`): joints,
/// contacts and task weights from the spec; balancer and foot gains chosen here.
pub fn config(spec: &str) -> ControllerConfig {
    let spec = mpc_spec::Spec::load(root(&format!("specs/{spec}.json"))).unwrap();
    let joints = spec
        .joints
        .iter()
        .map(|j| JointConfig {
            name: j.name.clone(),
            params: match j.actuator {
                mpc_spec::Actuator::SeriesElastic => {
                    JointParams::series_elastic(j.motor_inertia, j.stiffness)
                }
                mpc_spec::Actuator::ViscoElastic => {
                    JointParams::visco_elastic(j.motor_inertia, j.stiffness, j.damping)
                }
            }
            .with_torque_limit(j.motor_torque_max),
            spring_torque_max: j.spring_torque_max,
        })
        .collect();
    let frame = |name: &str| {
        if name.starts_with("left") {
            "left_sole"
        } else {
            "right_sole"
        }
    };
    let contacts = spec
        .contacts
        .iter()
        .map(|c| ContactConfig {
            name: c.name.clone(),
            frame: frame(&c.name).to_string(),
            joints: c.joints.clone(),
            limits: ContactLimits {
                friction: c.friction,
                normal_force_min: c.normal_force_min,
                normal_force_max: c.normal_force_max,
                heel: c.cop.heel,
                toe: c.cop.toe,
                side: c.cop.side.unwrap_or(0.0),
            },
            foot: FootGains {
                K: [800.0, 800.0, 40.0],
                D: [40.0, 40.0, 2.0],
            },
        })
        .collect();
    let w = &spec.cost.task;
    ControllerConfig {
        reference_bandwidth: None,
        dt: 1e-3,
        joints,
        contacts,
        balancer: BalancerGains {
            K_com: [1500.0, 2000.0, 300.0],
            D_com: [150.0, 200.0, 30.0],
        },
        com_weight: [w.com[0], w.com[1], w.com[2]],
        interaction_weight: w.interaction,
        regularization: 1e-8,
        max_iter: 100,
        horizon_dt: spec.horizon.dt,
        jacobian_damping: spec.cost.jacobian_damping,
        timing_window: 256,
    }
}

/// Joint angles of a leg whose sole is parallel to the pelvis: (hip, knee, -hip - knee).
pub fn leg(hip: f64, knee: f64) -> [f64; 3] {
    [hip, knee, -hip - knee]
}

/// A measurement at rest: motor positions with the springs at the given link torques zero.
pub fn at_rest(base: [f64; 3], q: [f64; NJ]) -> Measurement<NJ> {
    Measurement {
        base_pose: base,
        base_velocity: [0.0; 3],
        q,
        q_dot: [0.0; NJ],
        theta: q,
        theta_dot: [0.0; NJ],
    }
}

/// Both feet balancing with goals at their current poses (no foot wrench).
pub fn standing_feet() -> [FootReference; 2] {
    [FootReference::default(); 2]
}

/// The reference that holds the CoM where it is (static stance).
pub fn hold(com: [f64; 2], pitch: f64) -> BalanceReference {
    BalanceReference {
        com,
        pitch,
        ..BalanceReference::default()
    }
}

/// Eq. 11 built from scratch from J_C,i,u (row-major 3 x 3 per contact), W_T, the modes and
/// the limits, solved with clarabel (tight tolerances). Returns W_C.
pub fn clarabel_distribution(
    J_u: &[[f64; 9]],
    W_T: &[f64],
    modes: &[ContactMode],
    limits: &[ContactLimits],
    com_weight: [f64; 3],
    interaction_weight: f64,
    eps: f64,
) -> Vec<f64> {
    let nc = J_u.len();
    let n = 3 * nc;
    let task = 3 + n;
    // S and the weights.
    let mut S = vec![vec![0.0; n]; task];
    for (i, J) in J_u.iter().enumerate() {
        for a in 0..3 {
            for r in 0..3 {
                S[r][3 * i + a] = J[a * 3 + r];
            }
            S[3 + 3 * i + a][3 * i + a] = 1.0;
        }
    }
    let mut g = vec![0.0; task];
    g[..3].copy_from_slice(&com_weight);
    for (i, m) in modes.iter().enumerate() {
        if *m == ContactMode::Interaction {
            g[3 + 3 * i..6 + 3 * i].fill(interaction_weight);
        }
    }
    let H: Vec<Vec<f64>> = (0..n)
        .map(|p| {
            (0..n)
                .map(|q| {
                    if q < p {
                        return 0.0;
                    }
                    (0..task).map(|r| S[r][p] * g[r] * S[r][q]).sum::<f64>()
                        + if p == q { eps } else { 0.0 }
                })
                .collect()
        })
        .collect();
    let f: Vec<f64> = (0..n)
        .map(|p| -(0..task).map(|r| S[r][p] * g[r] * W_T[r]).sum::<f64>())
        .collect();
    // Rows A x <= b.
    let mut rows: Vec<Vec<f64>> = vec![];
    let mut b = vec![];
    for (i, (m, c)) in modes.iter().zip(limits).enumerate() {
        if *m != ContactMode::Balancing {
            continue;
        }
        let mut row = |entries: &[(usize, f64)], rhs: f64| {
            let mut r = vec![0.0; n];
            for &(k, v) in entries {
                r[3 * i + k] = v;
            }
            rows.push(r);
            b.push(rhs);
        };
        let mu = c.friction;
        row(&[(1, 1.0)], c.normal_force_max);
        row(&[(1, -1.0)], -c.normal_force_min);
        row(&[(0, 1.0), (1, -mu)], 0.0);
        row(&[(0, -1.0), (1, -mu)], 0.0);
        row(&[(2, -1.0), (1, -c.toe)], 0.0);
        row(&[(2, 1.0), (1, -c.heel)], 0.0);
    }
    let P = CscMatrix::from(H.iter().map(|r| r.iter()));
    let A = if rows.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(rows.iter().map(|r| r.iter()))
    };
    let cones = if rows.is_empty() {
        vec![]
    } else {
        vec![SupportedConeT::NonnegativeConeT(rows.len())]
    };
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .max_iter(500)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&P, &f, &A, &b, &cones, settings).unwrap();
    solver.solve();
    assert!(
        matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "clarabel: {:?}",
        solver.solution.status
    );
    polish(&H, &f, &rows, &b, &solver.solution.x, &solver.solution.z)
}

/// Refines an interior-point solution on its active set: solves the KKT system of the
/// rows with a positive multiplier as equalities (exact up to round-off). The raw solution
/// is returned if the refined one is not primal and dual feasible.
fn polish(
    H_upper: &[Vec<f64>],
    f: &[f64],
    rows: &[Vec<f64>],
    b: &[f64],
    x: &[f64],
    z: &[f64],
) -> Vec<f64> {
    use nalgebra::{DMatrix, DVector};
    let n = f.len();
    let zmax = z.iter().copied().fold(1.0, f64::max);
    let mut cand: Vec<usize> = (0..rows.len()).filter(|&i| z[i] > 1e-5 * zmax).collect();
    cand.sort_by(|&a, &b| z[b].total_cmp(&z[a]));
    // A linearly independent subset (Gram-Schmidt), largest multipliers first, so that a
    // degenerate vertex (e.g. an unloaded foot) still gives a regular KKT matrix.
    let mut basis: Vec<Vec<f64>> = vec![];
    let mut act = vec![];
    for i in cand {
        let mut v = rows[i].clone();
        for e in &basis {
            let d: f64 = v.iter().zip(e).map(|(a, b)| a * b).sum();
            for (vk, ek) in v.iter_mut().zip(e) {
                *vk -= d * ek;
            }
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let scale = rows[i].iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-8 * scale {
            basis.push(v.iter().map(|a| a / norm).collect());
            act.push(i);
        }
    }
    let k = act.len();
    let mut K = DMatrix::zeros(n + k, n + k);
    let mut rhs = DVector::zeros(n + k);
    for i in 0..n {
        for j in 0..n {
            K[(i, j)] = if j >= i { H_upper[i][j] } else { H_upper[j][i] };
        }
        rhs[i] = -f[i];
    }
    for (r, &i) in act.iter().enumerate() {
        for j in 0..n {
            K[(n + r, j)] = rows[i][j];
            K[(j, n + r)] = rows[i][j];
        }
        rhs[n + r] = b[i];
    }
    let Some(sol) = K.lu().solve(&rhs) else {
        return x.to_vec();
    };
    let xp: Vec<f64> = sol.iter().take(n).copied().collect();
    let primal_ok = rows.iter().zip(b).all(|(r, bi)| {
        let ax: f64 = (0..n).map(|j| r[j] * xp[j]).sum();
        ax <= bi + 1e-9 * (1.0 + bi.abs())
    });
    let dual_ok = sol.iter().skip(n).all(|&l| l >= -1e-9);
    if primal_ok && dual_ok { xp } else { x.to_vec() }
}

/// Largest violation of the eq. 3 rows of a planar wrench (f_x, f_z, m_y).
pub fn violation(w: &[f64], c: &ContactLimits) -> f64 {
    let (fx, fz, my) = (w[0], w[1], w[2]);
    [
        c.normal_force_min - fz,
        fz - c.normal_force_max,
        fx - c.friction * fz,
        -fx - c.friction * fz,
        -my - c.toe * fz,
        my - c.heel * fz,
    ]
    .into_iter()
    .fold(f64::MIN, f64::max)
}
