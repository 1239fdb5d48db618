//! A recording mock of a generated MPC solver (Sec. VI) for the controller tests.

use super::NJ;
use mpc_runtime::mpc::{ContactMode, MpcDims, MpcReport, MpcStatus, ParamsMut, PredictiveSolver};

/// Horizon steps of the mock (the C-Runner specs' N).
pub const N: usize = 10;

/// Records the parameters; returns scripted statuses and a recognizable torque reference
/// (stage k of the plan of solve number s: tau_d = 10 s + k + 0.1 j).
#[derive(Debug)]
pub struct Mock {
    pub p: [Vec<f64>; 13],
    pub modes: Vec<ContactMode>,
    statuses: Vec<MpcStatus>,
    pub solves: usize,
    pub resets: usize,
    tau: [Vec<f64>; 3],
    x: Vec<f64>,
}

impl Mock {
    pub fn new(statuses: Vec<MpcStatus>) -> Self {
        let (n, td) = (NJ, 9);
        let sizes = [
            n,
            n,
            (N + 1) * n,
            (N + 1) * n,
            (N + 1) * n,
            (N + 1) * n,
            18,
            18,
            N * td,
            N * td,
            N * td,
            n,
            3 * n,
        ];
        Self {
            p: sizes.map(|s| vec![f64::NAN; s]),
            modes: vec![ContactMode::Balancing; N * 2],
            statuses,
            solves: 0,
            resets: 0,
            tau: core::array::from_fn(|_| vec![0.0; (N + 1) * n]),
            x: vec![0.0; N * n],
        }
    }
    pub fn plan_tau_d(solve: usize, k: usize, j: usize) -> f64 {
        10.0 * solve as f64 + k as f64 + 0.1 * j as f64
    }
}

impl PredictiveSolver for Mock {
    fn dims(&self) -> MpcDims {
        MpcDims {
            joints: NJ,
            contacts: 2,
            wrench_dim: 3,
            base_dofs: 3,
            steps: N,
            variables: N * NJ,
            rows: N * 22,
        }
    }
    fn params_mut(&mut self) -> ParamsMut<'_> {
        let [
            theta,
            theta_dot,
            q,
            q_dot,
            q_ddot,
            q_dddot,
            J_u,
            J_l,
            w,
            wd,
            wdd,
            tau_prev,
            J_xl,
        ] = &mut self.p;
        ParamsMut {
            theta,
            theta_dot,
            q,
            q_dot,
            q_ddot,
            q_dddot,
            J_u,
            J_l,
            J_xl,
            w_task: w,
            w_task_dot: wd,
            w_task_ddot: wdd,
            modes: &mut self.modes,
            tau_prev,
        }
    }
    fn solve(&mut self) -> MpcReport {
        self.solves += 1;
        for k in 0..=N {
            for j in 0..NJ {
                self.tau[0][k * NJ + j] = Self::plan_tau_d(self.solves, k, j);
                self.tau[1][k * NJ + j] = 3.0 * k as f64 - j as f64;
                self.tau[2][k * NJ + j] = 50.0 + j as f64;
            }
        }
        MpcReport {
            status: self
                .statuses
                .get(self.solves - 1)
                .copied()
                .unwrap_or(MpcStatus::Solved),
            iterations: 7,
        }
    }
    fn reset_warm_start(&mut self) {
        self.resets += 1;
    }
    fn solution(&self) -> &[f64] {
        &self.x
    }
    fn states(&self) -> &[f64] {
        &self.x
    }
    fn torque_reference(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.tau[0], &self.tau[1], &self.tau[2])
    }
    fn objective(&self) -> f64 {
        0.0
    }
}
