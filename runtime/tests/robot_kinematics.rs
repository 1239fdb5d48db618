//! Frame and CoM Jacobians against central finite differences of forward kinematics, the
//! planar row selection, and the mass properties against a direct sum over the URDF links.

use crate::robot_support;

use mpc_runtime::robot::planar::{planar_rows, spatial_wrench};
use mpc_runtime::robot::{JacobianFrame, RobotState};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use robot_support::*;

const EPS: f64 = 1e-6;

#[test]
fn frame_jacobians_match_finite_differences() {
    let mut rng = rng(1);
    for Case {
        label,
        model,
        frames,
        ..
    } in cases()
    {
        let n = model.n_dof();
        let mut worst: f64 = 0.0;
        for _ in 0..4 {
            let y = random_y(&model, &mut rng);
            let s = state_at(&model, &y, &vec![0.0; n]);
            for &name in &frames {
                let id = model.frame(name).unwrap();
                let x = s.frame_pose(id).unwrap();
                let mut jw = DMatrix::zeros(6, n);
                let mut jl = DMatrix::zeros(6, n);
                s.frame_jacobian(id, JacobianFrame::World, &mut jw).unwrap();
                s.frame_jacobian(id, JacobianFrame::Local, &mut jl).unwrap();
                for k in 0..n {
                    let xp = state_at(&model, &perturbed(&model, &y, k, EPS), &vec![0.0; n])
                        .frame_pose(id)
                        .unwrap();
                    let xm = state_at(&model, &perturbed(&model, &y, k, -EPS), &vec![0.0; n])
                        .frame_pose(id)
                        .unwrap();
                    let dp = (xp.translation.vector - xm.translation.vector) / (2.0 * EPS);
                    let dw = (xp.rotation * xm.rotation.inverse()).scaled_axis() / (2.0 * EPS);
                    let (lp, lw) = (
                        x.rotation.inverse_transform_vector(&dp),
                        x.rotation.inverse_transform_vector(&dw),
                    );
                    for d in 0..3 {
                        worst = worst
                            .max((jw[(d, k)] - dp[d]).abs())
                            .max((jw[(3 + d, k)] - dw[d]).abs())
                            .max((jl[(d, k)] - lp[d]).abs())
                            .max((jl[(3 + d, k)] - lw[d]).abs());
                    }
                }
            }
        }
        assert!(
            worst < 1e-7,
            "{label}: Jacobian vs finite differences {worst:e}"
        );
    }
}

#[test]
fn com_jacobian_matches_finite_differences() {
    let mut rng = rng(2);
    for (label, model) in all_models() {
        let n = model.n_dof();
        let mut worst: f64 = 0.0;
        for _ in 0..4 {
            let y = random_y(&model, &mut rng);
            let s = state_at(&model, &y, &vec![0.0; n]);
            let mut j = DMatrix::zeros(3, n);
            s.com_jacobian(&mut j).unwrap();
            for k in 0..n {
                let cp = state_at(&model, &perturbed(&model, &y, k, EPS), &vec![0.0; n]).com();
                let cm = state_at(&model, &perturbed(&model, &y, k, -EPS), &vec![0.0; n]).com();
                let fd = (cp - cm) / (2.0 * EPS);
                for d in 0..3 {
                    worst = worst.max((j[(d, k)] - fd[d]).abs());
                }
            }
        }
        assert!(
            worst < 1e-7,
            "{label}: CoM Jacobian vs finite differences {worst:e}"
        );
    }
}

#[test]
fn velocities_equal_jacobian_times_nu() {
    let mut rng = rng(3);
    for Case {
        label,
        model,
        frames,
        ..
    } in cases()
    {
        let n = model.n_dof();
        let y = random_y(&model, &mut rng);
        let nu = random_nu(&model, &mut rng, 2.0);
        let s = state_at(&model, &y, &nu);
        let nu_v = DVector::from_column_slice(&nu);
        let id = model.frame(frames[0]).unwrap();
        for axes in [JacobianFrame::World, JacobianFrame::Local] {
            let mut j = DMatrix::zeros(6, n);
            s.frame_jacobian(id, axes, &mut j).unwrap();
            let v = &j * &nu_v;
            let t = s.frame_velocity(id, axes).unwrap();
            let err = (v.fixed_rows::<3>(0) - t.linear)
                .norm()
                .max((v.fixed_rows::<3>(3) - t.angular).norm());
            assert!(err < 1e-12, "{label} {axes:?}: J nu vs twist {err:e}");
        }
        let mut jc = DMatrix::zeros(3, n);
        s.com_jacobian(&mut jc).unwrap();
        let err = (&jc * &nu_v - s.com_velocity()).norm();
        assert!(err < 1e-12, "{label}: J_com nu vs CoM velocity {err:e}");
    }
}

#[test]
fn planar_robot_stays_in_plane_and_planar_rows_map_wrenches() {
    let model = c_runner();
    let n = model.n_dof();
    assert_eq!((model.n_base(), model.n_joints(), n), (3, 6, 9));
    let mut rng = rng(4);
    let y = random_y(&model, &mut rng);
    let s = state_at(&model, &y, &vec![0.0; n]);
    let id = model.frame("left_sole").unwrap();
    let mut j = DMatrix::zeros(6, n);
    s.frame_jacobian(id, JacobianFrame::World, &mut j).unwrap();
    // Out-of-plane rows (v_y, omega_x, omega_z) vanish.
    let off: f64 = [1, 3, 5]
        .iter()
        .flat_map(|&r| j.row(r).iter().map(|x| x.abs()).collect::<Vec<_>>())
        .fold(0.0, f64::max);
    assert!(off < 1e-14, "out-of-plane Jacobian rows {off:e}");
    let mut jp = DMatrix::zeros(3, n);
    planar_rows(&j, &mut jp).unwrap();
    let w = Vector3::new(12.0, 300.0, -4.5);
    let lhs = jp.transpose() * w;
    let rhs = j.transpose() * spatial_wrench(&w);
    assert!((lhs - rhs).norm() < 1e-12);
    // J_C,i,u and J_C,i,l are the base and joint columns.
    let (ju, jl) = model.split_columns(&jp).unwrap();
    assert_eq!((ju.ncols(), jl.ncols()), (3, 6));
    assert_eq!(ju[(1, 1)], jp[(1, 1)]);
    assert_eq!(jl[(2, 0)], jp[(2, 3)]);
    // The base columns of a world-aligned Jacobian at r: v_x, v_z translate, omega_y gives
    // (r - p) x e_y in the plane.
    let r = s.frame_pose(id).unwrap().translation.vector;
    let p = Vector3::new(y[0], 0.0, y[1]);
    let expect = Vector3::y().cross(&(r - p));
    assert!((jp[(0, 2)] - expect.x).abs() < 1e-14 && (jp[(1, 2)] - expect.z).abs() < 1e-14);
    assert_eq!((jp[(0, 0)], jp[(1, 1)], jp[(2, 2)]), (1.0, 1.0, 1.0));
}

/// Independent forward kinematics over the URDF links, straight from urdf-rs.
fn link_poses(
    robot: &urdf_rs::Robot,
    base: Isometry3<f64>,
    q_of: &dyn Fn(&str) -> f64,
) -> Vec<(String, Isometry3<f64>)> {
    let children: Vec<_> = robot.joints.iter().map(|j| j.child.link.clone()).collect();
    let root = robot
        .links
        .iter()
        .find(|l| !children.contains(&l.name))
        .unwrap();
    let mut out = vec![(root.name.clone(), base)];
    let mut k = 0;
    while k < out.len() {
        let (parent, x) = out[k].clone();
        for j in robot.joints.iter().filter(|j| j.parent.link == parent) {
            let o = &j.origin;
            let origin = Isometry3::from_parts(
                Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
                UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
            );
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            let motion = match j.joint_type {
                urdf_rs::JointType::Fixed => Isometry3::identity(),
                urdf_rs::JointType::Prismatic => Isometry3::from_parts(
                    Translation3::from(a.normalize() * q_of(&j.name)),
                    UnitQuaternion::identity(),
                ),
                _ => Isometry3::rotation(a.normalize() * q_of(&j.name)),
            };
            out.push((j.child.link.clone(), x * origin * motion));
        }
        k += 1;
    }
    out
}

#[test]
fn mass_and_com_match_direct_sum_over_links() {
    let mut rng = rng(5);
    for (file, model) in [
        ("c_runner.urdf", c_runner()),
        ("humanoid_3d.urdf", humanoid()),
    ] {
        let robot = urdf_rs::read_from_string(&urdf_text(file)).unwrap();
        let mass: f64 = robot.links.iter().map(|l| l.inertial.mass.value).sum();
        assert!((model.total_mass() - mass).abs() < 1e-12, "{file}: mass");
        let y = random_y(&model, &mut rng);
        let s = state_at(&model, &y, &vec![0.0; model.n_dof()]);
        assert!((s.total_mass() - mass).abs() < 1e-12);
        let base = s
            .frame_pose(model.frame_id(&robot.links[0].name).unwrap())
            .unwrap();
        let nbc = model.n_config() - model.n_joints();
        let q_of = |name: &str| y[nbc + model.joint_index(name).unwrap()];
        let poses = link_poses(&robot, base, &q_of);
        let mut first_moment = Vector3::zeros();
        for (name, x) in &poses {
            let link = robot.links.iter().find(|l| &l.name == name).unwrap();
            let c = &link.inertial.origin.xyz;
            first_moment +=
                (x * nalgebra::Point3::new(c[0], c[1], c[2])).coords * link.inertial.mass.value;
            // Every link frame agrees with the independent kinematics.
            let mine = s.frame_pose(model.frame(name).unwrap()).unwrap();
            let err = (mine.translation.vector - x.translation.vector).norm()
                + mine.rotation.angle_to(&x.rotation);
            assert!(err < 1e-12, "{file}: frame {name} off by {err:e}");
        }
        let err = (s.com() - first_moment / mass).norm();
        assert!(err < 1e-12, "{file}: CoM off by {err:e}");
    }
    let c = c_runner();
    assert!((c.total_mass() - 31.0).abs() < 1e-12);
    assert!((humanoid().total_mass() - 53.6).abs() < 1e-12);
}

#[test]
fn sole_frames_sit_below_the_ankles_with_the_specified_support_polygon() {
    for (file, model, ankle) in [
        ("c_runner.urdf", c_runner(), "left_ankle"),
        ("humanoid_3d.urdf", humanoid(), "left_ankle_roll"),
    ] {
        let s = RobotState::new(&model);
        let sole = s.frame_pose(model.frame("left_sole").unwrap()).unwrap();
        let foot = s.frame_pose(model.frame("left_foot").unwrap()).unwrap();
        // Sole axes are world-aligned at the neutral pose (x forward, z normal), 0.06 m
        // below the ankle axis.
        assert!(sole.rotation.angle() < 1e-15, "{file}");
        let drop = foot.translation.vector - sole.translation.vector;
        assert!(
            (drop - Vector3::new(0.0, 0.0, 0.06)).norm() < 1e-12,
            "{file}: {ankle}"
        );
        // The foot box spans heel 0.05 behind to toe 0.15 in front of the sole origin and
        // its bottom face is the sole plane.
        let robot = urdf_rs::read_from_string(&urdf_text(file)).unwrap();
        let link = robot.links.iter().find(|l| l.name == "left_foot").unwrap();
        let col = &link.collision[0];
        let urdf_rs::Geometry::Box { size } = &col.geometry else {
            panic!("{file}: foot collision is a box")
        };
        let o = &col.origin.xyz;
        assert!((o[0] - size[0] / 2.0 + 0.05).abs() < 1e-12, "{file}: heel");
        assert!((o[0] + size[0] / 2.0 - 0.15).abs() < 1e-12, "{file}: toe");
        assert!(
            (o[2] - size[2] / 2.0 + 0.06).abs() < 1e-12,
            "{file}: sole plane"
        );
        assert!((size[1] / 2.0 - 0.05).abs() < 1e-12, "{file}: half width");
    }
}

#[test]
fn point_jacobian_and_acceleration_bias_match_finite_differences() {
    let eps = 1e-6;
    let mut rng = rng(6);
    let offset = Vector3::new(0.15, -0.02, 0.01);
    for Case {
        label,
        model,
        frames,
        ..
    } in cases()
    {
        let n = model.n_dof();
        let y = random_y(&model, &mut rng);
        let nu = random_nu(&model, &mut rng, 2.0);
        let s = state_at(&model, &y, &nu);
        let id = model.frame(frames[0]).unwrap();
        let mut jp = DMatrix::zeros(3, n);
        s.point_jacobian(id, &offset, &mut jp).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let at = |e: f64| {
                state_at(&model, &perturbed(&model, &y, k, e), &vec![0.0; n])
                    .point_position(id, &offset)
                    .unwrap()
            };
            let fd = (at(eps) - at(-eps)) / (2.0 * eps);
            worst = worst.max((jp.column(k) - fd).abs().max());
        }
        assert!(worst < 1e-7, "{label}: point Jacobian {worst:e}");
        let nu_v = DVector::from_column_slice(&nu);
        let err = (&jp * &nu_v - s.point_velocity(id, &offset).unwrap()).norm();
        assert!(err < 1e-12, "{label}: point velocity {err:e}");
        // J_dot nu along the motion y (+) nu t with constant nu.
        let twist_at = |e: f64| {
            let mut yy = vec![0.0; model.n_config()];
            model.integrate(&y, &nu, e, &mut yy).unwrap();
            let st = state_at(&model, &yy, &nu);
            let mut j = DMatrix::zeros(3, n);
            st.point_jacobian(id, &offset, &mut j).unwrap();
            let t = st.frame_velocity(id, JacobianFrame::World).unwrap();
            (&j * &nu_v, t.angular)
        };
        let ((vp, wp), (vm, wm)) = (twist_at(eps), twist_at(-eps));
        let bias = s.point_acceleration_bias(id, &offset).unwrap();
        let err = (bias.linear - (vp - vm) / (2.0 * eps))
            .norm()
            .max((bias.angular - (wp - wm) / (2.0 * eps)).norm());
        assert!(err < 1e-6, "{label}: J_dot nu {err:e}");
    }
}
