mpc_macros::controller!(mod robot = "../../../../mpc-spec/tests/data/bad_missing_joint.json");

fn main() {}
