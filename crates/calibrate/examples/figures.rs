//! Prints the calibration figures of issue 8 (set-up of notes-mechanism.md §7.3: ±0.5 mm on
//! every parameter, 10 µm instrument noise per coordinate, 1 µm encoders, 60 fit poses, 200
//! validation poses in the working box): per model and pose choice (random in the working box,
//! or planned by `calibrate::plan`), over seeds 1–4, the validation TCP error before/after,
//! the identifiable count, O1 and LM evaluations.
//! `cargo run -p calibrate --release --example figures`.

use calibrate::simulate::{PosesWithTools, SimOptions, simulate, truth_errors};
use calibrate::{Frame, Model, PlanOptions, fit, plan};
use kinematics::Hexaglide;

fn main() {
    let base = Hexaglide::default_machine();
    let cases = [
        (
            "full pose",
            Model::Pose,
            Frame::Machine,
            vec![0.0],
            0,
            false,
        ),
        (
            "position",
            Model::Position,
            Frame::Instrument,
            vec![0.0],
            0,
            true,
        ),
        (
            "position, tools 0 + 200 mm",
            Model::Position,
            Frame::Instrument,
            vec![0.0, 200.0],
            0,
            true,
        ),
        (
            "constraint, 6 cups × 10",
            Model::Constraint,
            Frame::Machine,
            vec![100.0],
            6,
            true,
        ),
        (
            "constraint, 12 cups × 10",
            Model::Constraint,
            Frame::Machine,
            vec![100.0],
            12,
            true,
        ),
        (
            "constraint, 3 planes × 30",
            Model::Constraint,
            Frame::Machine,
            vec![100.0],
            0,
            true,
        ),
    ];
    for (name, model, frame, tools, cups, align) in cases {
        let planned = (model != Model::Constraint).then(|| {
            plan(
                &base,
                &PlanOptions {
                    model,
                    frame,
                    poses: 60,
                    candidates: 2000,
                    tools: tools.clone(),
                    seed: 4,
                    ..PlanOptions::default()
                },
            )
            .expect("plan")
        });
        let choices: Vec<(&str, Option<PosesWithTools>)> = match &planned {
            Some(p) => vec![("random", None), ("planned", Some(p.poses.clone()))],
            None => vec![("random", None)],
        };
        for (choice, poses) in choices {
            let (mut before, mut after, mut down) = ((0.0, 0.0f64), (0.0, 0.0f64), (0.0, 0.0f64));
            let (mut evals, mut o1, mut ident) = (Vec::new(), 0.0, 0);
            for seed in 1..=4u64 {
                let opt = SimOptions {
                    model,
                    frame,
                    poses: match (model, cups) {
                        (Model::Constraint, 0) => 90,
                        (Model::Constraint, c) => 10 * c,
                        _ => 60,
                    },
                    validation: 200,
                    tools: tools.clone(),
                    cups,
                    planes: if cups == 0 { 3 } else { 0 },
                    planned: poses.clone(),
                    seed,
                    ..SimOptions::default()
                };
                let sim = simulate(&base, &opt).expect("simulation");
                let f = fit(&base, &sim.fit, frame).expect("fit");
                let b =
                    truth_errors(&sim.truth, &base, &sim.validation_poses, 200.0, align).unwrap();
                let a = truth_errors(&sim.truth, &f.machine, &sim.validation_poses, 200.0, align)
                    .unwrap();
                before = (before.0 + b.tcp.0 / 4.0, before.1.max(b.tcp.1));
                after = (after.0 + a.tcp.0 / 4.0, after.1.max(a.tcp.1));
                down = (down.0 + a.down.0 / 4.0, down.1.max(a.down.1));
                evals.push(f.evaluations);
                o1 += f.identifiability.o1 / 4.0;
                ident = f.identifiability.all_free.2;
            }
            println!(
                "{name}, {choice} poses: {ident} identifiable, O1 {o1:.4}, LM evaluations {evals:?}; \
                 validation TCP mean/max {:.1}/{:.1} → {:.1}/{:.1} µm; 200 mm down the tool \
                 {:.1}/{:.1} µm (mean of 4 seeds / max over them)",
                before.0 * 1e3,
                before.1 * 1e3,
                after.0 * 1e3,
                after.1 * 1e3,
                down.0 * 1e3,
                down.1 * 1e3
            );
        }
    }
}
