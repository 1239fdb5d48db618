mpc_macros::controller!(mod robot = "../../../../mpc-spec/tests/data/bad_unknown_field.json");

fn main() {}
