//! IK per pose, Jacobians, warm FK (previous pose 1 µm / 1 µrad away, as in a servo loop) and
//! cold FK (home → random envelope pose). Mean iterations are printed beside the timings.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinematics::{Hexaglide, Joints, Kinematics, Pose};
use nalgebra::Vector6;
use rand::{Rng, SeedableRng};

fn poses(n: usize, seed: u64) -> Vec<Pose> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            Pose::from_mm_deg([
                rng.random_range(-250.0..=250.0),
                rng.random_range(-170.0..=230.0),
                rng.random_range(-680.0..=-380.0),
                rng.random_range(-20.0..=20.0),
                rng.random_range(-20.0..=20.0),
                rng.random_range(-20.0..=20.0),
            ])
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let m = Hexaglide::default_machine();
    let ps = poses(1024, 11);
    let qs: Vec<Joints> = ps.iter().map(|p| m.ik(p).unwrap().joints).collect();
    let prev: Vec<Pose> = ps
        .iter()
        .map(|p| {
            Pose::from_vector(&(p.to_vector() + Vector6::new(1e-3, -1e-3, 1e-3, 1e-6, -1e-6, 1e-6)))
        })
        .collect();

    let mut i = 0;
    c.bench_function("ik (6 legs)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(m.ik(black_box(&ps[i])).unwrap())
        })
    });
    c.bench_function("jacobian dq/dchi", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(m.pose_jacobian(black_box(&ps[i])).unwrap())
        })
    });
    c.bench_function("fk warm (1 um / 1 urad)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(m.fk(black_box(&qs[i]), black_box(&prev[i])).unwrap())
        })
    });
    let home = m.home_pose();
    c.bench_function("fk cold (from home)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(m.fk(black_box(&qs[i]), black_box(&home)).unwrap())
        })
    });

    let warm: f64 = (0..1024)
        .map(|k| m.fk(&qs[k], &prev[k]).unwrap().iterations as f64)
        .sum::<f64>()
        / 1024.0;
    let cold: Vec<u32> = (0..1024)
        .map(|k| m.fk(&qs[k], &home).unwrap().iterations)
        .collect();
    let cold_mean = cold.iter().map(|&n| n as f64).sum::<f64>() / 1024.0;
    println!(
        "fk iterations: warm mean {warm:.2}; cold mean {cold_mean:.2}, max {}",
        cold.iter().max().unwrap()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
