//! Random, plausible tick instances for any valid spec (seeded, reproducible).
//!
//! Nothing here assumes a particular robot: sizes come from the spec. Contacts of wrench
//! dimension 3 get planar three-joint leg kinematics, of dimension 6 a six-joint spatial
//! leg (hip yaw, roll, pitch, knee, ankle pitch, roll); a fraction of contacts instead gets a
//! random Jacobian with prescribed singular values. The base Jacobian is the base-to-foot
//! adjoint ([I, skew(r)] style) with the foot position r below the base.

use nalgebra::{DMatrix, DVector, Rotation3, Vector3};
use rand::{Rng, RngExt};

use crate::Spec;
use crate::params::{ContactMode, TickParams};

const GRAVITY: f64 = 9.81;

/// Probabilities of the special situations an instance may contain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstanceOptions {
    /// A contact's leg is nearly stretched (or its random J_l nearly rank deficient).
    pub near_singular: f64,
    /// A contact gets a random J_l with singular values in 0.05..1 instead of leg kinematics.
    pub random_jacobian: f64,
    /// One motor starts at 95-100 % of its velocity limit.
    pub velocity_at_limit: f64,
    /// The task demands a horizontal base force beyond what friction can give.
    pub unrealizable_task: f64,
    /// A contact switches mode inside the horizon (lift-off or touch-down).
    pub mode_switch: f64,
}

impl Default for InstanceOptions {
    fn default() -> Self {
        InstanceOptions {
            near_singular: 0.1,
            random_jacobian: 0.25,
            velocity_at_limit: 0.2,
            unrealizable_task: 0.15,
            mode_switch: 0.5,
        }
    }
}

fn uniform<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn sym<R: Rng + ?Sized>(rng: &mut R, a: f64) -> f64 {
    uniform(rng, -a, a)
}

/// Standard normal (Box-Muller).
fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn random_orthogonal<R: Rng + ?Sized>(rng: &mut R, d: usize) -> DMatrix<f64> {
    DMatrix::from_fn(d, d, |_, _| normal(rng)).qr().q()
}

/// U diag(sigma) V' with sigma log-uniform in [0.05, 1] (smallest in 1e-3..1e-2 if near
/// singular).
fn random_svd_matrix<R: Rng + ?Sized>(rng: &mut R, d: usize, near_singular: bool) -> DMatrix<f64> {
    let U = random_orthogonal(rng, d);
    let V = random_orthogonal(rng, d);
    let mut sigma: Vec<f64> = (0..d)
        .map(|_| (uniform(rng, 0.05f64.ln(), 0.0)).exp())
        .collect();
    if near_singular && d > 0 {
        sigma[0] = uniform(rng, 1e-3f64.ln(), 1e-2f64.ln()).exp();
    }
    U * DMatrix::from_diagonal(&DVector::from_vec(sigma)) * V.transpose()
}

fn skew(r: &Vector3<f64>) -> DMatrix<f64> {
    DMatrix::from_row_slice(3, 3, &[0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0])
}

/// A contact's Jacobians and the joint angles they were computed at.
struct Leg {
    J_l: DMatrix<f64>,
    J_u: DMatrix<f64>,
    angles: Vec<f64>,
}

/// Planar leg in the x-z plane, joints hip, knee, ankle; twist (v_x, v_z, w_y). A joint at
/// p_i contributes [r_z, -r_x, 1] with r = p_c - p_i; the base (x, z, pitch) likewise.
fn planar_leg<R: Rng + ?Sized>(rng: &mut R, near_singular: bool) -> Leg {
    let (l1, l2) = (uniform(rng, 0.3, 0.5), uniform(rng, 0.3, 0.5));
    let hip = sym(rng, 0.4);
    let knee = if near_singular {
        uniform(rng, 0.0, 0.02)
    } else {
        uniform(rng, 0.2, 1.2)
    };
    let ankle = -(hip + knee) + sym(rng, 0.1);
    let foot = if near_singular {
        0.0
    } else {
        uniform(rng, 0.03, 0.08)
    };
    let dir = |phi: f64| (phi.sin(), -phi.cos());
    let p0 = (sym(rng, 0.1), 0.0);
    let d1 = dir(hip);
    let p1 = (p0.0 + l1 * d1.0, p0.1 + l1 * d1.1);
    let d2 = dir(hip + knee);
    let p2 = (p1.0 + l2 * d2.0, p1.1 + l2 * d2.1);
    let pc = (p2.0, p2.1 - foot);
    let col = |p: (f64, f64)| [pc.1 - p.1, -(pc.0 - p.0), 1.0];
    let cols = [col(p0), col(p1), col(p2)];
    let J_l = DMatrix::from_fn(3, 3, |r, c| cols[c][r]);
    // Base at the origin: columns x, z, pitch.
    let J_u = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, pc.1, 0.0, 1.0, -pc.0, 0.0, 0.0, 1.0]);
    Leg {
        J_l,
        J_u,
        angles: vec![hip, knee, ankle],
    }
}

/// Spatial leg: hip yaw (z), roll (x), pitch (y), knee (y), ankle pitch (y), roll (x);
/// twist (v; w); column [a_i x (p_c - p_i); a_i].
fn spatial_leg<R: Rng + ?Sized>(rng: &mut R, near_singular: bool, lateral: f64) -> Leg {
    let (l1, l2) = (uniform(rng, 0.35, 0.5), uniform(rng, 0.35, 0.5));
    let yaw = sym(rng, 0.2);
    let roll = sym(rng, 0.15);
    let pitch = sym(rng, 0.4);
    let knee = if near_singular {
        uniform(rng, 0.0, 0.02)
    } else {
        uniform(rng, 0.2, 1.2)
    };
    let angles = vec![
        yaw,
        roll,
        pitch,
        knee,
        -(pitch + knee) + sym(rng, 0.05),
        -roll + sym(rng, 0.05),
    ];
    let axes = [
        Vector3::z(),
        Vector3::x(),
        Vector3::y(),
        Vector3::y(),
        Vector3::y(),
        Vector3::x(),
    ];
    let mut R = Rotation3::identity();
    let mut p = Vector3::new(sym(rng, 0.05), lateral, -0.1);
    let mut joint_pos = Vec::new();
    let mut joint_axis = Vec::new();
    for (i, (&a, axis)) in angles.iter().zip(axes.iter()).enumerate() {
        let world_axis = R * axis;
        joint_pos.push(p);
        joint_axis.push(world_axis);
        R *= Rotation3::new(axis * a);
        if i == 2 {
            p += R * Vector3::new(0.0, 0.0, -l1);
        } else if i == 3 {
            p += R * Vector3::new(0.0, 0.0, -l2);
        }
    }
    let pc = p + R * Vector3::new(0.0, 0.0, -if near_singular { 0.0 } else { 0.05 });
    let mut J_l = DMatrix::zeros(6, 6);
    for i in 0..6 {
        let v = joint_axis[i].cross(&(pc - joint_pos[i]));
        for r in 0..3 {
            J_l[(r, i)] = v[r];
            J_l[(3 + r, i)] = joint_axis[i][r];
        }
    }
    // v_foot = v_base + w_base x r = v_base - skew(r) w_base.
    let mut J_u = DMatrix::identity(6, 6);
    J_u.view_mut((0, 3), (3, 3)).copy_from(&(-skew(&pc)));
    Leg { J_l, J_u, angles }
}

/// A random contact: leg kinematics for w = 3 or 6 (unless a random Jacobian is drawn),
/// otherwise a random well-conditioned matrix.
fn random_leg<R: Rng + ?Sized>(rng: &mut R, spec: &Spec, i: usize, opts: &InstanceOptions) -> Leg {
    let (w, nb) = (spec.wrench_dim, spec.base_dofs);
    let near = rng.random_bool(opts.near_singular.clamp(0.0, 1.0));
    let kinematic = rng.random::<f64>() >= opts.random_jacobian;
    let lateral = if i.is_multiple_of(2) { 0.1 } else { -0.1 };
    let leg = match (w, kinematic) {
        (3, true) => Some(planar_leg(rng, near)),
        (6, true) => Some(spatial_leg(rng, near, lateral)),
        _ => None,
    };
    let mut leg = leg.unwrap_or_else(|| {
        let J_l = random_svd_matrix(rng, w, near);
        let angles = (0..w).map(|_| sym(rng, 0.5)).collect();
        let r = Vector3::new(sym(rng, 0.15), lateral, -uniform(rng, 0.5, 1.0));
        let J_u = match w {
            3 => DMatrix::from_row_slice(3, 3, &[1.0, 0.0, r.z, 0.0, 1.0, -r.x, 0.0, 0.0, 1.0]),
            6 => {
                let mut J = DMatrix::identity(6, 6);
                J.view_mut((0, 3), (3, 3)).copy_from(&(-skew(&r)));
                J
            }
            _ => DMatrix::identity(w, w),
        };
        Leg { J_l, J_u, angles }
    });
    if leg.J_u.shape() != (w, nb) {
        // A base that is not the foot's twist space: identity where it fits, plus lever arms.
        leg.J_u = DMatrix::from_fn(w, nb, |r, c| if r == c { 1.0 } else { 0.3 * normal(rng) });
    }
    leg
}

/// Index of the vertical force in a base or contact wrench: f_z is entry 1 planar, 2 spatial.
fn vertical(dim: usize) -> usize {
    match dim {
        3 => 1,
        6 => 2,
        _ => 0,
    }
}

/// Force (not moment) components of a wrench of this dimension.
fn is_force(dim: usize, j: usize) -> bool {
    match dim {
        3 => j < 2,
        6 => j < 3,
        _ => true,
    }
}

/// Cubic in t: (value, first, second, third derivative) at t.
fn cubic(a: &[f64; 4], t: f64) -> [f64; 4] {
    [
        a[0] + a[1] * t + a[2] * t * t + a[3] * t * t * t,
        a[1] + 2.0 * a[2] * t + 3.0 * a[3] * t * t,
        2.0 * a[2] + 6.0 * a[3] * t,
        6.0 * a[3],
    ]
}

/// A random plausible tick for `spec` (which must be valid).
pub fn random_params<R: Rng + ?Sized>(
    spec: &Spec,
    rng: &mut R,
    opts: &InstanceOptions,
) -> TickParams {
    let n = spec.n_joints();
    let N = spec.horizon.steps;
    let dt = spec.horizon.dt;
    let (w, nb, nc) = (spec.wrench_dim, spec.base_dofs, spec.n_contacts());
    let joint_index = |name: &String| spec.joints.iter().position(|j| &j.name == name);

    // Contact schedule: all balancing, or one contact lifts off / touches down at stage s.
    let mut modes = vec![vec![ContactMode::Balancing; nc]; N];
    if nc > 0 && N > 0 && rng.random_bool(opts.mode_switch.clamp(0.0, 1.0)) {
        let i = rng.random_range(0..nc);
        let s = rng.random_range(1..=N);
        let lift_off = rng.random_bool(0.7);
        for k in 1..=N {
            let after = k >= s;
            modes[k - 1][i] = if after == lift_off {
                ContactMode::Interaction
            } else {
                ContactMode::Balancing
            };
        }
    }

    // Kinematics at t_0.
    let legs: Vec<Leg> = (0..nc).map(|i| random_leg(rng, spec, i, opts)).collect();
    let mut q0: Vec<f64> = (0..n).map(|_| sym(rng, 0.5)).collect();
    for (i, c) in spec.contacts.iter().enumerate() {
        for (r, name) in c.joints.iter().enumerate() {
            if let (Some(j), Some(&a)) = (joint_index(name), legs[i].angles.get(r)) {
                q0[j] = a;
            }
        }
    }

    // Link trajectory: cubic polynomials in t, small and smooth.
    let coeffs: Vec<[f64; 4]> = q0
        .iter()
        .map(|&a0| [a0, sym(rng, 0.3), sym(rng, 2.0), sym(rng, 10.0)])
        .collect();
    let mut q = Vec::new();
    let mut q_dot = Vec::new();
    let mut q_ddot = Vec::new();
    let mut q_dddot = Vec::new();
    for k in 0..=N {
        let v: Vec<[f64; 4]> = coeffs.iter().map(|a| cubic(a, k as f64 * dt)).collect();
        q.push(DVector::from_iterator(n, v.iter().map(|x| x[0])));
        q_dot.push(DVector::from_iterator(n, v.iter().map(|x| x[1])));
        q_ddot.push(DVector::from_iterator(n, v.iter().map(|x| x[2])));
        q_dddot.push(DVector::from_iterator(n, v.iter().map(|x| x[3])));
    }

    // Task: base wrench near weight support, polynomial in t; interaction feet get a
    // small impedance wrench.
    let mass = uniform(rng, 20.0, 80.0);
    let mg = mass * GRAVITY;
    let mu_min = spec
        .contacts
        .iter()
        .map(|c| c.friction)
        .fold(f64::INFINITY, f64::min);
    let unrealizable = rng.random_bool(opts.unrealizable_task.clamp(0.0, 1.0));
    let base: Vec<[f64; 4]> = (0..nb)
        .map(|j| {
            let scale = if is_force(nb, j) { 0.05 * mg } else { 5.0 };
            let mut a0 = sym(rng, scale);
            if j == vertical(nb) {
                a0 = mg * uniform(rng, 0.9, 1.1);
            } else if j == 0 && unrealizable && mu_min.is_finite() {
                let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                a0 = s * uniform(rng, 1.3, 2.0) * mu_min * mg;
            }
            [a0, sym(rng, 2.0 * scale), sym(rng, 20.0 * scale), 0.0]
        })
        .collect();
    let foot: Vec<Vec<[f64; 4]>> = (0..nc)
        .map(|_| {
            (0..w)
                .map(|j| {
                    let scale = if is_force(w, j) { 20.0 } else { 2.0 };
                    [
                        sym(rng, scale),
                        sym(rng, 5.0 * scale),
                        sym(rng, 50.0 * scale),
                        0.0,
                    ]
                })
                .collect()
        })
        .collect();
    let nt = spec.task_dim();
    let mut w_task = Vec::new();
    let mut w_task_dot = Vec::new();
    let mut w_task_ddot = Vec::new();
    for k in 1..=N {
        let t = k as f64 * dt;
        let mut W = [DVector::zeros(nt), DVector::zeros(nt), DVector::zeros(nt)];
        for (j, a) in base.iter().enumerate() {
            let v = cubic(a, t);
            for d in 0..3 {
                W[d][j] = v[d];
            }
        }
        for i in 0..nc {
            if modes[k - 1][i] == ContactMode::Interaction {
                for (j, a) in foot[i].iter().enumerate() {
                    let v = cubic(a, t);
                    for d in 0..3 {
                        W[d][nb + i * w + j] = v[d];
                    }
                }
            }
        }
        let [a, b, c] = W;
        w_task.push(a);
        w_task_dot.push(b);
        w_task_ddot.push(c);
    }

    // Coupling of the base coordinates to the joints (J_x,l): a joint moves the CoM by the
    // mass it carries (a shank and foot, ~10 % of the robot) times its lever arm (~0.3 m);
    // it does not turn the hip.
    let J_xl = DMatrix::from_fn(
        nb,
        n,
        |r, _| {
            if is_force(nb, r) { sym(rng, 0.03) } else { 0.0 }
        },
    );

    // Joint torques at t_0: the supporting feet share the weight (W_C = the ground's
    // wrench); their joints hold it, tau = -J_C,l' W_C (eq. 10, coupled through J_x,l).
    let supporting: Vec<usize> = (0..nc)
        .filter(|&i| N == 0 || modes[0][i] == ContactMode::Balancing)
        .collect();
    let mut tau_hat: Vec<f64> = spec
        .joints
        .iter()
        .map(|j| sym(rng, 0.2 * j.spring_torque_max))
        .collect();
    let mut tau_stat = DVector::zeros(n);
    for &i in &supporting {
        let share = mg / supporting.len() as f64 * uniform(rng, 0.7, 1.3);
        let W = DVector::from_fn(w, |j, _| {
            if j == vertical(w) {
                share
            } else if is_force(w, j) {
                sym(rng, 0.1 * share)
            } else {
                sym(rng, 0.01 * share)
            }
        });
        let mut J_C = -(&legs[i].J_u * &J_xl);
        for (r, name) in spec.contacts[i].joints.iter().enumerate() {
            if let Some(j) = joint_index(name) {
                let col = J_C.column(j) + legs[i].J_l.column(r);
                J_C.set_column(j, &col);
            }
        }
        tau_stat -= J_C.transpose() * W;
    }
    for &i in &supporting {
        for name in &spec.contacts[i].joints {
            if let Some(j) = joint_index(name) {
                tau_hat[j] = tau_stat[j];
            }
        }
    }
    for (t, j) in tau_hat.iter_mut().zip(&spec.joints) {
        let lim = 0.9 * j.spring_torque_max;
        *t = t.clamp(-lim, lim);
    }

    // Motor state: theta = q + (tau_hat - D (theta_dot - q_dot)) / K.
    let mut theta_dot: Vec<f64> = (0..n).map(|j| q_dot[0][j] + sym(rng, 0.3)).collect();
    if n > 0 && rng.random_bool(opts.velocity_at_limit.clamp(0.0, 1.0)) {
        let j = rng.random_range(0..n);
        let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let frac = if rng.random_bool(0.3) {
            1.0
        } else {
            uniform(rng, 0.95, 1.0)
        };
        theta_dot[j] = s * frac * spec.joints[j].motor_velocity_max;
    }
    let theta = DVector::from_fn(n, |j, _| {
        let jt = &spec.joints[j];
        let spring = tau_hat[j] - jt.damping * (theta_dot[j] - q_dot[0][j]);
        q[0][j]
            + if jt.stiffness > 0.0 {
                spring / jt.stiffness
            } else {
                0.0
            }
    });
    let tau_prev = DVector::from_fn(n, |j, _| {
        let m = spec.joints[j].motor_torque_max;
        (tau_hat[j] + sym(rng, 0.05 * m)).clamp(-m, m)
    });

    TickParams {
        theta,
        theta_dot: DVector::from_vec(theta_dot),
        q,
        q_dot,
        q_ddot,
        q_dddot,
        J_u: legs.iter().map(|l| l.J_u.clone()).collect(),
        J_l: legs.into_iter().map(|l| l.J_l).collect(),
        J_xl,
        w_task,
        w_task_dot,
        w_task_ddot,
        modes,
        tau_prev,
    }
}

/// Instance `index` of the reproducible family `seed`: ChaCha8 seeded with `seed`, one
/// stream per index, so each instance can be regenerated alone.
pub fn seeded_params(spec: &Spec, seed: u64, index: u64, opts: &InstanceOptions) -> TickParams {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    random_params(spec, &mut rng, opts)
}
