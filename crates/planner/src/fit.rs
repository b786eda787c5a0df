//! Curvature-continuous fit of a run of short lines (CAM chords) within the `G64 P` tolerance.
//!
//! Owns the geometry of the fit: given the chords P₀P₁, …, Pₘ₋₁Pₘ of a run, a clamped cubic
//! B-spline with uniform knots whose control points are the polyline resampled at equal arc
//! length. Blending each chord corner on its own makes the curvature go 0 → κ → 0 at every
//! vertex of a smooth CAM curve, and the geometric jerk of those bumps (v³·dκ/ds) capped the
//! speed of dense CAM programs at every chord (crate docs, "Known limits"); a spline through
//! the same points has a curvature that varies as the curve's own. This is the "smoothing of
//! short blocks" of commercial controllers, after the approximation fits of Sencer, Ishizaki &
//! Shamoto (IJAMT 2015) and Yuen, Zhang & Altintas (IJMTM 2013), here with control points on
//! the polyline (the curve lies in their convex hull and cannot overshoot) and checked
//! against the chords instead of solved for.
//!
//! Parameter: the control points sit at the Greville abscissae of the knots (ξᵢ = mean of
//! three knots; Piegl & Tiller, *The NURBS Book*, §9.2), so a straight run is reproduced at
//! unit speed and a curved one at |C′| ≈ 1. Placing the vertices themselves as control
//! points with chord-length knots did not: CAM coordinates rounded to 0.01 mm make chords of
//! 0.12 and 0.13 mm, |C′| then wobbled by ±8 % per chord, and its derivatives (tangential
//! p″, p‴) capped the speed of a laser raster program to a quarter.
//!
//! Ends: the first and the last chord stay lines (so the blends at the run's ends are as
//! large as without the fit: a 0.12 mm chord halved for the spline halved the blend of the
//! corner before it, and a laser raster program ran 6 % slower). The spline starts at
//! S = P₁ and ends at E = Pₘ₋₁ with the end chords' direction and zero curvature —
//! C′(0) = 3(d₁ − d₀)/h = e and C″(0) = 0 put d₀, d₁, d₂ on the chord's line at S, S + h/3·e,
//! S + h·e (the control points of the derivative, Piegl & Tiller eq. 3.9) — so it joins them
//! C² in σ. The curvature rises from 0 at S to the curve's within about two pieces (with an
//! overshoot to 3κ: the turn at P₁ is taken a little late). Each piece is returned in power
//! form (`Shape::Cubic`), converted through its Bézier points, which are blossom values of
//! the piece (de Boor's algorithm with three arguments).
//!
//! Check: every piece must stay within the tolerance (position) and the orientation tolerance
//! (angles) of the chords around it. An interior piece whose four control points lie on the
//! polyline is accepted by the convex-hull bound L·Θ/4 (L = 3h of polyline, Θ its total turn);
//! any other is sampled, as densely as its |C″| requires, and where it crosses the bisector of
//! each vertex it passes (the distance peaks there with a kink). A piece that strays, or whose
//! speed |C′| is far from 1, names the vertex where the run must be split. Property test: an
//! accepted fit stays within the tolerance at 64 samples per piece against every chord. Does
//! not know feeds, limits or time.

use crate::geom::V6;

/// One chord of a run: start, direction per unit σ (unit in position), σ-length.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Chord {
    pub a: V6,
    pub d: V6,
    pub len: f64,
}

/// One piece of a fitted run: σ-length, power-form coefficients, the chords its control
/// points come from (first, last) and the chord it runs along.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Piece {
    pub len: f64,
    pub c: [V6; 4],
    /// An upper bound of |C′| (position) on the piece, ≥ 1 and rounded up to 2⁻¹⁰: exactly 1
    /// inside a run (its hodograph points are chords of the polyline over arc h or 2h), so
    /// the feed cap is constant there instead of following |C′|'s 10⁻⁵ wobble, which the
    /// jerk filter overshot; up to 1 + turn on the end pieces, where d₂ is off the polyline.
    pub speed: f64,
    pub chords: (usize, usize),
    pub along: usize,
}

/// A fitted run: the pieces from S = P₁ to E = Pₘ₋₁ (the first and last chords stay whole
/// lines around them).
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub pieces: Vec<Piece>,
}

/// Why a run cannot be fitted as one spline: split it at this vertex (1 ≤ v ≤ m − 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Split(pub usize);

/// Share of the tolerances the sampled deviation may use (the rest covers what falls
/// between samples, `off`).
const MARGIN: f64 = 0.95;

/// The blossom b(x₁, x₂, x₃) of the cubic B-spline piece with control points `d` and knots
/// `t` = u_{k−2} … u_{k+3} (the piece spans [t₂, t₃]): de Boor's algorithm with one argument
/// per level.
fn blossom(d: &[V6; 4], t: &[f64; 6], x: [f64; 3]) -> V6 {
    let mut p = *d;
    for (r, &xr) in x.iter().enumerate() {
        // Level r + 1 updates p[3] … p[r + 1] in place, from the top down.
        for i in (r + 1..4).rev() {
            let lo = t[i - 1];
            let hi = t[i + 2 - r];
            let al = (xr - lo) / (hi - lo);
            p[i] = p[i - 1] * (1.0 - al) + p[i] * al;
        }
    }
    p[3]
}

/// The run as a polyline in arc length: chord start σ of each chord.
struct Polyline<'a> {
    chords: &'a [Chord],
    at: Vec<f64>,
}

impl Polyline<'_> {
    /// The chord holding arc length σ (clamped to the run).
    fn chord(&self, sigma: f64) -> usize {
        self.at
            .partition_point(|&a| a <= sigma)
            .saturating_sub(1)
            .min(self.chords.len() - 1)
    }
    fn point(&self, sigma: f64) -> V6 {
        let i = self.chord(sigma);
        let c = &self.chords[i];
        c.a + c.d * (sigma - self.at[i]).clamp(0.0, c.len)
    }
}

/// Fits the run `chords` (at least 3, joined end to start) within `tol` mm and `otol` rad.
pub(crate) fn fit(chords: &[Chord], tol: f64, otol: f64) -> Result<Fitted, Split> {
    let m = chords.len();
    debug_assert!(m >= 3);
    let mut at = Vec::with_capacity(m + 1);
    let mut acc = 0.0;
    for c in chords {
        at.push(acc);
        acc += c.len;
    }
    let poly = Polyline { chords, at };
    let (e0, em) = (chords[0].d, chords[m - 1].d);
    // S and E at the inner ends of the end chords (P₁ and Pₘ₋₁: the end chords stay whole
    // lines, so the blends at the run's ends are as large as without the fit); between them
    // N pieces of equal σ-length h, about the mean chord.
    let (s0, s1) = (chords[0].len, acc - chords[m - 1].len);
    let n = ((s1 - s0) / (acc / m as f64)).round().max(3.0) as usize;
    let h = (s1 - s0) / n as f64;
    let (s, e) = (poly.point(s0), poly.point(s1));
    // Control points: the polyline resampled at h (the Greville abscissae of the uniform
    // knots, so a straight run is reproduced at unit speed), and at each end the two that
    // give the end chord's direction and zero curvature.
    let mut d = Vec::with_capacity(n + 3);
    d.push(s);
    d.push(s + e0 * (h / 3.0));
    d.push(s + e0 * h);
    for j in 2..n - 1 {
        d.push(poly.point(s0 + j as f64 * h));
    }
    d.push(e - em * h);
    d.push(e - em * (h / 3.0));
    d.push(e);
    // Clamped uniform knots u₀ … u_{n+6}.
    let u: Vec<f64> = (0..n + 7)
        .map(|i| (i.saturating_sub(3)).min(n) as f64 * h)
        .collect();
    // Turn at each vertex (rad, position) and how many chords before each turn the angles.
    let turn: Vec<f64> = (0..m)
        .map(|v| {
            if v == 0 {
                return 0.0;
            }
            let dd = (chords[v].d - chords[v - 1].d).fixed_rows::<3>(0).norm();
            2.0 * (0.5 * dd).min(1.0).asin()
        })
        .collect();
    let mut spinning = Vec::with_capacity(m + 1);
    spinning.push(0usize);
    for c in chords {
        let spins = c.d.fixed_rows::<3>(3).amax() > 0.0;
        spinning.push(spinning[spinning.len() - 1] + usize::from(spins));
    }
    let mut pieces = Vec::with_capacity(n);
    for k in 0..n {
        let cp: [V6; 4] = core::array::from_fn(|i| d[k + i]);
        let bz = if (2..=n - 3).contains(&k) {
            // Uniform knots: the Bézier points of the uniform cubic B-spline.
            let [a, b, c, e] = cp;
            [
                (a + b * 4.0 + c) / 6.0,
                (b * 2.0 + c) / 3.0,
                (b + c * 2.0) / 3.0,
                (b + c * 4.0 + e) / 6.0,
            ]
        } else {
            let t: [f64; 6] = core::array::from_fn(|i| u[k + 1 + i]);
            let (t2, t3) = (t[2], t[3]);
            [
                blossom(&cp, &t, [t2, t2, t2]),
                blossom(&cp, &t, [t2, t2, t3]),
                blossom(&cp, &t, [t2, t3, t3]),
                blossom(&cp, &t, [t3, t3, t3]),
            ]
        };
        let c = power(&bz, h);
        // |C′| lies between the smallest projection of its Bézier derivative points on the
        // middle one and the largest of their norms (the hodograph's convex hull).
        let pos = |v: V6| v.fixed_rows::<3>(0).into_owned();
        let hd =
            [pos(bz[1] - bz[0]), pos(bz[2] - bz[1]), pos(bz[3] - bz[2])].map(|v| v * (3.0 / h));
        let fastest = hd.iter().map(|v| v.norm()).fold(1.0, f64::max);
        let speed = (fastest * 1024.0).ceil() / 1024.0;
        let axis = hd[1].normalize();
        let slowest = hd
            .iter()
            .map(|v| v.dot(&axis))
            .fold(f64::INFINITY, f64::min);
        // The piece lies within about ±1.5h of its middle along the polyline: between the
        // arc positions of its first and last control points.
        let mid = s0 + (k as f64 + 0.5) * h;
        let chords_near = (poly.chord(mid - 2.0 * h), poly.chord(mid + 2.0 * h));
        // Control points d₃ … dₙ₋₁ lie on the polyline (arc s0 + (i − 1)h): a piece of four
        // of them lies in their convex hull, within L·Θ/4 of the polyline stretch of length
        // L = 3h and total turn Θ they span (the sagitta bound of a polyline): no sampling.
        let (c_lo, c_hi) = chords_near;
        let hull_bound = (3..=n.saturating_sub(4)).contains(&k)
            && slowest >= 0.5
            && spinning[c_hi + 1] == spinning[c_lo]
            && 3.0 * h * turn[c_lo + 1..=c_hi].iter().sum::<f64>() / 4.0 <= MARGIN * tol;
        if !hull_bound {
            // Samples enough that the deviation cannot peak unseen between two of them away
            // from a vertex: it rises at most |C″|·(Δ/2)²/2 over the nearer sample,
            // |C″| ≤ 6·|Δ²B|/h², and that must stay under half the check's 5 % margin.
            let d2 = pos(bz[0] - bz[1] * 2.0 + bz[2])
                .norm()
                .max(pos(bz[1] - bz[2] * 2.0 + bz[3]).norm());
            let samples = ((6.0 * d2 / (8.0 * 0.5 * (1.0 - MARGIN) * tol))
                .sqrt()
                .ceil() as usize)
                .clamp(2, 16);
            let near = &chords[c_lo..=c_hi];
            if let Err(bad) = off(&c, h, samples, near, tol, otol) {
                return Err(Split(split_vertex(&poly, s0 + k as f64 * h + bad, h)));
            }
        }
        pieces.push(Piece {
            len: h,
            c,
            speed,
            chords: chords_near,
            along: poly.chord(mid),
        });
    }
    Ok(Fitted { pieces })
}

/// The power form c₀ + c₁σ + c₂σ² + c₃σ³ on [0, h] of the cubic Bézier curve `bz`.
fn power(bz: &[V6; 4], h: f64) -> [V6; 4] {
    [
        bz[0],
        (bz[1] - bz[0]) * (3.0 / h),
        (bz[2] - bz[1] * 2.0 + bz[0]) * (3.0 / (h * h)),
        (bz[3] - bz[2] * 3.0 + bz[1] * 3.0 - bz[0]) / (h * h * h),
    ]
}

/// The vertex to split at for a deviation at arc length σ: the sharpest turn within 2h.
fn split_vertex(poly: &Polyline, sigma: f64, h: f64) -> usize {
    let m = poly.chords.len();
    let mut best = (f64::NEG_INFINITY, poly.chord(sigma).clamp(1, m - 1));
    for v in 1..m {
        if (poly.at[v] - sigma).abs() <= 2.0 * h {
            let turn = (poly.chords[v].d - poly.chords[v - 1].d).norm();
            if turn > best.0 {
                best = (turn, v);
            }
        }
    }
    best.1
}

/// σ within the piece of the first sample that strays beyond the tolerances from the
/// nearest of `near`, or whose speed |C′| is far from 1 (σ close to arc length; far from it
/// the parameter would distort the planner's grid and its geometric-jerk caps). Samples:
/// `samples` + 1 equally spaced, and where the piece crosses the bisector of each vertex
/// between `near` chords — the distance to a polyline peaks there with a kink (the nearer
/// chord changes), so equal spacing alone missed up to 0.0017 mm of a 17° corner.
fn off(
    c: &[V6; 4],
    len: f64,
    samples: usize,
    near: &[Chord],
    tol: f64,
    otol: f64,
) -> Result<(), f64> {
    let eval = |s: f64| {
        (
            c[0] + (c[1] + (c[2] + c[3] * s) * s) * s,
            c[1] + (c[2] * 2.0 + c[3] * (3.0 * s)) * s,
        )
    };
    let fine = |s: f64| {
        let (x, d1) = eval(s);
        let speed = d1.fixed_rows::<3>(0).norm();
        let mut best = (f64::INFINITY, 0.0);
        for ch in near {
            let rel = x - ch.a;
            let dp = ch.d.fixed_rows::<3>(0);
            let t = (rel.fixed_rows::<3>(0).dot(&dp) / dp.norm_squared()).clamp(0.0, ch.len);
            let off = rel - ch.d * t;
            let dist = off.fixed_rows::<3>(0).norm();
            if dist < best.0 {
                best = (dist, off.fixed_rows::<3>(3).amax());
            }
        }
        best.0 <= MARGIN * tol && best.1 <= MARGIN * otol && (0.5..=2.0).contains(&speed)
    };
    for i in 0..=samples {
        let s = len * i as f64 / samples as f64;
        if !fine(s) {
            return Err(s);
        }
    }
    let step = len / samples as f64;
    for w in near.windows(2) {
        // Between samples the kinked distance rises at most |C′|·sin(turn) ≤ 2·turn per σ
        // above the nearer sample: a gentle vertex cannot hide a peak (most of CAM).
        let turn = (w[1].d - w[0].d).fixed_rows::<3>(0).norm();
        if turn * step <= 0.5 * (1.0 - MARGIN) * tol {
            continue;
        }
        let v = w[1].a.fixed_rows::<3>(0).into_owned();
        let n = (w[0].d + w[1].d).fixed_rows::<3>(0).into_owned();
        let side = |s: f64| (eval(s).0.fixed_rows::<3>(0) - v).dot(&n);
        let (mut lo, mut hi) = (0.0, len);
        let (f0, f1) = (side(lo), side(hi));
        if f0 * f1 > 0.0 {
            continue;
        }
        // Bisection: the crossing to 2⁻¹⁶ of the piece (the side is monotone here: |C′| ≈ 1
        // and the turn is ≤ FIT_TURN); the distance's slope there is < 1.
        for _ in 0..16 {
            let mid = 0.5 * (lo + hi);
            if (side(mid) > 0.0) == (f1 > 0.0) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let s = 0.5 * (lo + hi);
        if !fine(s) {
            return Err(s);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Shape;

    fn chords(points: &[V6]) -> Vec<Chord> {
        points
            .windows(2)
            .map(|w| {
                let delta = w[1] - w[0];
                let len = delta.fixed_rows::<3>(0).norm();
                Chord {
                    a: w[0],
                    d: delta / len,
                    len,
                }
            })
            .collect()
    }

    fn arc_points(n: usize, r: f64, step: f64) -> Vec<V6> {
        (0..=n)
            .map(|i| {
                let t = i as f64 * step / r;
                V6::new(
                    r * t.sin(),
                    r * (1.0 - t.cos()),
                    -560.0,
                    0.001 * t,
                    0.0,
                    0.0,
                )
            })
            .collect()
    }

    #[test]
    fn spline_joins_its_end_chords_c2_and_its_pieces_c2() {
        let pts = arc_points(12, 40.0, 0.5);
        let ch = chords(&pts);
        let f = fit(&ch, 0.01, 0.002).expect("a gentle arc fits");
        assert_eq!(f.pieces.len(), ch.len() - 2);
        let jets: Vec<_> = f
            .pieces
            .iter()
            .map(|p| {
                (
                    Shape::Cubic { c: p.c, speed: 1.0 }.eval(0.0),
                    Shape::Cubic { c: p.c, speed: 1.0 }.eval(p.len),
                )
            })
            .collect();
        // Start: on the first chord, its direction, zero curvature.
        let s0 = ch[0].a + ch[0].d * ch[0].len;
        assert!((jets[0].0.x - s0).amax() < 1e-12);
        assert!((jets[0].0.d1 - ch[0].d).amax() < 1e-12);
        assert!(jets[0].0.d2.amax() < 1e-12);
        let (last, lc) = (jets.len() - 1, ch.len() - 1);
        let e = ch[lc].a;
        assert!((jets[last].1.x - e).amax() < 1e-12);
        assert!((jets[last].1.d1 - ch[lc].d).amax() < 1e-10);
        assert!(jets[last].1.d2.amax() < 1e-8);
        for w in jets.windows(2) {
            assert!((w[0].1.x - w[1].0.x).amax() < 1e-12);
            assert!((w[0].1.d1 - w[1].0.d1).amax() < 1e-10);
            assert!((w[0].1.d2 - w[1].0.d2).amax() < 1e-8);
        }
        // Curvature the arc's inside (no bump per chord); from the ends' 0 it settles within
        // three pieces (0 → 3 → 0.8 → 1 × 1/R: the end chord is kept straight up to P₁, so the
        // turn at P₁ is taken a little late); σ is arc length.
        for (n, p) in f.pieces.iter().enumerate() {
            for i in 0..=4 {
                let j = Shape::Cubic { c: p.c, speed: 1.0 }.eval(p.len * i as f64 / 4.0);
                let p1 = j.d1.fixed_rows::<3>(0).into_owned();
                let p2 = j.d2.fixed_rows::<3>(0).into_owned();
                let k = p1.cross(&p2).norm() / p1.norm().powi(3) * 40.0;
                assert!((p1.norm() - 1.0).abs() < 1e-3, "speed {}", p1.norm());
                if (3..last - 2).contains(&n) {
                    assert!((k - 1.0).abs() < 0.05, "curvature × R {k}");
                } else {
                    assert!(k < 3.1, "curvature × R {k}");
                }
            }
        }
    }

    #[test]
    fn rounded_coordinates_on_a_line_give_a_unit_speed_line() {
        // 0.12/0.13 mm chords of X rounded to 0.01 mm: straight, at unit speed.
        let pts: Vec<V6> = (0..=40)
            .map(|i| {
                V6::new(
                    (i as f64 * 0.125 * 100.0).round() / 100.0,
                    0.0,
                    -560.0,
                    0.0,
                    0.0,
                    0.0,
                )
            })
            .collect();
        let f = fit(&chords(&pts), 0.01, 0.002).expect("a line fits");
        for p in &f.pieces {
            for i in 0..=4 {
                let j = Shape::Cubic { c: p.c, speed: 1.0 }.eval(p.len * i as f64 / 4.0);
                assert!((j.d1[0] - 1.0).abs() < 1e-9 && j.d2.amax() < 1e-6 && j.d3.amax() < 1e-3);
            }
        }
    }

    #[test]
    fn uneven_chords_fit_and_sharp_corner_splits() {
        let mut pts = arc_points(10, 60.0, 0.4);
        // Uneven spacing: every other point moved along the curve.
        for (i, p) in pts.iter_mut().enumerate() {
            if i % 2 == 1 && i < 10 {
                let t = (i as f64 * 0.4 + 0.15) / 60.0;
                *p = V6::new(
                    60.0 * t.sin(),
                    60.0 * (1.0 - t.cos()),
                    -560.0,
                    0.0,
                    0.0,
                    0.0,
                );
            }
        }
        for p in &mut pts {
            p[3] = 0.0;
        }
        assert!(fit(&chords(&pts), 0.01, 0.002).is_ok());
        // A 40° corner at vertex 4 of a straight run: more than 0.01 mm off, split there.
        let mut pts: Vec<V6> = (0..=4)
            .map(|i| V6::new(i as f64 * 0.5, 0.0, -560.0, 0.0, 0.0, 0.0))
            .collect();
        let (s, c) = kinematics::units::rad(40.0).sin_cos();
        for i in 1..=4 {
            pts.push(V6::new(
                2.0 + c * 0.5 * i as f64,
                s * 0.5 * i as f64,
                -560.0,
                0.0,
                0.0,
                0.0,
            ));
        }
        assert_eq!(fit(&chords(&pts), 0.01, 0.002).unwrap_err(), Split(4));
    }

    #[test]
    fn blossom_of_equal_arguments_is_the_curve_point() {
        // Uniform knots: the curve at a knot is (d₀ + 4d₁ + d₂)/6.
        let d = [
            V6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            V6::new(1.0, 2.0, 0.0, 0.0, 0.0, 0.0),
            V6::new(2.0, 0.0, 1.0, 0.0, 0.0, 0.0),
            V6::new(3.0, 1.0, 0.0, 0.0, 0.0, 0.0),
        ];
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let p = blossom(&d, &t, [2.0, 2.0, 2.0]);
        assert!((p - (d[0] + d[1] * 4.0 + d[2]) / 6.0).amax() < 1e-12);
        let q = blossom(&d, &t, [3.0, 3.0, 3.0]);
        assert!((q - (d[1] + d[2] * 4.0 + d[3]) / 6.0).amax() < 1e-12);
    }

    /// The distance of `x` (position) to the nearest chord of the whole run.
    fn distance(x: &V6, ch: &[Chord]) -> f64 {
        ch.iter()
            .map(|c| {
                let rel = x - c.a;
                let t = rel
                    .fixed_rows::<3>(0)
                    .dot(&c.d.fixed_rows::<3>(0))
                    .clamp(0.0, c.len);
                (rel - c.d * t).fixed_rows::<3>(0).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 512, ..Default::default() })]
        /// Whatever a run looks like — chord lengths 0.02–3 mm, turns up to FIT_TURN,
        /// coordinates rounded like CAM output — a fit that is accepted stays within the
        /// tolerance everywhere (sampled 64 times per piece against every chord), joins its
        /// end chords and its pieces C², and its speed bound holds.
        #[test]
        fn an_accepted_fit_stays_within_tolerance(
            n in 4usize..40,
            step in 0.02f64..3.0,
            bend in -0.08f64..0.08,
            wobble in 0.0f64..0.05,
            seed in 0u64..1000,
            tol in 0.002f64..0.1,
            round in proptest::prop_oneof![proptest::strategy::Just(0.0), proptest::strategy::Just(0.01), proptest::strategy::Just(0.001)],
        ) {
            let mut pts = vec![V6::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0)];
            let (mut heading, mut r) = (0.0f64, seed);
            for i in 0..n {
                r = r.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let noise = ((r >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 2.0 * wobble;
                heading += bend + noise;
                let len = step * (1.0 + 0.5 * ((i * 7 % 5) as f64 / 4.0 - 0.5));
                let last = pts[pts.len() - 1];
                let mut q = last + V6::new(len * heading.cos(), len * heading.sin(), 0.0, 0.0, 0.0, 0.0);
                if round > 0.0 {
                    q[0] = (q[0] / round).round() * round;
                    q[1] = (q[1] / round).round() * round;
                }
                if (q - last).fixed_rows::<3>(0).norm() > 1e-6 {
                    pts.push(q);
                }
            }
            proptest::prop_assume!(pts.len() >= 5);
            let ch = chords(&pts);
            proptest::prop_assume!(ch.windows(2).all(|w| (w[1].d - w[0].d).norm() <= 2.0 * (crate::path::FIT_TURN / 2.0).sin()));
            if let Ok(f) = fit(&ch, tol, 0.002) {
                let mut prev: Option<crate::geom::Jet> = None;
                for p in &f.pieces {
                    let shape = Shape::Cubic { c: p.c, speed: p.speed };
                    let (a, b) = (shape.eval(0.0), shape.eval(p.len));
                    if let Some(e) = prev {
                        proptest::prop_assert!((e.x - a.x).amax() < 1e-9);
                        proptest::prop_assert!((e.d1 - a.d1).amax() < 1e-6);
                        proptest::prop_assert!((e.d2 - a.d2).amax() < 1e-3 * (1.0 + a.d2.amax()));
                    }
                    prev = Some(b);
                    for i in 0..=64 {
                        let j = shape.eval(p.len * i as f64 / 64.0);
                        let dev = distance(&j.x, &ch);
                        proptest::prop_assert!(dev <= tol, "deviation {} > {}", dev, tol);
                        let speed = j.d1.fixed_rows::<3>(0).norm();
                        proptest::prop_assert!(speed <= p.speed + 1e-9, "speed {} > bound {}", speed, p.speed);
                    }
                }
                let first = Shape::Cubic { c: f.pieces[0].c, speed: 1.0 }.eval(0.0);
                proptest::prop_assert!((first.d1 - ch[0].d).amax() < 1e-9 && first.d2.amax() < 1e-6);
            }
        }
    }
}
