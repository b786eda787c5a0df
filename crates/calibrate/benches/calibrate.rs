//! Speed goal of issue 8: a fit of 100 poses in ≤ 1 s. The campaigns are simulated once,
//! outside the timed loop; each iteration is a whole `fit` (identifiability SVDs, start
//! values, Levenberg–Marquardt, covariance, residual figures).

use calibrate::simulate::{SimOptions, simulate};
use calibrate::{Frame, Model, fit};
use criterion::{Criterion, criterion_group, criterion_main};
use kinematics::Hexaglide;

fn bench(c: &mut Criterion) {
    let base = Hexaglide::default_machine();
    let mut g = c.benchmark_group("fit_100_poses");
    g.sample_size(10);
    for (name, model, frame, tools) in [
        ("pose", Model::Pose, Frame::Machine, vec![0.0]),
        ("position", Model::Position, Frame::Instrument, vec![0.0]),
        (
            "position_two_tools",
            Model::Position,
            Frame::Instrument,
            vec![0.0, 200.0],
        ),
    ] {
        let sim = simulate(
            &base,
            &SimOptions {
                model,
                frame,
                poses: 100,
                validation: 1,
                tools,
                seed: 8,
                ..SimOptions::default()
            },
        )
        .expect("simulation");
        g.bench_function(name, |b| {
            b.iter(|| fit(&base, &sim.fit, frame).expect("fit").evaluations)
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
