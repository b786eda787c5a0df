//! Closed-form fits of rigid frames and fixtures to point sets.
//!
//! Owns the best rigid alignment of two point sets (Kabsch 1976 / Arun, Huang & Blostein 1987:
//! SVD of the cross-covariance, with the reflection fix) and the least-squares plane through
//! points (smallest eigenvector of their covariance). They give the optimiser its start values
//! (registration, cup centres, planes) and the validation its "after best-fit rigid alignment"
//! (notes-mechanism.md §7.3). Tests: unit tests below.

use kinematics::{Mat3, Vec3};

/// A rigid transform x ↦ R·x + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// Rotation.
    pub r: Mat3,
    /// Translation (mm).
    pub t: Vec3,
}

impl Rigid {
    /// The identity.
    pub fn identity() -> Rigid {
        Rigid {
            r: Mat3::identity(),
            t: Vec3::zeros(),
        }
    }

    /// R·x + t.
    pub fn apply(&self, x: &Vec3) -> Vec3 {
        self.r * x + self.t
    }
}

fn centroid(p: &[Vec3]) -> Vec3 {
    p.iter().fold(Vec3::zeros(), |a, b| a + b) / p.len().max(1) as f64
}

/// The rigid transform T minimising Σ‖T(from_k) − to_k‖². Needs ≥ 3 non-collinear pairs for a
/// unique answer; with fewer it still returns a (non-unique) minimiser.
pub fn best_rigid(from: &[Vec3], to: &[Vec3]) -> Rigid {
    let (ca, cb) = (centroid(from), centroid(to));
    let mut h = Mat3::zeros();
    for (a, b) in from.iter().zip(to) {
        h += (a - ca) * (b - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Rigid {
            r: Mat3::identity(),
            t: cb - ca,
        };
    };
    let v = vt.transpose();
    // Reflection fix: det(V·Uᵀ) must be +1.
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Mat3::from_diagonal(&Vec3::new(1.0, 1.0, d)) * u.transpose();
    Rigid { r, t: cb - r * ca }
}

/// The least-squares plane n·x = d through `points` (|n| = 1; n's sign chosen so that n·`hint`
/// ≥ 0).
pub fn best_plane(points: &[Vec3], hint: &Vec3) -> (Vec3, f64) {
    let c = centroid(points);
    let mut cov = Mat3::zeros();
    for p in points {
        cov += (p - c) * (p - c).transpose();
    }
    let eig = cov.symmetric_eigen();
    let k = eig.eigenvalues.imin();
    let mut n: Vec3 = eig.eigenvectors.column(k).into_owned();
    if n.dot(hint) < 0.0 {
        n = -n;
    }
    (n, n.dot(&c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_rigid_recovers_a_transform() {
        let r = crate::sensitivity::rotation(&Vec3::new(0.3, -0.5, 2.0));
        let t = Vec3::new(1500.0, -800.0, 300.0);
        let a: Vec<Vec3> = (0..7)
            .map(|k| {
                let k = k as f64;
                Vec3::new(100.0 * k.sin(), 50.0 * k, -20.0 * k * k)
            })
            .collect();
        let b: Vec<Vec3> = a.iter().map(|x| r * x + t).collect();
        let fit = best_rigid(&a, &b);
        assert!((fit.r - r).amax() < 1e-12);
        assert!((fit.t - t).amax() < 1e-9);
    }

    #[test]
    fn best_plane_recovers_a_plane() {
        let n = Vec3::new(0.2, -0.3, 0.9).normalize();
        let (u, v) = (
            n.cross(&Vec3::x()).normalize(),
            n.cross(&Vec3::y()).normalize(),
        );
        let pts: Vec<Vec3> = (0..9)
            .map(|k| n * 42.0 + u * (k as f64 * 13.0) + v * ((k * k) as f64))
            .collect();
        let (m, d) = best_plane(&pts, &Vec3::z());
        assert!((m - n).amax() < 1e-12 && (d - 42.0).abs() < 1e-9);
    }
}
