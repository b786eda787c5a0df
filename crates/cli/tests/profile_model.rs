//! How much of a plan's time the jerk layer could still win at the plan's own corner speeds:
//! plans one corpus program with `hexaglide plan --out`, finds the minima of the TCP speed in
//! the servo-rate trajectory (the dips at corners and stops) and, for each stretch between two
//! consecutive minima at the cutting level, compares its time with the time-optimal
//! one-dimensional jerk-limited motion over the same distance from the one minimum speed to
//! the other, at zero acceleration at both (a minimum of a C¹ speed has zero acceleration),
//! under the feed and the TCP's per-axis acceleration and jerk limits along the chord between
//! them (joint limits left out, the path between taken as that chord: a model of what is
//! left to win, not a bound). Ignored by default:
//!
//! ```text
//! HEXAGLIDE_MODEL=tinyg/TinyPOV.PCB.gcode HEXAGLIDE_MODEL_FEED=25 HEXAGLIDE_MODEL_Z=-560 \
//!   cargo test --release -p cli --test profile_model -- --ignored --nocapture
//! ```
//!
//! `HEXAGLIDE_MODEL_FEED` is the cutting feed (mm/s), `HEXAGLIDE_MODEL_Z` the TCP z (mm) below
//! which the stretch counts as cutting; the limits are the default machine's (`Limits`).
//! Without a feed each stretch keeps the peak speed the plan reached in it (programs of
//! several feeds; the model then wins only by the shape of its rises and falls); without a
//! z every stretch counts. With no program named, the PCB above at its F1500.

mod common;

use common::{corpus, hexaglide, tmp, with_program_end};
use planner::Limits;

/// Time of a jerk-limited change of speed by `dv` from and to zero acceleration (s).
fn change_time(dv: f64, a: f64, j: f64) -> f64 {
    let dv = dv.abs();
    if dv <= a * a / j {
        2.0 * (dv / j).sqrt()
    } else {
        dv / a + a / j
    }
}

/// Distance of that change from `va` to `vb` (the profile is point-symmetric: mean speed).
fn change_dist(va: f64, vb: f64, a: f64, j: f64) -> f64 {
    0.5 * (va + vb) * change_time(vb - va, a, j)
}

/// The least time from speed v1 to v2 (zero acceleration at both) over `len` under the feed
/// `vmax`, acceleration `a` and jerk `j`; None where `len` is too short to change between them.
fn least_time(v1: f64, v2: f64, len: f64, vmax: f64, a: f64, j: f64) -> Option<f64> {
    let both = |vp: f64| change_dist(v1, vp, a, j) + change_dist(vp, v2, a, j);
    let (mut lo, mut hi) = (v1.max(v2), vmax.max(v1.max(v2)));
    if both(lo) > len {
        return None;
    }
    if both(hi) > len {
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if both(m) <= len {
                lo = m;
            } else {
                hi = m;
            }
        }
        hi = lo;
    }
    let vp = hi;
    Some(change_time(vp - v1, a, j) + change_time(vp - v2, a, j) + (len - both(vp)) / vp)
}

#[test]
fn a_1d_s_curve_is_its_closed_form() {
    // From rest to rest over a long line: 2·(v/A + A/J) + the cruise.
    let (a, j) = (3000.0, 50_000.0);
    let t = least_time(0.0, 0.0, 100.0, 200.0, a, j).unwrap();
    let ramp = 200.0 / a + a / j;
    assert!(
        (t - (2.0 * ramp + (100.0 - 200.0 * ramp) / 200.0)).abs() < 1e-12,
        "{t}"
    );
    // Too short to rise from 1 to 30 mm/s.
    assert!(least_time(1.0, 30.0, 0.01, 50.0, a, j).is_none());
}

#[test]
#[ignore = "plans a corpus program; run with --ignored"]
fn the_plan_between_its_own_corner_speeds_against_ideal_s_curves() {
    let Some(dir) = corpus() else { return };
    let name =
        std::env::var("HEXAGLIDE_MODEL").unwrap_or_else(|_| "tinyg/TinyPOV.PCB.gcode".into());
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let pcb = std::env::var_os("HEXAGLIDE_MODEL").is_none();
    let (feed, z_cut) = (
        env("HEXAGLIDE_MODEL_FEED", if pcb { 25.0 } else { f64::NAN }),
        env(
            "HEXAGLIDE_MODEL_Z",
            if pcb { -560.0 } else { f64::INFINITY },
        ),
    );
    let file = with_program_end(&dir, &name).expect("corpus program readable");
    let csv = tmp("profile_model.csv");
    let out = hexaglide(&[
        "plan",
        file.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<[f64; 4]> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [f[0], f[7], f[8], f[9]]
        })
        .collect();
    let dist = |a: &[f64; 4], b: &[f64; 4]| {
        ((b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2) + (b[3] - a[3]).powi(2)).sqrt()
    };
    let mut d = vec![0.0];
    for w in rows.windows(2) {
        d.push(d[d.len() - 1] + dist(&w[0], &w[1]));
    }
    let v: Vec<f64> = (0..rows.len())
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                (d[i] - d[i - 1]) / (rows[i][0] - rows[i - 1][0])
            }
        })
        .collect();
    let minima: Vec<usize> = (1..v.len() - 1)
        .filter(|&i| v[i] <= v[i - 1] && v[i] < v[i + 1] && (feed.is_nan() || v[i] < 0.9 * feed))
        .collect();
    let lim = Limits::default();
    let (mut plan, mut model, mut n) = (0.0, 0.0, 0);
    for w in minima.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (len, t) = (d[b] - d[a], rows[b][0] - rows[a][0]);
        if len <= 0.0 || t > 1.0 || rows[a..=b].iter().any(|r| r[3] >= z_cut) {
            continue;
        }
        // Along the chord each axis takes its share: the path's limits are A/‖u‖∞, J/‖u‖∞.
        let u = (1..4)
            .map(|k| (rows[b][k] - rows[a][k]).abs() / dist(&rows[a], &rows[b]))
            .fold(0.0f64, f64::max)
            .max(1e-9);
        let top = if feed.is_nan() {
            v[a..=b].iter().fold(0.0f64, |m, &x| m.max(x))
        } else {
            feed
        };
        let Some(m) = least_time(v[a], v[b], len, top, lim.cart_accel / u, lim.cart_jerk / u)
        else {
            continue;
        };
        plan += t;
        model += m;
        n += 1;
    }
    let total = rows.last().map_or(0.0, |r| r[0]);
    println!(
        "{name}: {total:.1} s in all; {n} stretches between speed minima{}: {plan:.1} s \
         planned, {model:.1} s as ideal jerk-limited S-curves between the same minima ({:.1} s, \
         {:.1} % of the program, to win at these corner speeds)",
        if z_cut.is_finite() {
            format!(" below z = {z_cut}")
        } else {
            String::new()
        },
        plan - model,
        100.0 * (plan - model) / total
    );
    assert!(n > 0, "no stretch between speed minima below z = {z_cut}");
}
