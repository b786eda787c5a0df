//! Path primitives of the TCP pose χ = [x, y, z, α, β, γ] and their derivatives in the path
//! parameter σ: lines, helices (arcs are helices of zero pitch), G2 corner blends (piecewise
//! cubic between lines, quintic next to arcs) and the cubic pieces of fitted splines.
//!
//! Owns the closed-form jets (χ, χ′, χ″, χ‴) of each primitive and the TCP → platform map of
//! a jet for a tool of length L: P = T + R(θ)·[0, 0, L], P′ = T′ + R′·e_z·L, … (DESIGN.md §2).
//! Does not know feeds, limits or time. σ is arc length for lines and helices and a scaled
//! parameter for blends; nothing downstream needs |p′| = 1.
//!
//! Blend between lines (`Shape::Corner`): on σ ∈ [0, 2d], χ‴ = +(u₂ − u₁)/d² on the first half
//! and −(u₂ − u₁)/d² on the second (χ_c the corner, u₁, u₂ the 6-D line directions per unit
//! σ), so χ″ is a triangle from 0 up to (u₂ − u₁)/d and back: the blend joins its lines at
//! χ_c − d·u₁ and χ_c + d·u₂ with continuous χ′ and χ″ (G2, in position *and* orientation),
//! and its χ′ equals the lines' there exactly. Its midpoint is χ_c + d/6·(u₂ − u₁), the
//! farthest point from the corner, which sizes d for a tolerance ε. Bang-bang in χ‴, it has
//! the least peak |χ‴| (the geometric jerk at a given speed, which caps a corner's speed) of
//! the G2 blends between the same cuts: the quartic Bézier used before (control points
//! χ_c − d·u₁, χ_c − d/2·u₁, χ_c, χ_c + d/2·u₂, χ_c + d·u₂) peaks at 1.5× that, and 1.9×
//! within the same tolerance.
//!
//! Blend next to an arc: the quintic Hermite interpolant in σ of the jets (χ, χ′, χ″) at the
//! two cut points, one on each neighbour, so it joins both with continuous χ′ and χ″ (G2)
//! whatever their curvature; at a tangent join with a curvature step (line → tangent arc) it
//! turns the step into a ramp. It is sized by sampling its distance to the cut-away path
//! (`path.rs`), as no closed form bounds it.

use kinematics::{Pose, Vec3};
use nalgebra::Vector6;

/// A 6-vector: position (mm) and Euler angles (rad).
pub(crate) type V6 = Vector6<f64>;

/// χ and its first three σ-derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Jet {
    pub x: V6,
    pub d1: V6,
    pub d2: V6,
    pub d3: V6,
}

/// One primitive, evaluated on σ ∈ [0, len].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Shape {
    /// χ(σ) = c0 + σ·d.
    Line { c0: V6, d: V6 },
    /// p(φ) = c + r(φ)·(cos φ·u + sin φ·v) + k·φ·n with r(φ) = r0 + dr·φ and φ = w·σ;
    /// angles a0 + σ·da.
    Helix {
        c: Vec3,
        u: Vec3,
        v: Vec3,
        n: Vec3,
        r0: f64,
        dr: f64,
        k: f64,
        w: f64,
        a0: Vec3,
        da: Vec3,
    },
    /// A corner blend of two lines with unit-σ directions `u1`, `u2` meeting at `c`, on
    /// σ ∈ [0, 2d]: χ‴ = ±(u2 − u1)/d² (+ on the first half, − on the second), so χ″ rises
    /// linearly from 0 to (u2 − u1)/d at σ = d and falls back, and χ′ turns from u1 to u2.
    /// It starts at c − d·u1, ends at c + d·u2 and passes c + d·(u2 − u1)/6 midway. Of the C²
    /// blends spanning the same two cuts it has the least peak |χ‴|, the geometric jerk at a
    /// given speed (bang-bang in χ‴): 1/1.5 of the quartic Bézier's with control points
    /// c − d·u1, c − d·u1/2, c, c + d·u2/2, c + d·u2 (used before), whose χ‴ falls linearly
    /// from +1.5·(u2 − u1)/d² to −1.5·(u2 − u1)/d², and 1/1.9 of it within the same
    /// tolerance (its midpoint deviation is 3d/16·|u2 − u1|).
    Corner { c: V6, u1: V6, u2: V6, d: f64 },
    /// χ(σ) = c₀ + c₁σ + c₂σ² + c₃σ³: one piece of a fitted cubic B-spline (`fit.rs`), and
    /// an upper bound of its TCP speed |p′| (`fit::Piece::speed`), which its feed cap uses.
    Cubic { c: [V6; 4], speed: f64 },
    /// χ(σ) = Σ cₖσᵏ, k ≤ 5: a quintic blend next to an arc (`Shape::hermite5`), and an upper
    /// bound of its TCP speed |p′| for its feed cap (σ is not its arc length).
    Quintic { c: [V6; 6], speed: f64 },
}

/// A helix's radial direction e(φ) = u·cos φ + v·sin φ and its tangent e⊥(φ) = e′(φ).
fn frame(u: &Vec3, v: &Vec3, phi: f64) -> (Vec3, Vec3) {
    let (sn, cs) = phi.sin_cos();
    (u * cs + v * sn, v * cs - u * sn)
}

fn join(p: Vec3, a: Vec3) -> V6 {
    V6::new(p.x, p.y, p.z, a.x, a.y, a.z)
}

impl Shape {
    /// The jet at σ.
    pub fn eval(&self, s: f64) -> Jet {
        match *self {
            Shape::Line { c0, d } => Jet {
                x: c0 + d * s,
                d1: d,
                d2: V6::zeros(),
                d3: V6::zeros(),
            },
            Shape::Helix {
                c,
                u,
                v,
                n,
                r0,
                dr,
                k,
                w,
                a0,
                da,
            } => {
                let phi = w * s;
                let (e, ep) = frame(&u, &v, phi); // e(φ); e′ = e⊥, e⊥′ = −e
                let r = r0 + dr * phi;
                // d/dφ: p_φ = r′e + r·e⊥ + k·n; p_φφ = 2r′e⊥ − r·e; p_φφφ = −3r′e − r·e⊥.
                let p = c + e * r + n * (k * phi);
                let p1 = (e * dr + ep * r + n * k) * w;
                let p2 = (ep * (2.0 * dr) - e * r) * (w * w);
                let p3 = (e * (-3.0 * dr) - ep * r) * (w * w * w);
                Jet {
                    x: join(p, a0 + da * s),
                    d1: join(p1, da),
                    d2: join(p2, Vec3::zeros()),
                    d3: join(p3, Vec3::zeros()),
                }
            }
            Shape::Cubic { c, .. } => Jet {
                x: c[0] + (c[1] + (c[2] + c[3] * s) * s) * s,
                d1: c[1] + (c[2] * 2.0 + c[3] * (3.0 * s)) * s,
                d2: c[2] * 2.0 + c[3] * (6.0 * s),
                d3: c[3] * 6.0,
            },
            Shape::Quintic { c, .. } => Jet {
                x: c[0] + (c[1] + (c[2] + (c[3] + (c[4] + c[5] * s) * s) * s) * s) * s,
                d1: c[1]
                    + (c[2] * 2.0 + (c[3] * 3.0 + (c[4] * 4.0 + c[5] * (5.0 * s)) * s) * s) * s,
                d2: c[2] * 2.0 + (c[3] * 6.0 + (c[4] * 12.0 + c[5] * (20.0 * s)) * s) * s,
                d3: c[3] * 6.0 + (c[4] * 24.0 + c[5] * (60.0 * s)) * s,
            },
            Shape::Corner { c, u1, u2, d } => {
                let du = u2 - u1;
                let k = 1.0 / (d * d);
                if s <= d {
                    Jet {
                        x: c + u1 * (s - d) + du * (s * s * s * k / 6.0),
                        d1: u1 + du * (0.5 * s * s * k),
                        d2: du * (s * k),
                        d3: du * k,
                    }
                } else {
                    let r = (2.0 * d - s).max(0.0);
                    Jet {
                        x: c + u2 * (d - r) + du * (r * r * r * k / 6.0),
                        d1: u2 - du * (0.5 * r * r * k),
                        d2: du * (r * k),
                        d3: du * -k,
                    }
                }
            }
        }
    }
}

impl Shape {
    /// The quintic on σ ∈ [0, h] whose χ, χ′, χ″ are `a`'s at 0 and `b`'s at h (the quintic
    /// Hermite basis: with Δ the residue of the quadratic Taylor step from `a`, Δv and Δa those of
    /// its derivatives, c₃ = (10Δ − 4hΔv + h²Δa/2)/h³, c₄ = (−15Δ + 7hΔv − h²Δa)/h⁴,
    /// c₅ = (6Δ − 3hΔv + h²Δa/2)/h⁵).
    /// `speed` is 0: the caller bounds it (`path.rs`).
    pub fn hermite5(a: &Jet, b: &Jet, h: f64) -> Shape {
        let dx = b.x - (a.x + a.d1 * h + a.d2 * (0.5 * h * h));
        let dv = (b.d1 - (a.d1 + a.d2 * h)) * h;
        let da = (b.d2 - a.d2) * (h * h);
        let (h3, h4, h5) = (h * h * h, h * h * h * h, h * h * h * h * h);
        Shape::Quintic {
            c: [
                a.x,
                a.d1,
                a.d2 * 0.5,
                (dx * 10.0 - dv * 4.0 + da * 0.5) / h3,
                (dx * -15.0 + dv * 7.0 - da) / h4,
                (dx * 6.0 - dv * 3.0 + da * 0.5) / h5,
            ],
            speed: 0.0,
        }
    }

    /// The same primitive with its start moved to σ = `from` (σ keeps its scale). Lines and
    /// helices only: blends and spline pieces are never trimmed.
    pub fn trimmed(&self, from: f64) -> Shape {
        match *self {
            Shape::Line { c0, d } => Shape::Line {
                c0: c0 + d * from,
                d,
            },
            Shape::Helix {
                c,
                u,
                v,
                n,
                r0,
                dr,
                k,
                w,
                a0,
                da,
            } => {
                // φ → φ + φ₀: the frame turns by φ₀, the radius and the height advance.
                let phi = w * from;
                let (u1, v1) = frame(&u, &v, phi);
                Shape::Helix {
                    c: c + n * (k * phi),
                    u: u1,
                    v: v1,
                    n,
                    r0: r0 + dr * phi,
                    dr,
                    k,
                    w,
                    a0: a0 + da * from,
                    da,
                }
            }
            shape => shape,
        }
    }
}

/// The pose of a 6-vector.
pub(crate) fn pose(x: &V6) -> Pose {
    Pose::from_vector(x)
}

/// The 6-vector of a pose.
pub(crate) fn vec6(p: &Pose) -> V6 {
    p.to_vector()
}

/// R′·e_z and R″·e_z of R = Rx(α)·Ry(β)·Rz(γ) along a path, by the product rule with
/// F_k′ = F_k·K_k·θ_k′ and F_k″ = F_k·(K_k·θ_k″ + K_k²·θ_k′²) for each elementary factor
/// (K_k its generator). Only the third column is needed: R·e_z is the tool axis.
fn tool_axis_derivatives(a: &Vec3, a1: &Vec3, a2: &Vec3) -> (Vec3, Vec3, Vec3) {
    use kinematics::Mat3;
    let generator = |k: usize| match k {
        0 => Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        1 => Mat3::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0),
        _ => Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    let rot = |k: usize, t: f64| {
        let (s, c) = t.sin_cos();
        match k {
            0 => Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            1 => Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            _ => Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        }
    };
    let f: [Mat3; 3] = core::array::from_fn(|k| rot(k, a[k]));
    let f1: [Mat3; 3] = core::array::from_fn(|k| f[k] * generator(k) * a1[k]);
    let f2: [Mat3; 3] = core::array::from_fn(|k| {
        let g = generator(k);
        f[k] * (g * a2[k] + g * g * (a1[k] * a1[k]))
    });
    let r = f[0] * f[1] * f[2];
    let r1 = f1[0] * f[1] * f[2] + f[0] * f1[1] * f[2] + f[0] * f[1] * f1[2];
    let r2 = f2[0] * f[1] * f[2]
        + f[0] * f2[1] * f[2]
        + f[0] * f[1] * f2[2]
        + (f1[0] * f1[1] * f[2] + f1[0] * f[1] * f1[2] + f[0] * f1[1] * f1[2]) * 2.0;
    let ez = Vec3::z();
    (r * ez, r1 * ez, r2 * ez)
}

/// The platform pose, χ′ and χ″ of a TCP jet for a tool of `length` mm.
pub(crate) fn platform(jet: &Jet, length: f64) -> (Pose, V6, V6) {
    if length == 0.0 {
        return (pose(&jet.x), jet.d1, jet.d2);
    }
    let a = jet.x.fixed_rows::<3>(3).into_owned();
    let a1 = jet.d1.fixed_rows::<3>(3).into_owned();
    let a2 = jet.d2.fixed_rows::<3>(3).into_owned();
    let (z, z1, z2) = tool_axis_derivatives(&a, &a1, &a2);
    let mut x = jet.x;
    let mut d1 = jet.d1;
    let mut d2 = jet.d2;
    for i in 0..3 {
        x[i] += z[i] * length;
        d1[i] += z1[i] * length;
        d2[i] += z2[i] * length;
    }
    (pose(&x), d1, d2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of χ, χ′, χ″ must match χ′, χ″, χ‴.
    fn check_jet(shape: &Shape, len: f64) {
        let h = 1e-5 * len.max(1.0);
        for i in 1..10 {
            let s = len * i as f64 / 10.0;
            let (a, b, c) = (shape.eval(s - h), shape.eval(s), shape.eval(s + h));
            let scale = 1.0 + b.d1.amax() + b.d2.amax() + b.d3.amax();
            assert!(
                ((c.x - a.x) / (2.0 * h) - b.d1).amax() < 1e-6 * scale,
                "χ′ at {s}"
            );
            assert!(
                ((c.d1 - a.d1) / (2.0 * h) - b.d2).amax() < 1e-6 * scale,
                "χ″ at {s}"
            );
            assert!(
                ((c.d2 - a.d2) / (2.0 * h) - b.d3).amax() < 1e-5 * scale,
                "χ‴ at {s}"
            );
        }
    }

    #[test]
    fn helix_jet_matches_finite_differences() {
        check_jet(&helix(), 100.0);
    }

    #[test]
    fn corner_jet_matches_finite_differences_and_joins_g2() {
        let c = V6::new(0.0, 0.0, -500.0, 0.1, 0.0, 0.0);
        let u1 = V6::new(1.0, 0.0, 0.0, 0.001, 0.0, 0.0);
        let u2 = V6::new(0.0, 1.0, 0.0, 0.0, -0.002, 0.0);
        let d = 2.0;
        let shape = Shape::Corner { c, u1, u2, d };
        // Each half is one cubic; the jet is checked on both, away from the middle where χ‴
        // changes sign.
        check_jet(&shape, 0.9 * d);
        let start = shape.eval(0.0);
        let end = shape.eval(2.0 * d);
        assert!((start.x - (c - u1 * d)).amax() < 1e-12 && (end.x - (c + u2 * d)).amax() < 1e-12);
        assert!((start.d1 - u1).amax() < 1e-12 && start.d2.amax() < 1e-12);
        assert!((end.d1 - u2).amax() < 1e-12 && end.d2.amax() < 1e-12);
        // The halves meet in χ, χ′ and χ″ (C²); χ‴ is ±(u2 − u1)/d² on them.
        let (l, r) = (shape.eval(d), shape.eval(d + 1e-12));
        assert!((l.x - r.x).amax() < 1e-9 && (l.d1 - r.d1).amax() < 1e-9);
        assert!((l.d2 - r.d2).amax() < 1e-9);
        assert!((l.d3 - (u2 - u1) / (d * d)).amax() < 1e-12);
        assert!((r.d3 + (u2 - u1) / (d * d)).amax() < 1e-12);
        assert!((l.x - (c + (u2 - u1) * (d / 6.0))).amax() < 1e-12);
        // The second half mirrors the first: χ(2d − σ) − χ(σ) = (u1 + u2)·(d − σ); and its
        // jet matches finite differences too.
        for k in 1..10 {
            let sg = 0.1 * d * k as f64;
            let (a, b) = (shape.eval(sg), shape.eval(2.0 * d - sg));
            assert!((b.x - a.x - (u1 + u2) * (d - sg)).amax() < 1e-12);
            let (s, h) = (d + sg, 1e-5);
            let (m, o, p) = (shape.eval(s - h), shape.eval(s), shape.eval(s + h));
            assert!(((p.x - m.x) / (2.0 * h) - o.d1).amax() < 1e-6);
            assert!(((p.d1 - m.d1) / (2.0 * h) - o.d2).amax() < 1e-6);
            assert!(((p.d2 - m.d2) / (2.0 * h) - o.d3).amax() < 1e-5);
        }
    }

    fn helix() -> Shape {
        Shape::Helix {
            c: Vec3::new(1.0, 2.0, -500.0),
            u: Vec3::x(),
            v: Vec3::y(),
            n: Vec3::z(),
            r0: 20.0,
            dr: 0.3,
            k: 1.5,
            w: 0.04,
            a0: Vec3::new(0.1, 0.0, -0.1),
            da: Vec3::new(0.001, 0.002, 0.0),
        }
    }

    #[test]
    fn quintic_blend_matches_both_jets_and_finite_differences() {
        let a = helix().eval(30.0);
        let line = Shape::Line {
            c0: V6::new(5.0, -3.0, -498.0, 0.1, 0.05, -0.1),
            d: V6::new(0.6, 0.8, 0.0, 0.001, 0.0, 0.0),
        };
        let b = line.eval(2.0);
        let h = 7.5;
        let q = Shape::hermite5(&a, &b, h);
        check_jet(&q, h);
        let (start, end) = (q.eval(0.0), q.eval(h));
        for (x, y) in [(start.x, a.x), (start.d1, a.d1), (start.d2, a.d2)] {
            assert!((x - y).amax() < 1e-9, "start {x} vs {y}");
        }
        for (x, y) in [(end.x, b.x), (end.d1, b.d1), (end.d2, b.d2)] {
            assert!((x - y).amax() < 1e-9, "end {x} vs {y}");
        }
    }

    #[test]
    fn a_trimmed_helix_is_the_same_helix_shifted() {
        let full = helix();
        let cut = full.trimmed(12.5);
        for s in [0.0, 3.0, 40.0] {
            let (x, y) = (cut.eval(s), full.eval(s + 12.5));
            for (p, q) in [(x.x, y.x), (x.d1, y.d1), (x.d2, y.d2), (x.d3, y.d3)] {
                assert!((p - q).amax() < 1e-12, "at {s}: {p} vs {q}");
            }
        }
    }

    #[test]
    fn tool_offset_jet_matches_finite_differences() {
        let line = Shape::Line {
            c0: V6::new(0.0, 0.0, -600.0, 0.1, -0.2, 0.3),
            d: V6::new(0.5, 0.5, 0.0, 0.002, 0.001, -0.003),
        };
        let helix = Shape::Helix {
            c: Vec3::new(0.0, 0.0, -600.0),
            u: Vec3::x(),
            v: Vec3::y(),
            n: Vec3::z(),
            r0: 30.0,
            dr: 0.0,
            k: 0.0,
            w: 1.0 / 30.0,
            a0: Vec3::new(0.1, 0.2, 0.0),
            da: Vec3::new(0.003, -0.002, 0.001),
        };
        for shape in [line, helix] {
            let h = 1e-4;
            let (_, d1, d2) = platform(&shape.eval(10.0), 120.0);
            let (pa, _, d2a) = platform(&shape.eval(10.0 - h), 120.0);
            let (pb, _, d2b) = platform(&shape.eval(10.0 + h), 120.0);
            let fd1 = (pb.to_vector() - pa.to_vector()) / (2.0 * h);
            assert!((fd1 - d1).amax() < 1e-6, "{fd1} vs {d1}");
            let (_, d1a, _) = platform(&shape.eval(10.0 - h), 120.0);
            let (_, d1b, _) = platform(&shape.eval(10.0 + h), 120.0);
            assert!(((d1b - d1a) / (2.0 * h) - d2).amax() < 1e-6);
            let _ = (d2a, d2b);
        }
    }
}
