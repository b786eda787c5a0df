//! One module per subcommand; each exposes `Args` (clap) and `run`.

mod batch;
pub mod canon;
pub mod fk;
pub mod ik;
pub mod machine_info;
