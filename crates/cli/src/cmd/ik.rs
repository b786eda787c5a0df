//! `hexaglide ik`: TCP poses `x y z a b c` (mm, degrees) on stdin → `q1 … q6` (mm, 9 decimals)
//! or `unreachable N` (N = the first arm that cannot reach) with the reason.

use std::process::ExitCode;

use kinematics::{IkError, Pose, Tool};

/// Arguments of `ik`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    kin: super::batch::KinArgs,
}

/// Runs `ik` on stdin/stdout.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let m = args.kin.machine.load()?;
    let tool = Tool::new(args.kin.tool_length);
    let stdin = std::io::stdin().lock();
    let stdout = std::io::BufWriter::new(std::io::stdout().lock());
    super::batch::run::<6>(stdin, stdout, "x y z a b c", |v| {
        let platform = Pose::from_mm_deg(v).tcp_to_platform(tool);
        match m.kinematics.ik(&platform) {
            Ok(sol) => super::batch::fixed9(sol.joints.as_slice()),
            Err(e @ IkError::Unreachable { arm, .. }) => format!("unreachable {arm} {e}"),
            Err(e) => format!("unreachable 0 {e}"),
        }
    })
}
