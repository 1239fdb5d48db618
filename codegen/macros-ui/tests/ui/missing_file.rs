mpc_macros::controller!(pub mod robot = "specs/does_not_exist.json");

fn main() {}
