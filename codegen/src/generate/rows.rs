//! The contact rows of eq. 3 as lo <= c' W_C,i <= hi, in the order of docs/formulation.md.

use mpc_spec::{Contact, Spec};

/// One contact row.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRow {
    pub coef: Vec<f64>,
    pub lo: f64,
    pub hi: f64,
}

/// Rows of one contact: normal force, friction, centre of pressure.
pub fn contact_row_table(spec: &Spec, contact: &Contact) -> Vec<ContactRow> {
    let mu = contact.friction;
    let (heel, toe) = (contact.cop.heel, contact.cop.toe);
    let row = |coef: Vec<f64>, lo: f64, hi: f64| ContactRow { coef, lo, hi };
    let inf = f64::INFINITY;
    if spec.wrench_dim == 3 {
        // (f_x, f_z, m_y)
        vec![
            row(
                vec![0.0, 1.0, 0.0],
                contact.normal_force_min,
                contact.normal_force_max,
            ),
            row(vec![1.0, -mu, 0.0], -inf, 0.0),
            row(vec![-1.0, -mu, 0.0], -inf, 0.0),
            row(vec![0.0, -toe, -1.0], -inf, 0.0),
            row(vec![0.0, -heel, 1.0], -inf, 0.0),
        ]
    } else {
        // (f_x, f_y, f_z, m_x, m_y, m_z); inscribed friction pyramid mu / sqrt(2).
        let m = mu / std::f64::consts::SQRT_2;
        let side = contact.cop.side.unwrap_or(0.0);
        vec![
            row(
                vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                contact.normal_force_min,
                contact.normal_force_max,
            ),
            row(vec![1.0, 0.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            row(vec![-1.0, 0.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            row(vec![0.0, 1.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            row(vec![0.0, -1.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            row(vec![0.0, 0.0, -toe, 0.0, -1.0, 0.0], -inf, 0.0),
            row(vec![0.0, 0.0, -heel, 0.0, 1.0, 0.0], -inf, 0.0),
            row(vec![0.0, 0.0, -side, 1.0, 0.0, 0.0], -inf, 0.0),
            row(vec![0.0, 0.0, -side, -1.0, 0.0, 0.0], -inf, 0.0),
        ]
    }
}
