//! The 1 kHz log of one scenario run and the figures of merit of Sec. VII.B computed from it.

use super::{Distribution, NJ};

/// One controller tick. Wrenches are planar (f_x, f_z, m_y) per contact, left then right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Desired contact wrenches W_C (sole axes): the QP's solution, or for the MPC the
    /// wrenches behind its stage-0 tau_d (eq. 10 solved for W_C).
    pub w_d: [f64; 6],
    /// MPC only (else = `w_d`): the wrenches behind the plan's tau_d at stage 1 and at
    /// stage N (one horizon interval and the whole horizon ahead).
    pub w_plan1: [f64; 6],
    pub w_plan_end: [f64; 6],
    /// Base rows of W_T (eq. 8, CoM coordinates x_c, z_c, pitch) and the base wrench
    /// sum_i J_C,i,u^T W_C,i produced by `w_d` and by `w_plan1`.
    pub base_task: [f64; 3],
    pub base_d: [f64; 3],
    pub base_plan1: [f64; 3],
    /// MPC only: sum of |slack| of its soft constraint rows (0: none violated).
    pub mpc_slack_sum: f64,
    /// True ground wrenches of the plant (world axes, at the sole frame).
    pub w_true: [f64; 6],
    /// Desired joint torque tau_d (the QP's eq. 11 output before the reference filter, the
    /// MPC's stage-0 tau_d), the reference ES-pi tracked (the QP's filtered tau_d; for the
    /// MPC equal to tau_d) and the realized spring torque tau (eq. 5), N m.
    pub tau_d: [f64; NJ],
    pub tau_ref: [f64; NJ],
    pub tau: [f64; NJ],
    /// tau_d extrapolated one tick ahead with its derivatives (what tau should reach at
    /// the next tick).
    pub tau_d_next: [f64; NJ],
    /// Commanded motor torque.
    pub tau_m: [f64; NJ],
    /// Measured motor velocity.
    pub theta_dot: [f64; NJ],
    /// CoM (x, z) and its goal.
    pub com: [f64; 2],
    pub com_goal: [f64; 2],
    /// Pelvis (x, z, pitch).
    pub base: [f64; 3],
    /// Sole poses (x, z, pitch).
    pub left_sole: [f64; 3],
    pub right_sole: [f64; 3],
    pub right_goal_z: f64,
    /// tau_m clipped at tau_m,max or |theta_dot| above its bound (eq. 7).
    pub limit_violation: bool,
    /// The distribution fell back (or did not run).
    pub fallback: bool,
    pub tick_error: bool,
    /// Duration of `Controller::tick`, s.
    pub tick_s: f64,
}

/// Every tick of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    pub distribution: Distribution,
    /// m g of the simulated robot, N.
    pub weight: f64,
    /// Time the right contact is disabled for this distribution.
    pub release: f64,
    pub dt: f64,
    pub samples: Vec<Sample>,
    pub fell: bool,
    pub plant_error: Option<String>,
}

/// Index of f_z of contact `i` in a wrench array.
const fn fz(i: usize) -> usize {
    3 * i + 1
}

impl Log {
    pub(super) fn new(
        distribution: Distribution,
        weight: f64,
        release: f64,
        dt: f64,
        n: usize,
    ) -> Self {
        Self {
            distribution,
            weight,
            release,
            dt,
            samples: Vec::with_capacity(n),
            fell: false,
            plant_error: None,
        }
    }

    pub(super) fn push(&mut self, s: Sample) {
        self.samples.push(s);
    }

    /// Largest |change| of contact `i`'s desired normal force between two ticks, and the
    /// time of the later tick.
    pub fn normal_force_step(&self, i: usize) -> (f64, f64) {
        self.normal_force_step_in(i, f64::NEG_INFINITY, f64::INFINITY)
    }

    /// [`Self::normal_force_step`] over the ticks with t0 <= t <= t1 (the later tick).
    pub fn normal_force_step_in(&self, i: usize, t0: f64, t1: f64) -> (f64, f64) {
        self.samples
            .windows(2)
            .filter(|w| w[1].t >= t0 && w[1].t <= t1)
            .map(|w| ((w[1].w_d[fz(i)] - w[0].w_d[fz(i)]).abs(), w[1].t))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// The sample at time `t` (the last one at or before it).
    pub fn at(&self, t: f64) -> Option<&Sample> {
        self.samples
            .iter()
            .take_while(|s| s.t <= t + 0.5 * self.dt)
            .last()
    }

    /// Desired normal force of contact `i` at time `t`.
    pub fn desired_normal_force(&self, i: usize, t: f64) -> Option<f64> {
        self.at(t).map(|s| s.w_d[fz(i)])
    }

    /// Normal force of contact `i` in the plant (the ground's springs) at time `t`.
    pub fn true_normal_force(&self, i: usize, t: f64) -> Option<f64> {
        self.at(t).map(|s| s.w_true[fz(i)])
    }

    /// Ticks with a limit violation (see [`Sample::limit_violation`]).
    pub fn limit_violations(&self) -> usize {
        self.samples.iter().filter(|s| s.limit_violation).count()
    }

    /// Ticks whose distribution fell back or whose tick failed.
    pub fn fallbacks(&self) -> usize {
        self.samples
            .iter()
            .filter(|s| s.fallback || s.tick_error)
            .count()
    }

    /// RMS over all ticks and joints of tau(t_k+1) - tau_d,k(t_k+1): the realized spring
    /// torque one tick later against what the distribution asked for
    /// ([`Sample::tau_d_next`]: the QP's tau_d, the MPC's stage-0 reference extrapolated
    /// over the tick), N m. (tau - tau_d at the same tick is zero by construction for the
    /// MPC, whose stage-0 tau_d is the measured torque.)
    pub fn torque_tracking_rms(&self) -> f64 {
        let n = (self.samples.len().saturating_sub(1) * NJ).max(1) as f64;
        let sum: f64 = self
            .samples
            .windows(2)
            .flat_map(|w| {
                w[1].tau
                    .iter()
                    .zip(&w[0].tau_d_next)
                    .map(|(a, b)| (a - b) * (a - b))
            })
            .sum();
        (sum / n).sqrt()
    }

    /// Quantile `p` (0..1) of the tick durations, s.
    pub fn tick_quantile(&self, p: f64) -> f64 {
        let mut v: Vec<f64> = self.samples.iter().map(|s| s.tick_s).collect();
        if v.is_empty() {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        let k = ((v.len() - 1) as f64 * p.clamp(0.0, 1.0)).round() as usize;
        v[k]
    }

    /// Simulated time covered, s.
    pub fn duration(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t + self.dt)
    }
}
