mpc_macros::controller!(mod robot = "../../../../mpc-spec/tests/data/bad_weight_length.json");

fn main() {}
