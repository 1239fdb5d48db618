mpc_macros::controller!(mod robot = "../../../../mpc-spec/tests/data/bad_syntax.json");

fn main() {}
