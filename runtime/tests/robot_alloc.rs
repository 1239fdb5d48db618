//! After construction, updating the state and every per-tick query allocates nothing.
use crate::alloc_counter;
use crate::robot_support;

use alloc_counter::allocations;
use mpc_runtime::robot::planar::planar_rows;
use mpc_runtime::robot::{JacobianFrame, RobotState};
use nalgebra::DMatrix;
use robot_support::*;

#[test]
fn per_tick_calls_allocate_nothing() {
    for Case {
        label,
        model,
        frames,
        ..
    } in cases()
    {
        let n = model.n_dof();
        let mut rng = rng(31);
        let y = random_y(&model, &mut rng);
        let nu = random_nu(&model, &mut rng, 1.0);
        let a = random_nu(&model, &mut rng, 1.0);
        let mut s = RobotState::new(&model);
        let sole = model.frame(frames[0]).unwrap();
        let mut j = DMatrix::zeros(6, n);
        let mut jp = DMatrix::zeros(3, n);
        let mut jc = DMatrix::zeros(3, n);
        let mut nu_dot = vec![0.0; n];
        let mut y_next = vec![0.0; model.n_config()];
        let mut y_dot = vec![0.0; model.n_config()];
        let tau = vec![0.0; n];

        // The counter sees allocations of this thread.
        let probe = allocations();
        let v: Vec<f64> = std::hint::black_box(vec![1.0; 8]);
        assert!(allocations() > probe && v.len() == 8);

        let before = allocations();
        let mut checksum = 0.0;
        for _ in 0..3 {
            s.update(&y, &nu).unwrap();
            s.frame_jacobian(sole, JacobianFrame::World, &mut j)
                .unwrap();
            s.frame_jacobian(sole, JacobianFrame::Local, &mut j)
                .unwrap();
            planar_rows(&j, &mut jp).unwrap();
            let (ju, jl) = model.split_columns(&j).unwrap();
            checksum += ju.sum() + jl.sum();
            s.com_jacobian(&mut jc).unwrap();
            let heel = nalgebra::Vector3::new(-0.05, 0.0, 0.0);
            s.point_jacobian(sole, &heel, &mut jc).unwrap();
            checksum += s.point_position(sole, &heel).unwrap().x;
            checksum += s.point_velocity(sole, &heel).unwrap().x;
            checksum += s.point_acceleration_bias(sole, &heel).unwrap().linear.z;
            checksum += s.com().x + s.com_velocity().z + s.total_mass();
            checksum += s.frame_pose(sole).unwrap().translation.vector.z;
            checksum += s
                .frame_velocity(sole, JacobianFrame::World)
                .unwrap()
                .linear
                .x;
            checksum += s.mass_matrix()[(0, 0)] + s.bias_forces()[0] + s.gravity_forces()[0];
            checksum += s.inverse_dynamics(&a).unwrap()[0];
            s.forward_dynamics(&tau, &mut nu_dot).unwrap();
            model.integrate(&y, &nu, 1e-3, &mut y_next).unwrap();
            model.configuration_rate(&y, &nu, &mut y_dot).unwrap();
            checksum += s.kinetic_energy() + s.potential_energy() + nu_dot[0] + y_next[0];
            // Error paths allocate nothing either.
            assert!(s.update(&y[1..], &nu).is_err());
        }
        let count = allocations() - before;
        assert!(checksum.is_finite());
        assert_eq!(
            count, 0,
            "{label}: {count} allocations in the per-tick path"
        );
    }
}
