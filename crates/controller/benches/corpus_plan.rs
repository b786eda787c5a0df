//! Criterion benchmarks of the planner on large CAM programs of the shared corpus
//! (`../shared/corpus`, read at run time, never copied), each interpreted once just before it
//! is measured so that only planning is timed: the default machine, moves in, knots out, as
//! the controller runs it (`Config::figures` off) and as `hexaglide plan` runs it (the bound
//! and the derated baseline on). Before criterion's runs, one instrumented pass per program prints the µs per
//! block (mean and p99, each `Planner::push` timed alone), and five more per configuration the
//! real-time factor (program seconds per median planning second, one core). Without the corpus
//! it prints a notice and measures nothing. `cargo bench -p controller --bench corpus_plan`.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controller::moves::{Step, Steps, planner_config, planner_limits};
use controller::program;
use criterion::{Criterion, criterion_group, criterion_main};
use gcode::Interpreter;
use kinematics::{Pose, Tool};
use machine::Machine;
use planner::{Config, Limits, Planner};

/// Timed passes per program and configuration for the real-time factors (their median).
const PASSES: usize = 5;

/// The corpus programs benchmarked (the largest CAM programs that fit the workspace).
const PROGRAMS: &[&str] = &[
    "camotics/examples/la_peinture/la_peinture.gc",
    "ugs/test_files/communicator.nc",
    "tinyg/eagle.gcode",
    "tinyg/DXF473.gcode",
    "cncjs/tball/tball-pocket.gcode",
    "camotics/examples/tiger/tiger.nc",
];

fn corpus() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus");
    if dir.join("MANIFEST.tsv").is_file() {
        Some(dir)
    } else {
        eprintln!(
            "notice: corpus not found at {}; nothing to measure",
            dir.display()
        );
        None
    }
}

/// A program's steps (moves and tool changes), interpreted once.
struct Loaded {
    name: &'static str,
    steps: Vec<Step>,
    blocks: usize,
}

fn load(m: &Machine, dir: &Path, name: &'static str) -> Loaded {
    let setup = program::setup(m, program::DEFAULT_TOOL_TABLE).expect("default tool table");
    let text = std::fs::read_to_string(dir.join(name)).expect("corpus program readable");
    // CAM files often end without M2; the planner needs the end to stop.
    let text = format!("{text}\nM2\n");
    let steps: Vec<Step> = Steps::new(Interpreter::new(name, &text, setup))
        .map(|s| s.expect("corpus program interprets"))
        .collect();
    let blocks = steps.iter().filter(|s| matches!(s, Step::Move(_))).count();
    Loaded {
        name,
        steps,
        blocks,
    }
}

/// Plans every step on `m`; `timer` sees each push. Returns the program's duration (s).
fn plan(
    m: &Machine,
    steps: &[Step],
    lim: &Limits,
    cfg: &Config,
    mut timer: impl FnMut(f64),
) -> f64 {
    let start = Pose::from_mm_deg(program::start_pose(m));
    let new = |tool, start| Planner::new(&m.kinematics, tool, start, *lim, *cfg).expect("plans");
    let (mut p, mut tool) = (new(Tool::NONE, start), Tool::NONE);
    let (mut duration, mut last) = (0.0, start);
    for step in steps {
        match step {
            Step::Move(mv) => {
                let t = Instant::now();
                p.push(mv).expect("plans");
                timer(t.elapsed().as_secs_f64());
                while let Some(k) = p.pop() {
                    last = k.tcp;
                }
            }
            Step::Tool(t) if *t != tool => {
                p.finish().expect("plans");
                while let Some(k) = p.pop() {
                    last = k.tcp;
                }
                duration += p.stats().duration_s;
                // At rest the platform stays put; the tool tip moves with the new length.
                let platform = last.tcp_to_platform(tool);
                tool = *t;
                p = new(tool, platform.platform_to_tcp(tool));
            }
            _ => {}
        }
    }
    let t = Instant::now();
    p.finish().expect("plans");
    timer(t.elapsed().as_secs_f64());
    while p.pop().is_some() {}
    duration + p.stats().duration_s
}

fn benches(c: &mut Criterion) {
    let Some(dir) = corpus() else {
        return;
    };
    let m = machine::default_machine();
    let lim = planner_limits(&m);
    let controller = Config {
        figures: false,
        ..planner_config(&m)
    };
    let with_figures = Config {
        figures: true,
        ..controller
    };
    println!(
        "{:<48} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "program", "blocks", "program s", "µs/block", "p99 µs", "RTF", "RTF+fig"
    );
    // Each program is interpreted just before it is measured and dropped after, as
    // `hexaglide plan` holds one: with all six loaded up front, the first one measured
    // (la_peinture) planned at 1 575–1 741× against 2 418× when measured last, the others
    // unchanged.
    for name in PROGRAMS {
        let p = &load(&m, &dir, name);
        let mut pushes = Vec::with_capacity(p.blocks + 1);
        let duration = plan(&m, &p.steps, &lim, &controller, |t| pushes.push(t));
        // The real-time factors from the median of PASSES planning times each (this machine is
        // shared: one pass varied by ±8 % between runs).
        let median = |cfg: &Config| {
            let mut times: Vec<f64> = (0..PASSES)
                .map(|_| {
                    let mut total = 0.0;
                    plan(&m, &p.steps, &lim, cfg, |t| total += t);
                    total
                })
                .collect();
            times.sort_by(f64::total_cmp);
            times[PASSES / 2]
        };
        let planning = median(&controller);
        let planning_fig = median(&with_figures);
        pushes.sort_by(f64::total_cmp);
        let p99 = pushes[(pushes.len() * 99 / 100).min(pushes.len() - 1)];
        println!(
            "{:<48} {:>7} {:>9.1} {:>9.2} {:>9.2} {:>8.0}× {:>8.0}×",
            p.name,
            p.blocks,
            duration,
            pushes.iter().sum::<f64>() / p.blocks as f64 * 1e6,
            p99 * 1e6,
            duration / planning,
            duration / planning_fig
        );
    }
    let mut g = c.benchmark_group("corpus_plan");
    g.sample_size(10);
    for name in PROGRAMS {
        let p = load(&m, &dir, name);
        g.bench_function(p.name, |b| {
            b.iter(|| black_box(plan(&m, &p.steps, &lim, &controller, |_| {})))
        });
    }
    g.finish();
}

criterion_group!(corpus_benches, benches);
criterion_main!(corpus_benches);
