//! M(y), h(y, nu) = C nu + g and g(y) of eq. (2) against independent computations: kinetic
//! energy, inverse dynamics columns, Lagrange's equations, momentum balance of every
//! subtree, the potential energy gradient, and energy conservation of a falling robot.

use crate::robot_support;

use mpc_runtime::robot::{BaseKind, JacobianFrame, RobotModel, RobotState};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use robot_support::*;

fn dv(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_gives_kinetic_energy() {
    let mut rng = rng(11);
    for (label, model) in all_models() {
        for _ in 0..5 {
            let y = random_y(&model, &mut rng);
            let nu = random_nu(&model, &mut rng, 2.0);
            let s = state_at(&model, &y, &nu);
            let m = s.mass_matrix();
            let asym = (m - m.transpose()).abs().max();
            assert!(asym == 0.0, "{label}: asymmetry {asym:e}");
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(
                eig.min() > 1e-4,
                "{label}: smallest eigenvalue {}",
                eig.min()
            );
            let t_m = 0.5 * dv(&nu).dot(&(m * dv(&nu)));
            let t = s.kinetic_energy();
            assert!((t_m - t).abs() < 1e-12 * t, "{label}: {t_m} vs {t}");
        }
    }
}

#[test]
fn mass_matrix_columns_are_inverse_dynamics_differences() {
    let mut rng = rng(12);
    for (label, model) in all_models() {
        let n = model.n_dof();
        let y = random_y(&model, &mut rng);
        let mut s = state_at(&model, &y, &vec![0.0; n]);
        let id0 = s.inverse_dynamics(&vec![0.0; n]).unwrap().clone();
        assert!((&id0 - s.gravity_forces()).norm() < 1e-12);
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let col = s.inverse_dynamics(&e).unwrap() - &id0;
            worst = worst.max((col - s.mass_matrix().column(i)).abs().max());
        }
        assert!(worst < 1e-12, "{label}: M e_i vs ID difference {worst:e}");
        // Inverse dynamics is M nu_dot + h, and forward dynamics inverts it.
        let nu = random_nu(&model, &mut rng, 2.0);
        let a = random_nu(&model, &mut rng, 5.0);
        s.update(&y, &nu).unwrap();
        let expect = s.mass_matrix() * dv(&a) + s.bias_forces();
        let tau = s.inverse_dynamics(&a).unwrap().clone();
        assert!((&tau - expect).norm() < 1e-10, "{label}: ID vs M a + h");
        let mut a_back = vec![0.0; n];
        s.forward_dynamics(tau.as_slice(), &mut a_back).unwrap();
        let err = max_abs_diff(&a_back, &a);
        assert!(err < 1e-9, "{label}: forward dynamics {err:e}");
    }
}

/// Lagrange: h - g = M_dot nu - d/dy (1/2 nu^T M nu), for bases whose velocities are the
/// time derivatives of their coordinates (planar, fixed).
#[test]
fn bias_satisfies_lagrange_equations_for_true_coordinates() {
    let eps = 1e-6;
    let mut rng = rng(13);
    for (label, model) in all_models() {
        if model.base_kind() == BaseKind::Floating {
            continue;
        }
        let n = model.n_dof();
        for _ in 0..3 {
            let y = random_y(&model, &mut rng);
            let nu = random_nu(&model, &mut rng, 2.0);
            let s = state_at(&model, &y, &nu);
            let shift = |k: Option<usize>, e: f64| -> DMatrix<f64> {
                let yy: Vec<f64> = match k {
                    Some(k) => perturbed(&model, &y, k, e),
                    None => y.iter().zip(&nu).map(|(a, b)| a + e * b).collect(),
                };
                state_at(&model, &yy, &vec![0.0; n]).mass_matrix().clone()
            };
            let m_dot = (shift(None, eps) - shift(None, -eps)) / (2.0 * eps);
            let mut rhs = &m_dot * dv(&nu);
            for k in 0..n {
                let dm = (shift(Some(k), eps) - shift(Some(k), -eps)) / (2.0 * eps);
                rhs[k] -= 0.5 * dv(&nu).dot(&(dm * dv(&nu)));
            }
            let lhs = s.bias_forces() - s.gravity_forces();
            let err = (&lhs - &rhs).abs().max();
            let scale = lhs.abs().max().max(1.0);
            assert!(
                err < 1e-6 * scale,
                "{label}: C nu vs Lagrange {err:e} (scale {scale})"
            );
        }
    }
}

/// Links of the subtree below a URDF joint (all links for `None`).
fn subtree_links(robot: &urdf_rs::Robot, joint: Option<&str>) -> Vec<String> {
    let mut links = match joint {
        Some(j) => vec![
            robot
                .joints
                .iter()
                .find(|x| x.name == j)
                .unwrap()
                .child
                .link
                .clone(),
        ],
        None => return robot.links.iter().map(|l| l.name.clone()).collect(),
    };
    let mut k = 0;
    while k < links.len() {
        let parent = links[k].clone();
        for j in robot.joints.iter().filter(|j| j.parent.link == parent) {
            links.push(j.child.link.clone());
        }
        k += 1;
    }
    links
}

/// Spatial momentum (angular about the world origin, linear) of some links, from their URDF
/// inertials and the frame velocities; and the gravity wrench on them.
fn momentum_and_gravity(
    robot: &urdf_rs::Robot,
    model: &RobotModel,
    s: &RobotState,
    links: &[String],
) -> ([Vector3<f64>; 2], [Vector3<f64>; 2]) {
    let (mut n, mut f) = (Vector3::zeros(), Vector3::zeros());
    let (mut ng, mut fg) = (Vector3::zeros(), Vector3::zeros());
    for name in links {
        let link = robot.links.iter().find(|l| &l.name == name).unwrap();
        let id = model.frame(name).unwrap();
        let x = s.frame_pose(id).unwrap();
        let t = s.frame_velocity(id, JacobianFrame::World).unwrap();
        let inl = &link.inertial;
        let o = &inl.origin;
        let m = inl.mass.value;
        let c = x * nalgebra::Point3::new(o.xyz[0], o.xyz[1], o.xyz[2]);
        let c = c.coords;
        let r_in =
            x.rotation * nalgebra::UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]);
        let i = &inl.inertia;
        let i_in = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let r = r_in.to_rotation_matrix();
        let i_w = r.matrix() * i_in * r.matrix().transpose();
        let v_c = t.linear + t.angular.cross(&(c - x.translation.vector));
        f += v_c * m;
        n += c.cross(&(v_c * m)) + i_w * t.angular;
        fg += model.gravity() * m;
        ng += c.cross(&(model.gravity() * m));
    }
    ([n, f], [ng, fg])
}

/// Every row of h - g is the rate of change of the momentum of the bodies that row's
/// coordinate moves (the subtree of a joint; the whole robot for a base row), projected on
/// that coordinate's motion; every row of g is minus the projected gravity wrench. This checks
/// h and g independently of the RNEA, for every base kind.
#[test]
fn bias_and_gravity_match_momentum_balance_of_every_subtree() {
    let eps = 1e-6;
    let mut rng = rng(14);
    for Case {
        label: file,
        urdf,
        model,
        root,
        ..
    } in cases()
    {
        let robot = urdf_rs::read_from_string(&urdf).unwrap();
        let n = model.n_dof();
        let nb = model.n_base();
        let y = random_y(&model, &mut rng);
        let nu = random_nu(&model, &mut rng, 2.0);
        let s = state_at(&model, &y, &nu);
        let mut y_p = vec![0.0; model.n_config()];
        let mut y_m = y_p.clone();
        model.integrate(&y, &nu, eps, &mut y_p).unwrap();
        model.integrate(&y, &nu, -eps, &mut y_m).unwrap();
        let (s_p, s_m) = (state_at(&model, &y_p, &nu), state_at(&model, &y_m, &nu));
        let origin_frame = model.frame(root).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let (joint, frame) = if k < nb {
                (None, origin_frame)
            } else {
                let name = &model.joint_names()[k - nb];
                let child = robot.joints.iter().find(|j| &j.name == name).unwrap();
                (Some(name.as_str()), model.frame(&child.child.link).unwrap())
            };
            let links = subtree_links(&robot, joint);
            // Motion of coordinate k as a spatial vector at the world origin.
            let mut jac = DMatrix::zeros(6, n);
            s.frame_jacobian(frame, JacobianFrame::World, &mut jac)
                .unwrap();
            let r = s.frame_pose(frame).unwrap().translation.vector;
            let w = Vector3::new(jac[(3, k)], jac[(4, k)], jac[(5, k)]);
            let v_o = Vector3::new(jac[(0, k)], jac[(1, k)], jac[(2, k)]) - w.cross(&r);
            let ([n_p, f_p], _) = momentum_and_gravity(&robot, &model, &s_p, &links);
            let ([n_m, f_m], _) = momentum_and_gravity(&robot, &model, &s_m, &links);
            let (_, [ng, fg]) = momentum_and_gravity(&robot, &model, &s, &links);
            let dn = (n_p - n_m) / (2.0 * eps);
            let df = (f_p - f_m) / (2.0 * eps);
            let h_k = w.dot(&(dn - ng)) + v_o.dot(&(df - fg));
            let g_k = -(w.dot(&ng) + v_o.dot(&fg));
            let scale = s.bias_forces()[k].abs().max(1.0);
            worst = worst
                .max((s.bias_forces()[k] - h_k).abs() / scale)
                .max((s.gravity_forces()[k] - g_k).abs() / scale);
        }
        assert!(
            worst < 1e-6,
            "{file}: momentum balance relative error {worst:e}"
        );
    }
}

#[test]
fn gravity_is_gradient_of_potential_energy() {
    let eps = 1e-6;
    let mut rng = rng(15);
    for (label, model) in all_models() {
        let n = model.n_dof();
        let y = random_y(&model, &mut rng);
        let s = state_at(&model, &y, &vec![0.0; n]);
        let pot = |yy: Vec<f64>| state_at(&model, &yy, &vec![0.0; n]).potential_energy();
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let fd = (pot(perturbed(&model, &y, k, eps)) - pot(perturbed(&model, &y, k, -eps)))
                / (2.0 * eps);
            worst = worst.max((s.gravity_forces()[k] - fd).abs());
        }
        assert!(worst < 1e-6, "{label}: g vs dV/dy {worst:e}");
    }
    // The base force rows of g are the weight: (0, m 9.81) along (x, z) for the planar robot.
    let model = c_runner();
    let s = RobotState::new(&model);
    let g = s.gravity_forces();
    assert!(g[0].abs() < 1e-12 && (g[1] - 31.0 * 9.81).abs() < 1e-10);
}

/// RK4 on (y, nu) with M nu_dot = -h; returns the largest |E(t) - E(0)| relative to the
/// largest kinetic energy reached.
fn falling_energy_drift(model: &RobotModel, seed: u64, t_end: f64, dt: f64) -> f64 {
    let n = model.n_dof();
    let nc = model.n_config();
    let mut rng = rng(seed);
    let mut y = random_y(model, &mut rng);
    let mut nu = random_nu(model, &mut rng, 1.5);
    let mut s = RobotState::new(model);
    let zero = vec![0.0; n];
    // Derivative of the full state (y, nu).
    let deriv = |s: &mut RobotState, y: &[f64], nu: &[f64], dy: &mut [f64], dnu: &mut [f64]| {
        s.update(y, nu).unwrap();
        s.forward_dynamics(&zero, dnu).unwrap();
        model.configuration_rate(y, nu, dy).unwrap();
    };
    s.update(&y, &nu).unwrap();
    let e0 = s.kinetic_energy() + s.potential_energy();
    let (mut drift, mut t_max): (f64, f64) = (0.0, s.kinetic_energy());
    let mut k_y = vec![vec![0.0; nc]; 4];
    let mut k_nu = vec![vec![0.0; n]; 4];
    let (mut y_s, mut nu_s) = (vec![0.0; nc], vec![0.0; n]);
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        for stage in 0..4 {
            let c = [0.0, 0.5, 0.5, 1.0][stage] * dt;
            for i in 0..nc {
                y_s[i] = y[i]
                    + if stage == 0 {
                        0.0
                    } else {
                        c * k_y[stage - 1][i]
                    };
            }
            for i in 0..n {
                nu_s[i] = nu[i]
                    + if stage == 0 {
                        0.0
                    } else {
                        c * k_nu[stage - 1][i]
                    };
            }
            let (dy, dnu) = (&mut k_y[stage], &mut k_nu[stage]);
            let (mut a, mut b) = (std::mem::take(dy), std::mem::take(dnu));
            deriv(&mut s, &y_s, &nu_s, &mut a, &mut b);
            k_y[stage] = a;
            k_nu[stage] = b;
        }
        for i in 0..nc {
            y[i] += dt / 6.0 * (k_y[0][i] + 2.0 * k_y[1][i] + 2.0 * k_y[2][i] + k_y[3][i]);
        }
        for i in 0..n {
            nu[i] += dt / 6.0 * (k_nu[0][i] + 2.0 * k_nu[1][i] + 2.0 * k_nu[2][i] + k_nu[3][i]);
        }
        if model.base_kind() == BaseKind::Floating {
            let q = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]).sqrt();
            for k in 3..7 {
                y[k] /= q;
            }
        }
        s.update(&y, &nu).unwrap();
        let t = s.kinetic_energy();
        t_max = t_max.max(t);
        drift = drift.max((t + s.potential_energy() - e0).abs());
    }
    drift / t_max
}

#[test]
fn falling_unactuated_robot_conserves_energy() {
    for (label, model) in all_models() {
        let drift = falling_energy_drift(&model, 16, 1.0, 1e-3);
        eprintln!("{label}: relative energy drift over 1 s: {drift:e}");
        assert!(drift < 1e-8, "{label}: relative energy drift {drift:e}");
    }
}

/// The skew-symmetry of M_dot - 2C in its power form: nu^T (h - g) = 1/2 nu^T M_dot nu, with
/// M_dot by central differences along the motion y (+) nu t (any base kind).
#[test]
fn power_of_coriolis_terms_is_half_mass_matrix_rate() {
    let eps = 1e-6;
    let mut rng = rng(17);
    for (label, model) in all_models() {
        let n = model.n_dof();
        let y = random_y(&model, &mut rng);
        let nu = random_nu(&model, &mut rng, 2.0);
        let s = state_at(&model, &y, &nu);
        let m_at = |e: f64| {
            let mut yy = vec![0.0; model.n_config()];
            model.integrate(&y, &nu, e, &mut yy).unwrap();
            state_at(&model, &yy, &vec![0.0; n]).mass_matrix().clone()
        };
        let m_dot = (m_at(eps) - m_at(-eps)) / (2.0 * eps);
        let v = dv(&nu);
        let lhs = v.dot(&(s.bias_forces() - s.gravity_forces()));
        let rhs = 0.5 * v.dot(&(m_dot * &v));
        assert!(
            (lhs - rhs).abs() < 1e-6 * lhs.abs().max(1.0),
            "{label}: {lhs} vs {rhs}"
        );
    }
}
