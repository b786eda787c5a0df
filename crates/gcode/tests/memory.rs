//! Memory does not grow with program length: interpreting a long program
//! allocates no more, at peak, than a short one (the text itself aside).
//! Measured with a counting global allocator, so this file is its own test binary.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: defers to the system allocator; only adds bookkeeping.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let now = CURRENT.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(now, Ordering::Relaxed);
        // SAFETY: same layout contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// The counters are global: tests measuring them take turns.
static MEASURING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A program of `n` blocks mixing moves, arcs, expressions, a loop and a call.
fn program(n: usize) -> String {
    let mut p = String::from("o<sq> sub\ng1 x#1\ng1 y#1\no<sq> endsub\ng21 g90 f500\n");
    for i in 0..n {
        let x = (i % 100) as f64 * 0.5;
        p.push_str(&format!("g1 x{x:.3} y[{x} * 2] (step {i})\n"));
        if i % 1000 == 0 {
            p.push_str("g2 x0 y0 i5 j0\no<sq> call [3]\n#1 = 0\no1 while [#1 lt 3]\n#1 = [#1 + 1]\no1 endwhile\n");
        }
    }
    p.push_str("m2\n");
    p
}

/// A compensated contour of `n` blocks: cutter compensation holds one move
/// at a time (plus the calls queued behind it), never the path.
fn comp_program(n: usize) -> String {
    let mut p = String::from(
        "g21 g90 f500
g0 x-10 y-10
g41.1 d2 g1 x0 y0
",
    );
    for i in 0..n / 6 {
        p.push_str(&format!(
            "g1 x20 y0
g1 x20 y10 (corner {i})
g3 x10 y20 r10
g1 z-1
g1 x0 y20
g1 x0 y0
"
        ));
    }
    p.push_str(
        "g40 g1 x-10 y-10
m2
",
    );
    p
}

/// Peak bytes allocated while interpreting `src` (beyond what existed before).
fn peak_while_interpreting(src: &str) -> usize {
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let mut ops = 0usize;
    for op in gcode::Interpreter::new("long.ngc", src, gcode::Setup::default()) {
        op.expect("program runs");
        ops += 1;
    }
    assert!(ops > 0);
    PEAK.load(Ordering::Relaxed) - base
}

#[test]
fn memory_does_not_grow_with_program_length() {
    let _turn = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    let short = program(2_000);
    let long = program(200_000);
    let small = peak_while_interpreting(&short);
    let large = peak_while_interpreting(&long);
    println!(
        "peak heap while interpreting: {small} B for {} B of text, {large} B for {} B",
        short.len(),
        long.len()
    );
    // Same working set for a program 100 times longer (slack for hash-map growth).
    assert!(
        large <= small + 64 * 1024,
        "short program peak {small} B, long program peak {large} B"
    );
    assert!(large < 1024 * 1024, "peak {large} B");
}

#[test]
fn cutter_compensation_memory_does_not_grow_with_program_length() {
    let _turn = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    let small = peak_while_interpreting(&comp_program(2_000));
    let large = peak_while_interpreting(&comp_program(200_000));
    println!("peak heap with cutter compensation: {small} B short, {large} B long");
    assert!(
        large <= small + 64 * 1024,
        "short program peak {small} B, long program peak {large} B"
    );
}
