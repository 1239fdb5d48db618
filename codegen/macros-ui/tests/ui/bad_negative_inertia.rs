mpc_macros::controller!(mod robot = "../../../../mpc-spec/tests/data/bad_negative_inertia.json");

fn main() {}
