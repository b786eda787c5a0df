//! Properties every [`Kinematics`] implementation must hold (notes-style.md §2.13).

use kinematics::{Kinematics, Pose};
use nalgebra::Vector6;

/// IK∘FK round trips, ∂q/∂χ against finite differences, path derivatives consistent with
/// ∂q/∂χ, and `Err` (never NaN) outside.
pub fn conformance<K: Kinematics>(k: &K, inside: &[Pose], outside: &Pose) {
    for p in inside {
        let q = k.inverse(p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        let sol = k.forward(&q, &k.home()).expect("cold FK converges");
        assert!(sol.pose.max_error(p) <= 1e-9, "IK∘FK at {p:?}: {sol:?}");
        let j = k.pose_jacobian(p).unwrap();
        let h = 1e-6;
        for c in 0..6 {
            let mut xp = p.to_vector();
            let mut xm = xp;
            xp[c] += h;
            xm[c] -= h;
            let fd = (k.inverse(&Pose::from_vector(&xp)).unwrap()
                - k.inverse(&Pose::from_vector(&xm)).unwrap())
                / (2.0 * h);
            assert!(
                (j.column(c) - fd).amax() < 1e-5,
                "{} column {c} at {p:?}",
                k.name()
            );
        }
        let d1 = Vector6::new(1.0, 0.5, -0.3, 0.01, -0.02, 0.005);
        let pd = k.path_derivatives(p, &d1, &Vector6::zeros()).unwrap();
        assert!((pd.dq - j * d1).amax() < 1e-9, "q′ = ∂q/∂χ·χ′ at {p:?}");
        assert!(k.check(p, &mut |_| {}).is_some());
    }
    assert!(k.inverse(outside).is_err(), "unreachable: Err, never NaN");
    let mut seen = 0;
    assert!(k.check(outside, &mut |_| seen += 1).is_none());
    assert_eq!(seen, 1);
}
