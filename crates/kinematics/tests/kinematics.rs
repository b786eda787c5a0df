//! Kinematics against golden values, finite differences and round trips over the envelope.

use kinematics::{
    Arm, Cartesian, FkError, Geometry, Hexaglide, IkError, Joints, Kinematics, Limits, Pose,
    Violation,
};
use nalgebra::Vector6;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

mod conformance;

const HOME_Q: [f64; 6] = [
    -864.198926982,
    -853.725393319,
    -783.757453114,
    864.198926982,
    853.725393319,
    783.757453114,
];

fn machine() -> Hexaglide {
    Hexaglide::default_machine()
}

/// A pose of the nominal envelope: x ±250, y −170…230, z −680…−380 mm, angles ±20°.
fn envelope_pose(rng: &mut impl Rng) -> Pose {
    let deg = |r: &mut dyn FnMut() -> f64| r().to_radians();
    let mut a = || rng.random_range(-20.0..=20.0);
    let (aa, bb, cc) = (deg(&mut a), deg(&mut a), deg(&mut a));
    Pose::new(
        rng.random_range(-250.0..=250.0),
        rng.random_range(-170.0..=230.0),
        rng.random_range(-680.0..=-380.0),
        aa,
        bb,
        cc,
    )
}

#[test]
fn golden_home_joints() {
    let m = machine();
    let q = m.ik(&m.home_pose()).unwrap().joints;
    for i in 0..6 {
        assert!(
            (q[i] - HOME_Q[i]).abs() < 1e-8,
            "q{} = {:.9}, want {:.9}",
            i + 1,
            q[i],
            HOME_Q[i]
        );
    }
    assert_eq!(
        m.home_det_sign(),
        -1,
        "notes-mechanism.md §2: det J_x < 0 at home"
    );
}

#[test]
fn home_condition_number_matches_design() {
    let m = machine();
    let kappa = m.jacobians(&m.home_pose()).unwrap().condition(150.0);
    assert!(
        (kappa - 2.35).abs() < 0.01,
        "κ at home = {kappa}, DESIGN.md §3 says ≈ 2.35"
    );
}

#[test]
fn unreachable_names_the_arm_and_radicand() {
    let m = machine();
    // 1100 mm below the rails no 1000 mm arm reaches; arm 1 is checked first.
    let err = m
        .ik(&Pose::new(0.0, 0.0, -1100.0, 0.0, 0.0, 0.0))
        .unwrap_err();
    match err {
        IkError::Unreachable { arm, radicand } => {
            assert_eq!(arm.number(), 1);
            assert!(radicand < 0.0);
        }
        e => panic!("{e}"),
    }
    // Far to +y only the arms on the −500 rail fail first? Arm 1 reaches y = +900 − (−500)…
    let err = m
        .ik(&Pose::new(0.0, 1200.0, -300.0, 0.0, 0.0, 0.0))
        .unwrap_err();
    assert!(matches!(err, IkError::Unreachable { .. }), "{err}");
    assert_eq!(
        m.ik(&Pose::new(f64::NAN, 0.0, -500.0, 0.0, 0.0, 0.0)),
        Err(IkError::NotFinite)
    );
}

#[test]
fn type_i_margins_are_cosines_of_the_arm_rail_angle() {
    let m = machine();
    let sol = m.ik(&m.home_pose()).unwrap();
    let margins = sol.margins(&m);
    // Arm angles to the rails at home: 40.2° / 37.5° / 42.8° (notes-mechanism.md §2).
    for (i, deg) in [40.2f64, 37.5, 42.8].iter().enumerate() {
        assert!(
            (margins[i] - deg.to_radians().cos()).abs() < 2e-3,
            "arm {}: {}",
            i + 1,
            margins[i]
        );
    }
}

fn fd_pose_jacobian(m: &Hexaglide, p: &Pose) -> nalgebra::Matrix6<f64> {
    let h = 1e-6;
    let x = p.to_vector();
    let mut j = nalgebra::Matrix6::zeros();
    for c in 0..6 {
        let mut xp = x;
        let mut xm = x;
        xp[c] += h;
        xm[c] -= h;
        let qp = m.ik(&Pose::from_vector(&xp)).unwrap().joints;
        let qm = m.ik(&Pose::from_vector(&xm)).unwrap().joints;
        j.set_column(c, &((qp - qm) / (2.0 * h)));
    }
    j
}

#[test]
fn jacobians_match_finite_differences() {
    let m = machine();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for _ in 0..200 {
        let p = envelope_pose(&mut rng);
        let jac = m.jacobians(&p).unwrap();
        let fd = fd_pose_jacobian(&m, &p);
        let an = jac.pose_to_joint();
        assert!(
            (an - fd).amax() < 1e-5 * (1.0 + fd.amax()),
            "∂q/∂χ at {p:?}:\n{an}\n{fd}"
        );
        // J_q = diag(d_ix) with d_ix = −h_i·s_i.
        let sol = m.ik(&p).unwrap();
        for i in 0..6 {
            let h = m.geometry().arms[i].h;
            assert!((jac.jq[i] + h * sol.reach[i]).abs() < 1e-9);
        }
        // The twist Jacobian: a small twist [v; ω] moves the joints by J·[v; ω].
        let j = jac.twist_to_joint();
        let tw = Vector6::new(0.3, -0.2, 0.1, 2e-4, -1e-4, 3e-4) * 1e-3;
        let r1 = nalgebra::Rotation3::new(nalgebra::Vector3::new(tw[3], tw[4], tw[5])).into_inner()
            * p.rotation();
        let moved = Pose::from_rotation(p.pos + tw.fixed_rows::<3>(0), &r1, &p.angles);
        let dq = m.ik(&moved).unwrap().joints - sol.joints;
        assert!((dq - j * tw).amax() < 1e-9, "twist Jacobian at {p:?}");
    }
}

#[test]
fn path_derivatives_match_finite_differences() {
    let m = machine();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100 {
        let p0 = envelope_pose(&mut rng).to_vector();
        let d1 = Vector6::from_fn(|i, _| {
            if i < 3 {
                rng.random_range(-1.0..1.0)
            } else {
                rng.random_range(-0.01..0.01)
            }
        });
        let d2 = Vector6::from_fn(|i, _| {
            if i < 3 {
                rng.random_range(-0.1..0.1)
            } else {
                rng.random_range(-0.001..0.001)
            }
        });
        // χ(s) = χ0 + d1·s + d2·s²/2.
        let at = |s: f64| {
            m.ik(&Pose::from_vector(&(p0 + d1 * s + d2 * (s * s / 2.0))))
                .unwrap()
                .joints
        };
        let h = 1e-3;
        let fd1 = (at(h) - at(-h)) / (2.0 * h);
        let fd2 = (at(h) - at(0.0) * 2.0 + at(-h)) / (h * h);
        let an = m
            .path_derivatives(&Pose::from_vector(&p0), &d1, &d2)
            .unwrap();
        assert!((an.dq - fd1).amax() < 1e-6, "q′: {an:?} vs {fd1}");
        assert!((an.ddq - fd2).amax() < 1e-4, "q″: {} vs {fd2}", an.ddq);
    }
}

#[test]
fn cold_fk_converges_on_every_envelope_pose() {
    let m = machine();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut max_iter = 0;
    let mut worst = 0.0f64;
    for n in 0..10_000 {
        let p = envelope_pose(&mut rng);
        let q = m.ik(&p).unwrap().joints;
        let sol = m
            .fk(&q, &m.home_pose())
            .unwrap_or_else(|e| panic!("pose {n} {p:?}: {e}"));
        worst = worst.max(sol.pose.max_error(&p));
        max_iter = max_iter.max(sol.iterations);
    }
    assert!(worst <= 1e-9, "worst round-trip error {worst:e}");
    assert!(max_iter <= 10, "max iterations {max_iter}");
}

#[test]
fn warm_fk_takes_at_most_three_iterations() {
    let m = machine();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    for _ in 0..2000 {
        let p = envelope_pose(&mut rng);
        // The previous servo cycle: 1 µm and 1 µrad away.
        let prev = Pose::from_vector(
            &(p.to_vector() + Vector6::new(1e-3, -1e-3, 1e-3, 1e-6, -1e-6, 1e-6)),
        );
        let q = m.ik(&p).unwrap().joints;
        let sol = m.fk(&q, &prev).unwrap();
        assert!(
            sol.iterations <= 3,
            "{} iterations at {p:?}",
            sol.iterations
        );
        assert!(sol.pose.max_error(&p) <= 1e-9);
    }
}

#[test]
fn fk_errors_are_typed() {
    let m = machine();
    assert_eq!(
        m.fk(&Joints::repeat(f64::NAN), &m.home_pose()),
        Err(FkError::NotFinite)
    );
    // Sliders pulled 3 m apart on one rail: no pose exists.
    let mut q = m.home_joints();
    q[0] -= 3000.0;
    assert!(matches!(
        m.fk(&q, &m.home_pose()),
        Err(FkError::NoConvergence { .. })
    ));
    let bad_start = Pose::new(0.0, 0.0, -5000.0, 0.0, 0.0, 0.0);
    assert!(matches!(
        m.fk(&m.home_joints(), &bad_start),
        Err(FkError::BadStart(_))
    ));
}

#[test]
fn symmetric_geometry_is_singular_at_symmetric_poses() {
    // Middle pair in the symmetry plane, outer pairs mirrored in y (notes-mechanism.md §4 R1).
    let mut g = Geometry::default_machine();
    let b = [
        [-100.0, -180.0, 0.0],
        [-60.0, 0.0, -40.0],
        [-100.0, 180.0, 0.0],
    ];
    for (k, bk) in b.iter().enumerate() {
        g.arms[k].b = (*bk).into();
        g.arms[k + 3].b = [-bk[0], bk[1], bk[2]].into();
    }
    // Its home would be symmetric, hence singular: take the reference at an asymmetric pose.
    let reference = Pose::new(0.0, 50.0, -560.0, 0.05, 0.0, 0.0);
    let sym = Hexaglide::new(g, Limits::default_machine(), reference).unwrap();
    let def = machine();
    // Symmetric poses: y = 0, α = γ = 0, anything in x, z and β.
    for (x, z, b) in [
        (0.0, -560.0, 0.0),
        (40.0, -600.0, 0.1),
        (-120.0, -450.0, -0.2),
    ] {
        let pose = Pose::new(x, 0.0, z, 0.0, b, 0.0);
        let kappa = sym.jacobians(&pose).unwrap().condition(150.0);
        assert!(
            kappa > 1e10,
            "symmetric geometry, κ = {kappa:e} at {pose:?}"
        );
        let v = sym.check_pose(&pose);
        assert!(
            v.iter().any(|v| matches!(v, Violation::Condition { .. })),
            "{v:?}"
        );
        // The default geometry breaks the symmetry and is well conditioned there.
        assert!(def.jacobians(&pose).unwrap().condition(150.0) < 5.0);
        // The cheap bound never vouches for a pose the SVD rejects.
        assert!(!sym.jacobians(&pose).unwrap().condition_below(150.0, 10.0));
    }
}

/// `condition_below` is a sufficient test: wherever it passes, κ is below the limit, and it
/// passes on the well-conditioned poses of a program (so the SVD is rarely needed).
#[test]
fn condition_bound_implies_condition() {
    let m = machine();
    let mut passed = 0;
    let mut n = 0;
    for i in 0..400 {
        let f = i as f64;
        let pose = Pose::new(
            150.0 * (0.37 * f).sin(),
            150.0 * (0.53 * f).cos(),
            -560.0 + 80.0 * (0.29 * f).sin(),
            0.15 * (0.71 * f).sin(),
            0.15 * (0.43 * f).cos(),
            0.3 * (0.19 * f).sin(),
        );
        let Ok(j) = m.jacobians(&pose) else { continue };
        n += 1;
        let kappa = j.condition(150.0);
        for max in [2.0, 3.0, 5.0, 10.0] {
            if j.condition_below(150.0, max) {
                assert!(kappa <= max, "κ = {kappa} > {max} at {pose:?}");
                passed += usize::from(max == 10.0);
            }
        }
    }
    assert!(passed * 10 >= n * 9, "{passed} of {n}");
}
#[test]
fn workspace_check_lists_every_violation() {
    let m = machine();
    assert!(
        m.check_pose(&m.home_pose()).is_empty(),
        "{:?}",
        m.check_pose(&m.home_pose())
    );
    // Far along X: the +X sliders run off their travel.
    let v = m.check_pose(&Pose::new(600.0, 0.0, -560.0, 0.0, 0.0, 0.0));
    let travel: Vec<u8> = v
        .iter()
        .filter_map(|v| match v {
            Violation::Travel { arm, .. } => Some(arm.number()),
            _ => None,
        })
        .collect();
    assert_eq!(travel, vec![4, 5, 6], "{v:?}");
    // Near the reach limit: Type-I margin on some arm, and the cones open up.
    let v = m.check_pose(&Pose::new(0.0, 0.0, -930.0, 0.0, 0.0, 0.0));
    assert!(
        v.iter().any(|v| matches!(v, Violation::TypeI { .. })),
        "{v:?}"
    );
    assert!(
        v.iter().any(|v| matches!(v, Violation::Cone { .. })),
        "{v:?}"
    );
    // Unreachable: one IK violation naming the arm.
    let v = m.check_pose(&Pose::new(0.0, 0.0, -1100.0, 0.0, 0.0, 0.0));
    assert!(
        matches!(v[..], [Violation::Ik(IkError::Unreachable { arm, .. })] if arm == Arm::ALL[0]),
        "{v:?}"
    );
}

#[test]
fn carriage_distance_is_checked() {
    let g = Geometry::default_machine();
    let mut lim = Limits::default_machine();
    lim.rails[0].2 = 1800.0; // home spacing on rail 1 is ≈ 1728 mm
    let m = Hexaglide::new(g, lim, Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0)).unwrap();
    let v = m.check_pose(&m.home_pose());
    assert!(
        matches!(v[..], [Violation::Carriage { distance, .. }] if (distance - 1728.397853964).abs() < 1e-6),
        "{v:?}"
    );
}

#[test]
fn both_machines_pass_the_conformance_suite() {
    let m = machine();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let inside: Vec<Pose> = (0..50).map(|_| envelope_pose(&mut rng)).collect();
    conformance::conformance(&m, &inside, &Pose::new(0.0, 0.0, -1100.0, 0.0, 0.0, 0.0));
    conformance::conformance(
        &Cartesian::unlimited(),
        &inside,
        &Pose::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0),
    );
}

/// True if `p` is in the assembly mode of home (sign of det J_x): poses in the other mode are,
/// rightly, not found from home (FkError::AssemblyModeChanged).
fn same_mode(m: &Hexaglide, p: &Pose) -> bool {
    m.jacobians(p)
        .is_ok_and(|j| j.det_jx().signum() == m.home_det_sign() as f64)
}

#[test]
fn cold_fk_reaches_far_poses_by_continuation() {
    // Found by the round-trip property (CI, 2026-12-14): from home, Newton's method converged
    // to the other assembly mode (refused); the continuation fallback finds the pose itself.
    let m = machine();
    let tool = kinematics::Tool::new(100.0);
    let tcp = Pose::from_mm_deg([
        -225.7430931492465,
        -145.44716939767346,
        -763.793414313686,
        11.688355420109891,
        5.643977229631226,
        18.202181942753132,
    ]);
    let p = tcp.tcp_to_platform(tool);
    assert!(same_mode(&m, &p));
    let q = m.ik(&p).unwrap().joints;
    let sol = m.fk(&q, &m.home_pose()).unwrap();
    assert!(sol.pose.max_error(&p) <= 1e-9, "{:?}", sol);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    /// Any numbers at all, NaN and infinities included: an answer or a typed error, never a panic.
    #[test]
    fn no_panic_on_any_input(v in proptest::array::uniform6(proptest::num::f64::ANY),
                             w in proptest::array::uniform6(proptest::num::f64::ANY)) {
        let m = machine();
        let p = Pose::from_mm_deg(v);
        let _ = m.ik(&p);
        let _ = m.check_pose(&p);
        let _ = m.jacobians(&p).map(|j| j.condition(150.0));
        let _ = m.fk(&Joints::from(w), &m.home_pose());
        let _ = m.fk(&m.home_joints(), &p);
        // Finite but wild joints: the solver gives up cleanly.
        let q = Joints::from(v.map(|x| if x.is_finite() { x % 5000.0 } else { 0.0 }));
        if let Ok(sol) = m.fk(&q, &m.home_pose()) {
            prop_assert!(sol.residual <= 1e-8);
        }
    }

    #[test]
    fn ik_then_fk_round_trips(x in -250.0..250.0f64, y in -170.0..230.0f64, z in -680.0..-380.0f64,
                              a in -20.0..20.0f64, b in -20.0..20.0f64, c in -20.0..20.0f64) {
        let m = machine();
        let p = Pose::from_mm_deg([x, y, z, a, b, c]);
        prop_assume!(same_mode(&m, &p));
        let q = m.ik(&p).unwrap().joints;
        let sol = m.fk(&q, &m.home_pose()).unwrap();
        prop_assert!(sol.pose.max_error(&p) <= 1e-9, "{:?} → {:?}", p, sol);
    }

    #[test]
    fn tcp_ik_then_fk_round_trips(x in -250.0..250.0f64, y in -170.0..230.0f64, z in -780.0..-480.0f64,
                                  a in -20.0..20.0f64, b in -20.0..20.0f64, c in -20.0..20.0f64) {
        let m = machine();
        let tool = kinematics::Tool::new(100.0);
        let tcp = Pose::from_mm_deg([x, y, z, a, b, c]);
        prop_assume!(same_mode(&m, &tcp.tcp_to_platform(tool)));
        let q = m.ik(&tcp.tcp_to_platform(tool)).unwrap().joints;
        let back = m.fk(&q, &m.home_pose()).unwrap().pose.platform_to_tcp(tool);
        prop_assert!(back.max_error(&tcp) <= 1e-9);
    }
}
