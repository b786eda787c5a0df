//! Prints the calibration figures of issue 8 (notes-mechanism.md §7.3 set-up): validation TCP
//! errors before/after per model, ranks, LM evaluations. `cargo run -p calibrate --release
//! --example figures [seed]`.

use calibrate::simulate::{SimOptions, simulate, truth_errors};
use calibrate::{Frame, Model, fit};
use kinematics::Hexaglide;

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let base = Hexaglide::default_machine();
    let cases = [
        (
            "full pose, machine frame",
            Model::Pose,
            Frame::Machine,
            vec![0.0],
            0,
            false,
        ),
        (
            "position, instrument frame",
            Model::Position,
            Frame::Instrument,
            vec![0.0],
            0,
            true,
        ),
        (
            "position, two tool lengths",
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
        let opt = SimOptions {
            model,
            frame,
            poses: match (model, cups) {
                (Model::Constraint, 0) => 90,
                (Model::Constraint, c) => 10 * c,
                _ => 60,
            },
            validation: 200,
            tools,
            cups,
            planes: if cups == 0 { 3 } else { 0 },
            seed,
            ..SimOptions::default()
        };
        let sim = match simulate(&base, &opt) {
            Ok(s) => s,
            Err(e) => {
                println!("{name}: simulation failed: {e}");
                continue;
            }
        };
        let f = match fit(&base, &sim.fit, frame) {
            Ok(f) => f,
            Err(e) => {
                println!("{name}: {e}");
                continue;
            }
        };
        let b = truth_errors(&sim.truth, &base, &sim.validation_poses, 200.0, align).unwrap();
        let a = truth_errors(&sim.truth, &f.machine, &sim.validation_poses, 200.0, align).unwrap();
        let id = &f.identifiability;
        println!(
            "{name}: identifiable {} (rank {}/{}), O1 {:.4}, cond {:.2e}, worst direction ±{:.2} mm; fit residual rms {:.1} µm; \
             {} LM evaluations; validation TCP mean/max {:.1}/{:.1} → {:.1}/{:.1} µm; \
             200 mm down the tool {:.1}/{:.1} µm",
            id.all_free.2,
            id.rank,
            id.unknowns,
            id.o1,
            id.condition,
            0.010 / id.singular_values.last().copied().unwrap_or(0.0),
            f.after.rms() * 1e3,
            f.evaluations,
            b.tcp.0 * 1e3,
            b.tcp.1 * 1e3,
            a.tcp.0 * 1e3,
            a.tcp.1 * 1e3,
            a.down.0 * 1e3,
            a.down.1 * 1e3,
        );
    }
}
