//! Example programs through plan + verify: lines, squares, circles, helices, 5-axis, the edge.

mod common;
use common::*;

#[test]
fn long_lines() {
    let moves = [
        g1(p(150.0, 0.0, -560.0, 0.0, 0.0, 0.0), 6000.0, 1),
        g1(p(150.0, 150.0, -560.0, 0.0, 0.0, 0.0), 6000.0, 2),
        g61(g1(p(-100.0, 150.0, -500.0, 0.0, 0.0, 0.0), 6000.0, 3)),
        g1(p(-100.0, -100.0, -500.0, 0.0, 0.0, 0.0), 6000.0, 4),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("long lines", &plan, &rep, 0.01);
}
