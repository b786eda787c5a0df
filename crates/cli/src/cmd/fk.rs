//! `hexaglide fk`: slider positions `q1 … q6` (mm) on stdin → TCP pose `x y z a b c` (mm,
//! degrees in [−180, 180), 9 decimals), each solved cold from the home pose, or `error …`.

use std::process::ExitCode;

use kinematics::{Joints, Tool};

use crate::machine_arg::MachineArg;

/// Arguments of `fk`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    machine: MachineArg,
    /// Tool length (mm) along the platform's −z: output poses are tool-tip poses.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    tool_length: f64,
}

/// Runs `fk` on stdin/stdout.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let m = args.machine.load()?;
    let tool = Tool::new(args.tool_length);
    let home = m.kinematics.home_pose();
    let stdin = std::io::stdin().lock();
    let stdout = std::io::BufWriter::new(std::io::stdout().lock());
    super::batch::run::<6>(stdin, stdout, "q1 q2 q3 q4 q5 q6", |q| {
        match m.kinematics.fk(&Joints::from(q), &home) {
            Ok(sol) => super::batch::fixed9(&sol.pose.platform_to_tcp(tool).to_mm_deg()),
            Err(e) => format!("error {e}"),
        }
    })
}
