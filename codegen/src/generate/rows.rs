//! The contact rows of eq. 3 as lo <= c' W_C,i <= hi, taken from the formulation so that the
//! generated solver and the reference cannot disagree on them.

use mpc_spec::Spec;
use mpc_spec::formulation::contact_wrench_rows;

/// One contact row.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRow {
    pub coef: Vec<f64>,
    pub lo: f64,
    pub hi: f64,
}

/// Rows of contact `i`: normal force, friction, centre of pressure.
pub fn contact_row_table(spec: &Spec, i: usize) -> Vec<ContactRow> {
    let (G, lo, hi) = contact_wrench_rows(spec, i);
    (0..G.nrows())
        .map(|r| ContactRow {
            coef: G.row(r).iter().copied().collect(),
            lo: lo[r],
            hi: hi[r],
        })
        .collect()
}
