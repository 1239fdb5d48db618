//! Extrapolation of the CoM task over the MPC horizon (Sec. VI.C, VII.A).
//!
//! The unconstrained closed loop of the balancer is the error dynamics of eq. 9 per task
//! axis (x, z, pitch), with the Cartesian mass Lambda held constant, the Coriolis term
//! neglected and an optional constant external wrench w:
//!
//! ```text
//! Lambda e_ddot + D e_dot + K e = w
//! ```
//!
//! It is propagated exactly (matrix exponential of the affine system over one interval,
//! scaling and squaring with a fixed Taylor order: bounded, allocation-free work) from the
//! measured e(0), e_dot(0). The derivatives follow from the ODE itself:
//! e_ddot = (w - D e_dot - K e) / Lambda, e_dddot = -(D e_ddot + K e_dot) / Lambda. An axis
//! with Lambda <= 1e-9 (no inertia) holds its error (derivatives zero).

use crate::balancer::BalancerGains;

/// Predicted task errors and derivatives at stages 0..N.
#[derive(Debug, Clone)]
pub struct Extrapolation {
    dt: f64,
    pub e: Vec<[f64; 3]>,
    pub e_dot: Vec<[f64; 3]>,
    pub e_ddot: Vec<[f64; 3]>,
    pub e_dddot: Vec<[f64; 3]>,
}

const MIN_LAMBDA: f64 = 1e-9;

impl Extrapolation {
    /// Buffers for `steps` intervals of length `dt`.
    pub fn new(steps: usize, dt: f64) -> Self {
        let z = vec![[0.0; 3]; steps + 1];
        Self {
            dt,
            e: z.clone(),
            e_dot: z.clone(),
            e_ddot: z.clone(),
            e_dddot: z,
        }
    }

    pub fn steps(&self) -> usize {
        self.e.len() - 1
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Propagates e(0) = `e0`, e_dot(0) = `e_dot0` with the given Lambda, gains and w.
    pub fn run(
        &mut self,
        e0: &[f64; 3],
        e_dot0: &[f64; 3],
        Lambda: &[f64; 3],
        gains: &BalancerGains,
        w: &[f64; 3],
    ) {
        for a in 0..3 {
            let (L, K, D) = (Lambda[a], gains.K_com[a], gains.D_com[a]);
            let (mut x, mut v) = (e0[a], e_dot0[a]);
            if L <= MIN_LAMBDA || !L.is_finite() {
                for k in 0..self.e.len() {
                    self.e[k][a] = x;
                    self.e_dot[k][a] = 0.0;
                    self.e_ddot[k][a] = 0.0;
                    self.e_dddot[k][a] = 0.0;
                }
                continue;
            }
            let A = [[0.0, 1.0, 0.0], [-K / L, -D / L, w[a] / L], [0.0, 0.0, 0.0]];
            let Phi = expm3(&A, self.dt);
            for k in 0..self.e.len() {
                let acc = (w[a] - D * v - K * x) / L;
                self.e[k][a] = x;
                self.e_dot[k][a] = v;
                self.e_ddot[k][a] = acc;
                self.e_dddot[k][a] = -(D * acc + K * v) / L;
                let (xn, vn) = (
                    Phi[0][0] * x + Phi[0][1] * v + Phi[0][2],
                    Phi[1][0] * x + Phi[1][1] * v + Phi[1][2],
                );
                x = xn;
                v = vn;
            }
        }
    }
}

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// expm(A t) by scaling and squaring (|A t| / 2^s <= 1/2, at most 60 squarings) and an
/// order-16 Taylor series: relative error near machine precision for any finite input.
pub fn expm3(A: &M3, t: f64) -> M3 {
    let norm = A
        .iter()
        .map(|r| r.iter().map(|v| (v * t).abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && s < 60 {
        scale *= 0.5;
        s += 1;
    }
    let X: M3 = core::array::from_fn(|i| core::array::from_fn(|j| A[i][j] * t * scale));
    let mut E: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut term = E;
    for k in 1..=16 {
        term = mul(&term, &X);
        for i in 0..3 {
            for j in 0..3 {
                term[i][j] /= k as f64;
                E[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        E = mul(&E, &E);
    }
    E
}
