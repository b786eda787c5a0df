//! Full-pose model: validation TCP error against angle noise and pose choice (planned vs
//! random). `cargo run -p calibrate --release --example pose_study`.

use calibrate::simulate::{SimOptions, simulate, truth_errors};
use calibrate::{Frame, Model, PlanOptions, fit, plan};
use kinematics::Hexaglide;

fn main() {
    let base = Hexaglide::default_machine();
    {
        let opt = SimOptions {
            model: Model::Constraint,
            frame: Frame::Machine,
            poses: 80,
            validation: 1,
            cups: 0,
            planes: 1,
            seed: 5,
            ..SimOptions::default()
        };
        let sim = simulate(&base, &opt).unwrap();
        match fit(&base, &sim.fit, Frame::Machine) {
            Ok(f) => println!("one plane: fitted?! {}", f.identifiability.summary()),
            Err(e) => println!("one plane: {e}"),
        }
    }
    for env in [
        calibrate::simulate::Envelope {
            bounds: [(-300.0, 300.0), (-300.0, 350.0), (-800.0, -320.0)],
            tilt: kinematics::units::rad(20.0),
        },
        calibrate::simulate::Envelope {
            bounds: [(-250.0, 250.0), (-170.0, 230.0), (-680.0, -380.0)],
            tilt: kinematics::units::rad(20.0),
        },
    ] {
        let planned = plan(
            &base,
            &PlanOptions {
                model: Model::Pose,
                frame: Frame::Machine,
                poses: 60,
                candidates: 2000,
                envelope: env,
                seed: 4,
                ..PlanOptions::default()
            },
        )
        .expect("plan");
        println!(
            "planned O1 {:.4}, random O1 {:.4}",
            planned.identifiability.o1, planned.random_o1
        );
        for lever in [200.0] {
            for poses in [None, Some(planned.poses.clone())] {
                let mut worst: f64 = 0.0;
                let mut mean = 0.0;
                for seed in 1..=4 {
                    let opt = SimOptions {
                        model: Model::Pose,
                        frame: Frame::Machine,
                        poses: 60,
                        validation: 200,
                        angle_noise: Some(0.010 / lever),
                        planned: poses.clone(),
                        seed,
                        ..SimOptions::default()
                    };
                    let sim = simulate(&base, &opt).unwrap();
                    let f = fit(&base, &sim.fit, Frame::Machine).unwrap();
                    let a =
                        truth_errors(&sim.truth, &f.machine, &sim.validation_poses, 200.0, false)
                            .unwrap();
                    worst = worst.max(a.tcp.1);
                    mean += a.tcp.0 / 4.0;
                }
                println!(
                    "lever {lever} mm, {}: mean {:.1} µm, worst max over 4 seeds {:.1} µm",
                    if poses.is_some() { "planned" } else { "random" },
                    mean * 1e3,
                    worst * 1e3
                );
            }
        }
    }
}
