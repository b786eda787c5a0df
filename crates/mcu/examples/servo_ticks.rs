//! Runs N servo ticks (6 axes, Running) for an instruction count:
//! `cargo build --release -p mcu --example servo_ticks &&
//! valgrind --tool=callgrind --toggle-collect='mcu::core::Core::tick*' target/release/examples/servo_ticks 100000`
//! then instructions per tick = "Collected" / N (measured: 91 773 907 / 100 000 ≈ 918 on x86-64).

#[path = "../benches/support/rig.rs"]
mod rig;

fn main() {
    let n: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let mut b = rig::Bench::new();
    for i in 0..n {
        b.core.tick(std::hint::black_box(&mut b.board));
        b.plant();
        if i % 16 == 15 {
            b.refill();
        }
    }
    assert_eq!(
        b.core.state(),
        protocol::State::Running,
        "{:?}",
        b.core.fault()
    );
    println!(
        "{n} ticks, state {:?}, executed {:?}",
        b.core.state(),
        b.core.segment_counts()
    );
}
