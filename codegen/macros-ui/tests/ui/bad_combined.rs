mpc_macros::controller!(mod robot = "../../../../mpc-spec/tests/data/bad_combined.json");

fn main() {}
