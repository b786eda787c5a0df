//! One module per subcommand; each exposes `Args` (clap) and `run`.

mod batch;
pub mod calibrate;
pub mod canon;
pub mod check;
pub mod convert;
pub mod fk;
pub mod ik;
pub mod machine_info;
pub mod mcu_sim;
pub mod plan;
pub mod results;
pub mod run;
pub mod serve;
