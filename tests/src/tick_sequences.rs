//! The instances the tick bench (`benches/tick.rs`) and `examples/tick_loop.rs` time:
//! [`SEQUENCES`] random instances of `mpc_spec::random::seeded_params` (seed [`SEED`]), each
//! followed by [`TICKS`] control ticks of `next_tick`, for every committed generated solver.

use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_runtime::mpc::PredictiveSolver;
use mpc_spec::Spec;
use mpc_spec::params::TickParams;
use mpc_spec::random::{InstanceOptions, seeded_params};

/// Random starting instances per spec.
pub const SEQUENCES: usize = 4;
/// Warm ticks after each starting instance.
pub const TICKS: usize = 8;
/// Seed of the instance family.
pub const SEED: u64 = 2024;
/// Control period between two ticks of a sequence, s (the `equivalence` harness's).
pub const CONTROL_DT: f64 = 1e-3;

/// A committed generated solver, with access to its fixed-size parameter struct.
pub trait Generated: PredictiveSolver + 'static {
    type Params: Clone;
    fn boxed() -> Box<Self>;
    fn fixed_params(&mut self) -> &mut Self::Params;
}

macro_rules! generated {
    ($($module:ident),*) => {$(
        impl Generated for mpc_generated::$module::Solver {
            type Params = mpc_generated::$module::Params;
            fn boxed() -> Box<Self> {
                Box::new(mpc_generated::$module::Solver::new().expect("solver"))
            }
            fn fixed_params(&mut self) -> &mut Self::Params {
                &mut self.params
            }
        }
    )*};
}

generated!(c_runner_sea, c_runner_vea, humanoid_3d);

/// One tick sequence: the dynamic instances (the starting one, then [`TICKS`] ticks) and the
/// same as the solver's fixed parameters.
#[derive(Debug)]
pub struct Sequence<P> {
    pub ticks: Vec<TickParams>,
    pub fixed: Vec<P>,
}

/// The [`SEQUENCES`] sequences of `spec`, whose sizes must be `solver`'s.
pub fn sequences<S: Generated>(spec: &Spec, solver: &mut S) -> Vec<Sequence<S::Params>> {
    (0..SEQUENCES)
        .map(|index| {
            let mut ticks = vec![seeded_params(
                spec,
                SEED,
                index as u64,
                &InstanceOptions::default(),
            )];
            for _ in 0..TICKS {
                let next = next_tick(ticks.last().expect("non-empty"), CONTROL_DT);
                ticks.push(next);
            }
            let fixed = ticks
                .iter()
                .map(|p| {
                    assert!(load_params(solver, p), "parameter sizes match the solver");
                    solver.fixed_params().clone()
                })
                .collect();
            Sequence { ticks, fixed }
        })
        .collect()
}
