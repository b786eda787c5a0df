//! Whole-program interpretation throughput (bytes/s and blocks/s) on the
//! largest corpus programs: read, parse, evaluate, execute, emit every
//! canonical operation with offsets applied. `cargo bench -p gcode`.
//! Programs are read from `../shared/corpus`; absent, the bench says so and
//! measures nothing.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const FILES: &[&str] = &[
    "camotics/examples/la_peinture/la_peinture.gc",
    "tinyg/DXF473.gcode",
    "camotics/examples/tiger/tiger.nc",
    "ugs/test_files/rotation.ngc",
    "cncjs/tball/tball-pocket.gcode",
    "linuxcnc-nc_files/3D_Chips.ngc",
];

/// Interprets the whole program; returns the number of operations.
fn interpret(name: &str, src: &str, setup: &gcode::Setup) -> usize {
    let mut n = 0;
    for op in gcode::Interpreter::new(name, src, setup.clone()) {
        // Programs that end in an error (missing M2, say) still count up to it.
        if op.is_err() {
            break;
        }
        n += 1;
        black_box(&op);
    }
    n
}

fn bench(c: &mut Criterion) {
    let corpus = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/corpus"
    ));
    if !corpus.is_dir() {
        eprintln!(
            "notice: corpus not found at {}; nothing to measure",
            corpus.display()
        );
        return;
    }
    // Tools 1-99 so tool changes in the programs succeed.
    let mut setup = gcode::Setup::default();
    let table: String = (1..100).map(|n| format!("T{n} P{n} Z0 D0\n")).collect();
    setup.load_tool_table(&table).expect("tool table");
    let mut group = c.benchmark_group("interpret");
    group.sample_size(10);
    for file in FILES {
        let Ok(bytes) = std::fs::read(corpus.join(file)) else {
            continue;
        };
        let src = String::from_utf8_lossy(&bytes).into_owned();
        let name = Path::new(file)
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or(file);
        let ops = interpret(name, &src, &setup);
        eprintln!(
            "{name}: {} bytes, {} lines, {ops} operations",
            src.len(),
            src.lines().count()
        );
        group.throughput(Throughput::Bytes(src.len() as u64));
        group.bench_function(format!("{name} (bytes)"), |b| {
            b.iter(|| interpret(name, &src, &setup))
        });
        group.throughput(Throughput::Elements(src.lines().count() as u64));
        group.bench_function(format!("{name} (blocks)"), |b| {
            b.iter(|| interpret(name, &src, &setup))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
