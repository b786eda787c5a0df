//! Differential test against LinuxCNC's own stand-alone interpreter
//! (`rs274` from Debian's `linuxcnc-uspace` 2.9, unpacked by
//! `crates/gcode/ci-setup.sh` into `/opt/linuxcnc-uspace`, or wherever
//! `GCODE_RS274_ROOT` points). Skipped with a notice when it is absent.
//!
//! For every corpus program and for generated programs, our transcript
//! (`Compat::V2_9`) must equal `rs274 -g`'s call for call (numbers within
//! 5e-5); where `rs274` fails we must fail on the same line. Programs we
//! reject by design (`unsupported: …`) are counted, not compared; the few
//! known disagreements are listed in `KNOWN` with their reason.
//! Set `GCODE_ORACLE_GENERATED=N` for more generated programs (default 40).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use gcode::{Compat, Setup};

/// Disagreements we keep on purpose, by corpus path.
const KNOWN: &[(&str, &str)] = &[
    (
        "linuxcnc-tests/interp/g84/",
        "rs274 G84 in G18/G19 feeds along permuted axes (LinuxCNC bug); we tap along the plane normal",
    ),
    (
        "linuxcnc-tests/interp/magic_comments/",
        "2.9 keeps the space after a `%f` format in DEBUG text; we follow 2.10, whose suite pins the trimmed text",
    ),
    (
        "camotics/examples/genes-encoder/",
        "SIN/COS in long double (x87) round one value to the other side of a %.4f digit; we compute in f64 \
         with a correctly rounded degree conversion (difference 1e-16)",
    ),
    (
        "linuxcnc-tests/interp/m98m99/",
        "Fanuc-style O-number programs and M98/M99: unsupported; both fail, rs274 on another line",
    ),
    (
        "linuxcnc-tests/interp/nested-sub-in-file-error/",
        "run without its INI (subroutine path): both fail to find the sub; rs274 names the line after the call",
    ),
    (
        "linuxcnc-tests/interp/sub-call-from-sub/",
        "run without its INI (subroutine path): both fail to find the sub; rs274 names the line after the call",
    ),
];

fn oracle_root() -> Option<PathBuf> {
    let root = std::env::var_os("GCODE_RS274_ROOT")
        .map(PathBuf::from)
        .unwrap_or_else(|| "/opt/linuxcnc-uspace".into());
    if root.join("usr/bin/rs274").is_file() {
        Some(root)
    } else {
        println!(
            "notice: rs274 not found under {} (run crates/gcode/ci-setup.sh); differential test skipped",
            root.display()
        );
        None
    }
}

/// A tool table both sides read: tools 1–99, Z offset n/100 inch, no diameter.
fn tool_table() -> String {
    (1..100)
        .map(|n| format!("T{n} P{n} Z{:.2} D0 ;tool {n}\n", f64::from(n) * 0.01))
        .collect()
}

struct Oracle {
    root: PathBuf,
    tools: PathBuf,
}

/// What rs274 printed: stdout, and on failure the line text it names.
struct RefRun {
    stdout: String,
    failed_line: Option<String>,
    /// The error message rs274 printed before the failing line's text.
    failed_message: Option<String>,
    timed_out: bool,
}

impl Oracle {
    fn run(&self, dir: &Path, file: &str) -> RefRun {
        // rs274 keeps its tool table in $HOME/.tool.mmap: one HOME per run.
        let home = tempdir();
        let out = Command::new("timeout")
            .arg("20")
            .arg(self.root.join("usr/bin/rs274"))
            .arg("-t")
            .arg(&self.tools)
            .arg("-g")
            .arg(file)
            .current_dir(dir)
            .env("HOME", &home)
            .env("LD_LIBRARY_PATH", self.root.join("usr/lib"))
            .stdin(std::process::Stdio::null())
            .output()
            .expect("rs274 runs");
        let _ = std::fs::remove_dir_all(&home);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let code = out.status.code();
        let failed_line =
            (code != Some(0)).then(|| stderr.lines().last().unwrap_or("").trim().to_owned());
        let failed_message = (code != Some(0)).then(|| {
            let lines: Vec<&str> = stderr.lines().collect();
            lines
                .len()
                .checked_sub(2)
                .map_or("", |i| lines[i])
                .trim()
                .to_owned()
        });
        RefRun {
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            failed_line,
            failed_message,
            timed_out: code == Some(124),
        }
    }
}

fn tempdir() -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let p = std::env::temp_dir().join(format!(
        "gcode-oracle-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&p).expect("temp dir");
    p
}

enum Verdict {
    Same,
    Unsupported(String),
    Timeout,
    Differ(String),
}

fn compare_one(oracle: &Oracle, dir: &Path, file: &str, src: &str, tools: &str) -> Verdict {
    compare_with(oracle, dir, file, src, tools, false)
}

/// As `compare_one`; with `messages`, a failure must also have rs274's message.
fn compare_with(
    oracle: &Oracle,
    dir: &Path,
    file: &str,
    src: &str,
    tools: &str,
    messages: bool,
) -> Verdict {
    let reference = oracle.run(dir, file);
    if reference.timed_out {
        return Verdict::Timeout;
    }
    let mut setup = Setup {
        compat: Compat::V2_9,
        ..Setup::default()
    };
    setup.load_tool_table(tools).expect("tool table");
    setup.subroutine_path.push(dir.to_path_buf());
    let ours = gcode::transcript(file, src, &setup);
    if let Some(e) = &ours.error
        && let gcode::ErrorKind::Unsupported(what) = &e.kind
    {
        return Verdict::Unsupported(what.clone());
    }
    let our_line = ours.error_line.as_ref().map(|(_, l)| l.trim().to_owned());
    match (&reference.failed_line, &our_line) {
        (None, Some(_)) => {
            let e = ours
                .error
                .as_ref()
                .map(ToString::to_string)
                .unwrap_or_default();
            return Verdict::Differ(format!("rs274 accepts it, we fail: {e} at {our_line:?}"));
        }
        (Some(r), None) => {
            return Verdict::Differ(format!("rs274 fails at {r:?}, we run to the end"));
        }
        (Some(r), Some(o)) if r != o => {
            let e = ours
                .error
                .as_ref()
                .map(ToString::to_string)
                .unwrap_or_default();
            return Verdict::Differ(format!("rs274 fails at {r:?}, we at {o:?} ({e})"));
        }
        (Some(_), Some(_)) if messages => {
            let ours_msg = ours.error.as_ref().map(ToString::to_string);
            if ours_msg != reference.failed_message {
                return Verdict::Differ(format!(
                    "rs274 fails with {:?}, we with {ours_msg:?}",
                    reference.failed_message
                ));
            }
        }
        _ => {}
    }
    match common::compare(&ours.text, &reference.stdout) {
        Ok(()) => Verdict::Same,
        Err(d) => Verdict::Differ(d),
    }
}

/// A deterministic random program: moves, arcs in all planes, units,
/// distance modes, offsets, rotation, tool lengths, expressions, subs, loops.
fn generated(seed: u64) -> String {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 33) as u32
    };
    let mut p = String::new();
    let num = |next: &mut dyn FnMut() -> u32| f64::from(next() % 20000) / 100.0 - 100.0;
    p.push_str("o100 sub\n  g1 x[#1+1] y[#2*2] z[#1/4]\n  o101 if [#1 gt 0]\n    g0 z#1\n  o101 else\n    g0 z[0-#1]\n  o101 endif\no100 endsub\n");
    p.push_str(if next() % 2 == 0 { "g21\n" } else { "g20\n" });
    p.push_str("f500\n");
    for k in 0..(20 + next() % 40) {
        let (x, y, z) = (num(&mut next), num(&mut next), num(&mut next) / 10.0);
        let line = match next() % 16 {
            0 => format!("g0 x{x:.3} y{y:.3} z{z:.3}\n"),
            1 | 2 => format!("g1 x{x:.3} y{y:.3}\n"),
            3 => format!(
                "g1 z{z:.4} a{:.2} b{:.2} c{:.2}\n",
                x / 10.0,
                y / 10.0,
                x / 7.0
            ),
            4 | 5 => {
                // An arc with an exact centre: end = centre + rotated start.
                let r = 1.0 + f64::from(next() % 500) / 100.0;
                let g = if next() % 2 == 0 { 2 } else { 3 };
                format!(
                    "g17 g91 g1 x{r:.3}\ng90\ng{g} x#5420 y#5421 i[0-{r:.3}] j0 p{}\n",
                    1 + next() % 2
                )
            }
            6 => format!("g{} \n", [17, 18, 19][(next() % 3) as usize]),
            7 => format!("g{}\n", [90, 91][(next() % 2) as usize]),
            8 => format!(
                "g10 l2 p{} x{:.2} y{:.2} z{:.2} r{}\n",
                1 + next() % 3,
                x / 10.0,
                y / 10.0,
                z,
                next() % 90
            ),
            9 => format!("g{}\n", [54, 55, 56][(next() % 3) as usize]),
            10 => format!("g92 x{x:.2} y{y:.2}\n"),
            11 => "g92.1\n".to_owned(),
            12 => match next() % 3 {
                0 => format!("g10 l1 p{} z{:.3}\n", 1 + next() % 9, z / 3.0),
                1 => format!("g10 l10 p{} z{:.3}\ng43\n", 1 + next() % 9, z),
                _ => format!("t{} m6\ng43\n", 1 + next() % 9),
            },
            13 => format!("o100 call [{:.2}] [{:.2}]\n", x / 10.0, y / 10.0),
            14 => {
                let l = 200 + k; // rs274 wants each O label once per file
                format!(
                    "#1 = {x:.3}\no{l} while [#1 lt {:.3}]\n  g1 x[#1*2]\n  #1 = [#1 + 25]\no{l} endwhile\n",
                    x + 60.0
                )
            }
            _ => format!(
                "g17 g90 g0 x{x:.2}\ng81 x{:.2} y{:.2} z-1 r2 l2\ng80\n",
                x / 2.0,
                y / 2.0
            ),
        };
        p.push_str(&line);
    }
    p.push_str("m2\n");
    p
}

#[test]
fn agrees_with_rs274() {
    let Some(corpus) = common::corpus() else {
        return;
    };
    let Some(root) = oracle_root() else { return };
    let work = tempdir();
    let tools_text = tool_table();
    let tools = work.join("tools.tbl");
    std::fs::write(&tools, &tools_text).expect("write tool table");
    let oracle = Oracle { root, tools };

    let manifest = std::fs::read_to_string(corpus.join("MANIFEST.tsv")).expect("MANIFEST.tsv");
    let files: Vec<String> = manifest
        .lines()
        .skip(1)
        .filter_map(|row| {
            let c: Vec<&str> = row.split('\t').collect();
            matches!(c.get(7), Some(&"program") | Some(&"test_input")).then(|| c[0].to_owned())
        })
        .collect();
    let (mut same, mut unsupported, mut timeouts, mut known) = (0, 0, 0, 0);
    let mut differ = Vec::new();
    // Debug builds interpret slowly: by default only programs up to 256 KB
    // (most of the corpus); GCODE_ORACLE_FULL=1 compares every file.
    let full = std::env::var_os("GCODE_ORACLE_FULL").is_some();
    let mut large = 0;
    // Two workers: rs274 runs are separate processes, and the machine has two cores.
    let verdicts: Vec<(String, Option<Verdict>)> = std::thread::scope(|scope| {
        let chunks: Vec<&[String]> = files.chunks(files.len().div_ceil(2).max(1)).collect();
        let workers: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let (oracle, corpus, tools_text) = (&oracle, &corpus, &tools_text);
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|rel| {
                            let path = corpus.join(rel);
                            let Ok(bytes) = std::fs::read(&path) else {
                                return (rel.clone(), None);
                            };
                            if !full && bytes.len() > 256 * 1024 {
                                return (rel.clone(), None);
                            }
                            let src = String::from_utf8_lossy(&bytes).into_owned();
                            let dir = path.parent().unwrap_or(Path::new("."));
                            let name = path
                                .file_name()
                                .and_then(|n| n.to_str())
                                .unwrap_or_default();
                            (
                                rel.clone(),
                                Some(compare_one(oracle, dir, name, &src, tools_text)),
                            )
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("worker"))
            .collect()
    });
    for (rel, verdict) in verdicts {
        match verdict {
            None => large += 1,
            Some(Verdict::Same) => same += 1,
            Some(Verdict::Unsupported(_)) => unsupported += 1,
            Some(Verdict::Timeout) => timeouts += 1,
            Some(Verdict::Differ(d)) => {
                if let Some((_, why)) = KNOWN.iter().find(|(k, _)| rel.starts_with(k)) {
                    known += 1;
                    println!("known   {rel}: {why}");
                } else {
                    differ.push(format!("{rel}: {d}"));
                }
            }
        }
    }
    let n_gen: u64 = std::env::var("GCODE_ORACLE_GENERATED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    let mut gen_same = 0;
    for seed in 0..n_gen {
        let src = generated(seed);
        let name = format!("gen{seed}.ngc");
        std::fs::write(work.join(&name), &src).expect("write program");
        match compare_one(&oracle, &work, &name, &src, &tools_text) {
            Verdict::Same => gen_same += 1,
            Verdict::Unsupported(w) => differ.push(format!("generated {seed}: unsupported {w}")),
            Verdict::Timeout => differ.push(format!("generated {seed}: rs274 timed out")),
            Verdict::Differ(d) => differ.push(format!("generated {seed}:\n{src}\n{d}")),
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "corpus vs rs274 2.9: {same} identical, {unsupported} rejected by design (unsupported), {known} known disagreements, \
         {timeouts} rs274 timeouts, {} unexplained, {large} large files not compared (GCODE_ORACLE_FULL=1); \
         generated: {gen_same}/{n_gen} identical",
        differ.len()
    );
    assert!(
        differ.is_empty(),
        "disagreements with rs274:\n{}",
        differ.join("\n\n")
    );
}

/// The tool table of the cutter-compensation comparison: the same tools with
/// diameters (inches, as rs274's stand-alone tool table), so G41/G42 offset.
fn comp_tool_table() -> String {
    let dia = [0.125, 0.25, 0.0625, 0.5, 0.1, 0.2, 0.3, 0.04, 0.08];
    (1..100)
        .map(|n: usize| {
            let d = dia.get(n - 1).copied().unwrap_or(0.1);
            // Tools 11–19 are lathe tools, orientations 1–9.
            let q = if (11..20).contains(&n) {
                format!(" Q{}", n - 10)
            } else {
                String::new()
            };
            format!("T{n} P{n} Z{:.2} D{d}{q} ;tool {n}\n", n as f64 * 0.01)
        })
        .collect()
}

/// A deterministic random compensated contour: G41/G42 (table or G41.1 D),
/// in G17 or G18, an entry line, then lines and arcs (IJK and R, both
/// directions), Z-only moves, rapids, incremental moves, queued calls (F, M3,
/// comments, dwell) and messages between them, G40 and an exit line. Gouges
/// and entry errors are part of the test: both interpreters must fail on the
/// same line.
fn generated_comp(seed: u64) -> String {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x2545_F491_4F6C_DD1D;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as u32
    };
    let mut p = String::new();
    let mut metric = next() % 3 == 0;
    let mut k = if metric { 25.4 } else { 1.0 };
    p.push_str(if metric { "g21 f250\n" } else { "g20 f10\n" });
    let lathe = next() % 4 == 0;
    // (first, second) in-plane words and the arc-centre words.
    let (w1, w2, c1, c2, third) = if lathe {
        ("z", "x", "k", "i", "y")
    } else {
        ("x", "y", "i", "j", "z")
    };
    if lathe {
        p.push_str("g18\n");
    }
    for pass in 0..(1 + next() % 3) {
        let (mut x, mut y) = (0.0f64, 0.0f64);
        p.push_str(&format!("g0 {w1}0 {w2}0 {third}{:.3}\n", 0.1 * k));
        let side = if next() % 2 == 0 { "g41" } else { "g42" };
        match next() % 6 {
            0 => p.push_str(&format!(
                "{side}.1 d{:.4}\n",
                (0.05 + f64::from(next() % 30) / 100.0) * k
            )),
            // G41 without D: the tool in the spindle.
            1 => p.push_str(&format!("t{} m6\n{side}\n", 1 + next() % 9)),
            2 if lathe => p.push_str(&format!("{side} d{}\n", 11 + next() % 9)),
            3 if lathe => p.push_str(&format!("{side}.1 d{:.4} l{}\n", 0.1 * k, 1 + next() % 9)),
            _ => p.push_str(&format!("{side} d{}\n", 1 + next() % 9)),
        }
        // Entry: a line well longer than any radius.
        let a = f64::from(next() % 360).to_radians();
        x += 2.0 * a.cos();
        y += 2.0 * a.sin();
        p.push_str(&format!("g1 {w1}{:.4} {w2}{:.4}\n", x * k, y * k));
        for step in 0..(3 + next() % 10) {
            let len = 0.6 + f64::from(next() % 200) / 100.0;
            let dir = f64::from(next() % 360).to_radians();
            let (nx, ny) = (x + len * dir.cos(), y + len * dir.sin());
            match next() % 12 {
                0..=3 => p.push_str(&format!("g1 {w1}{:.4} {w2}{:.4}\n", nx * k, ny * k)),
                4 | 5 => {
                    // IJK arc: centre on the chord's bisector, so the radii agree.
                    let g = if next() % 2 == 0 { 2 } else { 3 };
                    let off = (f64::from(next() % 300) / 100.0 - 1.5) * len;
                    let (mx, my) = ((x + nx) / 2.0, (y + ny) / 2.0);
                    let (cx, cy) = (mx - off * dir.sin(), my + off * dir.cos());
                    p.push_str(&format!(
                        "g{g} {w1}{:.4} {w2}{:.4} {c1}{:.4} {c2}{:.4}\n",
                        nx * k,
                        ny * k,
                        (cx - x) * k,
                        (cy - y) * k
                    ));
                }
                6 if next() % 3 == 0 => {
                    // A full turn and a bit (P2), incremental end point.
                    let g = if next() % 2 == 0 { 2 } else { 3 };
                    let off = (f64::from(next() % 300) / 100.0 - 1.5) * len;
                    let (mx, my) = ((x + nx) / 2.0, (y + ny) / 2.0);
                    let (cx, cy) = (mx - off * dir.sin(), my + off * dir.cos());
                    p.push_str(&format!(
                        "g91 g{g} {w1}{:.4} {w2}{:.4} {c1}{:.4} {c2}{:.4} p2\ng90\n",
                        (nx - x) * k,
                        (ny - y) * k,
                        (cx - x) * k,
                        (cy - y) * k
                    ));
                }
                6 => {
                    let g = if next() % 2 == 0 { 2 } else { 3 };
                    let r = len * (0.51 + f64::from(next() % 150) / 100.0);
                    let r = if next() % 4 == 0 { -r } else { r };
                    p.push_str(&format!(
                        "g{g} {w1}{:.4} {w2}{:.4} r{:.4}\n",
                        nx * k,
                        ny * k,
                        r * k
                    ));
                }
                7 => {
                    p.push_str(&format!(
                        "g1 {third}{:.4}\n",
                        -0.05 * f64::from(1 + step % 3) * k
                    ));
                    continue;
                }
                8 => {
                    p.push_str(&format!(
                        "g91 g1 {w1}{:.4} {w2}{:.4}\ng90\n",
                        (nx - x) * k,
                        (ny - y) * k
                    ));
                }
                9 => p.push_str(&format!("g0 {w1}{:.4} {w2}{:.4}\n", nx * k, ny * k)),
                10 => {
                    p.push_str(
                        [
                            "f12\n",
                            "m3 s1000\n",
                            "(a comment)\n",
                            "g4 p0.5\n",
                            "(msg,hi)\n",
                            "m8\n",
                            "t3\n",
                            "g91\ng90\n",
                        ][(next() % 8) as usize],
                    );
                    if next() % 4 == 0 {
                        // Units change with a move held (LinuxCNC rescales its queue).
                        metric = !metric;
                        k = if metric { 25.4 } else { 1.0 };
                        p.push_str(if metric { "g21\n" } else { "g20\n" });
                    }
                    continue;
                }
                _ => {
                    // Straight back along the last direction: a reversal.
                    p.push_str(&format!(
                        "g1 {w1}{:.4} {w2}{:.4}\n",
                        (x + 0.3 * dir.cos()) * k,
                        (y + 0.3 * dir.sin()) * k
                    ));
                    continue;
                }
            }
            (x, y) = (nx, ny);
        }
        let a = f64::from(next() % 360).to_radians();
        p.push_str(&format!(
            "g40 g1 {w1}{:.4} {w2}{:.4}\n",
            (x + 1.5 * a.cos()) * k,
            (y + 1.5 * a.sin()) * k
        ));
        if pass == 0 && next() % 3 == 0 {
            p.push_str("m1\n");
        }
    }
    p.push_str("m2\n");
    if seed % 5 == 0 {
        // Inverse time: every feed move carries its F (rates from the programmed path).
        let mut q = String::from("g93\n");
        for line in p.lines() {
            q.push_str(line);
            let feed = ["g1 ", "g2 ", "g3 "].iter().any(|g| line.contains(g));
            q.push_str(if feed { " f2.5\n" } else { "\n" });
        }
        return q;
    }
    p
}

/// Cutter compensation with a radius against rs274: every corpus program
/// using G41/G42 and generated contours, with a tool table of diameters.
/// Set `GCODE_ORACLE_COMP=N` for more generated programs (default 200).
#[test]
fn cutter_comp_agrees_with_rs274() {
    let Some(corpus) = common::corpus() else {
        return;
    };
    let Some(root) = oracle_root() else { return };
    let work = tempdir();
    let tools_text = comp_tool_table();
    let tools = work.join("tools.tbl");
    std::fs::write(&tools, &tools_text).expect("write tool table");
    let oracle = Oracle { root, tools };
    let manifest = std::fs::read_to_string(corpus.join("MANIFEST.tsv")).expect("MANIFEST.tsv");
    let mut differ = Vec::new();
    let (mut same, mut files, mut unsupported, mut timeouts, mut known) = (0, 0, 0, 0, 0);
    for row in manifest.lines().skip(1) {
        let c: Vec<&str> = row.split('\t').collect();
        if !matches!(c.get(7), Some(&"program") | Some(&"test_input")) {
            continue;
        }
        let path = corpus.join(c[0]);
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        if bytes.len() > 256 * 1024 {
            continue;
        }
        let src = String::from_utf8_lossy(&bytes).into_owned();
        let lower = src.to_ascii_lowercase();
        if !(lower.contains("g41") || lower.contains("g42")) {
            continue;
        }
        files += 1;
        let dir = path.parent().unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        match compare_with(&oracle, dir, name, &src, &tools_text, true) {
            Verdict::Same => same += 1,
            Verdict::Unsupported(_) => unsupported += 1,
            Verdict::Timeout => timeouts += 1,
            Verdict::Differ(d) => {
                if let Some((_, why)) = KNOWN.iter().find(|(k, _)| c[0].starts_with(k)) {
                    println!("known   {}: {why}", c[0]);
                    known += 1;
                } else {
                    differ.push(format!("{}: {d}", c[0]));
                }
            }
        }
    }
    let n_gen: u64 = std::env::var("GCODE_ORACLE_COMP")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let (mut gen_same, mut gen_failed) = (0, 0);
    for seed in 0..n_gen {
        let src = generated_comp(seed);
        let name = format!("comp{seed}.ngc");
        std::fs::write(work.join(&name), &src).expect("write program");
        if oracle.run(&work, &name).failed_line.is_some() {
            gen_failed += 1;
        }
        match compare_with(&oracle, &work, &name, &src, &tools_text, true) {
            Verdict::Same => gen_same += 1,
            Verdict::Unsupported(w) => {
                differ.push(format!("generated comp {seed}: unsupported {w}"))
            }
            Verdict::Timeout => differ.push(format!("generated comp {seed}: rs274 timed out")),
            Verdict::Differ(d) => differ.push(format!("generated comp {seed}:\n{src}\n{d}")),
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "cutter comp vs rs274 2.9: corpus {same}/{files} identical ({unsupported} rejected by design, \
         {known} known disagreements, {timeouts} rs274 timeouts); generated {gen_same}/{n_gen} identical \
         ({gen_failed} of them fail in rs274, on the same line and with the same message in ours)"
    );
    assert!(
        differ.is_empty(),
        "cutter compensation disagreements with rs274:\n{}",
        differ.join("\n\n")
    );
}
