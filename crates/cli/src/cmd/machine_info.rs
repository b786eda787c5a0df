//! `hexaglide machine`: validates a machine file and prints what it implies: home joints,
//! conditioning and assembly mode at home, and the source paper's frame conventions.

use std::process::ExitCode;

use kinematics::Arm;

use crate::machine_arg::MachineArg;

/// Arguments of `machine`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    machine: MachineArg,
}

/// Prints the summary.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let m = args.machine.load()?;
    let k = &m.kinematics;
    let home = k.home_pose();
    let sol = k.ik(&home).map_err(|e| miette::miette!("{e}"))?;
    let jac = k.jacobians(&home).map_err(|e| miette::miette!("{e}"))?;
    println!("machine {} ({}): valid", m.name, m.file);
    println!("home pose     {}", super::batch::fixed9(&home.to_mm_deg()));
    println!(
        "home joints   {}",
        super::batch::fixed9(sol.joints.as_slice())
    );
    let margins = sol.margins(k);
    let margins: Vec<String> = Arm::ALL
        .iter()
        .map(|a| format!("{}:{:.3}", a, margins[a.index()]))
        .collect();
    println!(
        "type-I margin {} (min {})",
        margins.join(" "),
        k.limits().min_margin
    );
    println!(
        "kappa at home {:.3} (limit {}); sign(det J_x) {:+}",
        jac.condition(k.limits().condition_length),
        k.limits().max_condition,
        k.home_det_sign()
    );
    println!("frame conventions of the source paper (information only):");
    for c in m.frame_conventions() {
        println!(
            "  {:<16} {:<5} {}",
            c.name,
            if c.holds { "holds" } else { "no" },
            c.detail
        );
    }
    Ok(ExitCode::SUCCESS)
}
