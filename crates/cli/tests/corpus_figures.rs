//! Every program of the shared corpus (`../shared/corpus`, role `program` in its manifest)
//! through `hexaglide plan --json`, as many at a time as there are cores: each one that plans
//! must hold every limit with nothing left unrepaired and keep T*₂ ≤ the jerk-aware bound ≤
//! its duration; the figures are summed as the planner's docs quote them (the programs of
//! at least 0.5 s) and, with `HEXAGLIDE_FIGURES` set, written one JSON object per line
//! (`name` added). With `HEXAGLIDE_BASELINE` naming such a file from other code, the changes
//! from it are listed. Programs that do not plan (outside the workspace, unsupported codes)
//! are counted. Ignored by default (minutes of CPU in release):
//!
//! ```text
//! HEXAGLIDE_FIGURES=/tmp/new.jsonl HEXAGLIDE_BASELINE=/tmp/old.jsonl \
//!   cargo test --release -p cli --test corpus_figures -- --ignored --nocapture
//! ```

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

use common::{corpus, hexaglide, num, with_program_end};
use serde_json::Value;

/// Programs shorter than this (s) are left out of the sums (test snippets, subroutines).
const SHORTEST: f64 = 0.5;

/// The manifest's programs, by relative path.
fn programs(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.tsv")).expect("manifest readable");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split('\t').collect();
    let col = |name: &str| {
        head.iter()
            .position(|&h| h == name)
            .unwrap_or_else(|| panic!("manifest column {name}"))
    };
    let (path, role) = (col("relative_path"), col("role"));
    lines
        .map(|l| l.split('\t').collect::<Vec<_>>())
        .filter(|f| f.get(role) == Some(&"program"))
        .map(|f| f[path].to_string())
        .collect()
}

/// Plans one program (with a program end appended: corpus files often have none).
fn plan(dir: &Path, name: &str) -> Option<Value> {
    let file = with_program_end(dir, name)?;
    let out = hexaglide(&["plan", file.to_str().unwrap(), "--json"]);
    if !out.status.success() {
        return None;
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last()?).ok()
}

fn load(path: &str) -> BTreeMap<String, Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter_map(|v| Some((v["name"].as_str()?.to_string(), v)))
        .collect()
}

/// What the planner's docs quote, over the programs of at least `SHORTEST` s.
fn summary(figures: &BTreeMap<String, Value>) -> String {
    let long: Vec<&Value> = figures
        .values()
        .filter(|v| num(v, "duration_s") >= SHORTEST)
        .collect();
    let sum = |k: &str| long.iter().map(|v| num(v, k)).sum::<f64>();
    let total = sum("duration_s");
    let count = |f: &dyn Fn(&Value) -> bool| long.iter().filter(|v| f(v)).count();
    format!(
        "{} programs of ≥ {SHORTEST} s: Σduration {total:.1} s, Σbound/Σduration {:.4}, \
         Σjerk-aware bound/Σduration {:.4}; efficiency ≥ 0.80 on {}, ≥ 0.80 of the jerk-aware \
         bound on {}, jerk ceiling < 0.80 on {}",
        long.len(),
        sum("bound_s") / total,
        sum("bound_jerk_s") / total,
        count(&|v| num(v, "efficiency") >= 0.8),
        count(&|v| num(v, "bound_jerk_s") >= 0.8 * num(v, "duration_s")),
        count(&|v| num(v, "jerk_ceiling") < 0.8),
    )
}

/// The programs whose duration or jerk ceiling moved, and the geometric mean of the
/// duration ratios.
fn changes(old: &BTreeMap<String, Value>, new: &BTreeMap<String, Value>) -> String {
    let mut out = String::new();
    let (mut logs, mut n) = (0.0, 0usize);
    for (name, b) in new {
        let Some(a) = old.get(name) else {
            out += &format!("  new: {name}\n");
            continue;
        };
        let (da, db) = (num(a, "duration_s"), num(b, "duration_s"));
        let (ca, cb) = (num(a, "jerk_ceiling"), num(b, "jerk_ceiling"));
        if da >= SHORTEST {
            logs += (db / da).ln();
            n += 1;
        }
        if (db - da).abs() > 1e-6 * da || (cb - ca).abs() > 1e-4 {
            out += &format!(
                "  {name}: {da:.3} → {db:.3} s ({:+.2} %), ceiling {ca:.4} → {cb:.4}\n",
                100.0 * (db / da - 1.0)
            );
        }
    }
    for name in old.keys().filter(|k| !new.contains_key(*k)) {
        out += &format!("  no longer plans: {name}\n");
    }
    format!(
        "{out}  geometric mean of the duration ratios over {n} programs: {:.5}",
        (logs / n.max(1) as f64).exp()
    )
}

#[test]
#[ignore = "minutes of CPU: run with --ignored in release"]
fn every_corpus_program_that_plans_holds_its_limits_and_its_bounds() {
    let Some(dir) = corpus() else {
        return;
    };
    let names = programs(&dir);
    let queue = Mutex::new(names.iter());
    let results = Mutex::new(BTreeMap::new());
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let next = queue.lock().unwrap().next();
                    let Some(name) = next else { break };
                    let figures = plan(&dir, name);
                    results.lock().unwrap().insert(name.clone(), figures);
                }
            });
        }
    });
    let results = results.into_inner().unwrap();
    let mut planned = BTreeMap::new();
    let mut failures = Vec::new();
    for (name, v) in results {
        let Some(mut v) = v else { continue };
        let ratio_ok = |k: &str, lim: f64| num(&v, k) <= lim;
        let checks = [
            ratio_ok("max_feed_ratio", 1.0 + 1e-6),
            ratio_ok("max_joint_velocity_ratio", 1.0 + 1e-6),
            ratio_ok("max_joint_accel_ratio", 1.0 + 1e-6),
            ratio_ok("max_cart_accel_ratio", 1.0 + 1e-6),
            ratio_ok("max_joint_jerk_ratio", 1.01),
            num(&v, "unrepaired") == 0.0 && num(&v, "fk_failures") == 0.0,
            num(&v, "bound_s") <= num(&v, "bound_jerk_s") * (1.0 + 1e-9),
            num(&v, "bound_jerk_s") <= num(&v, "duration_s") * (1.0 + 1e-9),
        ];
        if checks.iter().any(|ok| !ok) {
            failures.push(format!("{name}: {v}"));
        }
        v["name"] = Value::from(name.clone());
        planned.insert(name, v);
    }
    eprintln!(
        "{} of {} corpus programs plan; {}",
        planned.len(),
        names.len(),
        summary(&planned)
    );
    if let Some(path) = std::env::var_os("HEXAGLIDE_FIGURES") {
        let lines: String = planned.values().map(|v| format!("{v}\n")).collect();
        std::fs::write(&path, lines).expect("figures written");
        eprintln!("figures written to {}", path.to_string_lossy());
    }
    if let Some(path) = std::env::var_os("HEXAGLIDE_BASELINE") {
        let old = load(&path.to_string_lossy());
        eprintln!("baseline {}", summary(&old));
        eprintln!("changes:\n{}", changes(&old, &planned));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
