mpc_macros::controller!(pub mod robot "specs/c_runner_sea.json");

fn main() {}
