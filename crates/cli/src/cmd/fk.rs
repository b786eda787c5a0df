//! `hexaglide fk`: slider positions `q1 … q6` (mm) on stdin → TCP pose `x y z a b c` (mm,
//! degrees in [−180, 180), 9 decimals), each solved cold from the home pose, or `error …`.

use std::process::ExitCode;

use kinematics::{Joints, Tool};

/// Arguments of `fk`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    kin: super::batch::KinArgs,
}

/// Runs `fk` on stdin/stdout.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let m = args.kin.machine.load()?;
    let tool = Tool::new(args.kin.tool_length);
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
