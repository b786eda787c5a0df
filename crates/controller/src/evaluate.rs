//! Accuracy of an executed program: the contour error of the executed tool-tip path (forward
//! kinematics of the encoder feedback) against the commanded path, and the statistics the
//! summary and the JSON report show.
//!
//! Contour error is the distance from an executed point to the nearest point of the commanded
//! path — not to the point commanded at the same instant, which would count the following lag
//! as error (ISO 230-4 measures the path, not the timing). The commanded path is the polyline
//! through the planner's knots (1 ms apart: its chord error is far below a micrometre), searched
//! in a time window around the sample, which keeps the search O(1) per sample and prevents a
//! point from matching a later pass of the tool over the same place.

/// A sample of the tool tip: time (s) and position (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Trajectory time (s).
    pub t: f64,
    /// Position (mm).
    pub p: [f64; 3],
}

/// Distance from `p` to the segment a–b.
fn point_segment(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let t = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Contour error (mm) of every executed sample against the commanded polyline `reference`
/// (sorted by time), searching segments within `window` seconds of the sample's time.
pub fn contour_errors(reference: &[Sample], executed: &[Sample], window: f64) -> Vec<f64> {
    if reference.is_empty() {
        return vec![0.0; executed.len()];
    }
    let mut lo = 0;
    executed
        .iter()
        .map(|e| {
            while lo + 1 < reference.len() && reference[lo + 1].t < e.t - window {
                lo += 1;
            }
            let mut best = f64::INFINITY;
            let mut k = lo;
            while k < reference.len() && reference[k].t <= e.t + window {
                let a = &reference[k].p;
                let b = &reference[(k + 1).min(reference.len() - 1)].p;
                best = best.min(point_segment(&e.p, a, b));
                k += 1;
            }
            if best.is_finite() {
                best
            } else {
                point_segment(&e.p, &reference[lo].p, &reference[lo].p)
            }
        })
        .collect()
}

/// Maximum and root-mean-square of `v` (0 for an empty slice).
pub fn max_rms(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let max = v.iter().copied().fold(0.0, f64::max);
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    (max, rms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_along_the_path_is_not_contour_error() {
        // A straight line at 100 mm/s; the executed point lags 0.5 mm behind but stays on it,
        // then leaves it sideways by 3 µm.
        let reference: Vec<Sample> = (0..=100)
            .map(|k| Sample {
                t: k as f64 * 0.01,
                p: [k as f64, 0.0, 0.0],
            })
            .collect();
        let executed = [
            Sample {
                t: 0.5,
                p: [49.5, 0.0, 0.0],
            },
            Sample {
                t: 0.6,
                p: [59.5, 0.003, 0.0],
            },
        ];
        let e = contour_errors(&reference, &executed, 0.05);
        assert!(e[0] < 1e-12, "{e:?}");
        assert!((e[1] - 0.003).abs() < 1e-12, "{e:?}");
        assert_eq!(max_rms(&e).0, e[1]);
    }

    #[test]
    fn a_later_pass_over_the_same_place_is_not_matched() {
        // Out along x and back 1 mm higher: the return leg must not match the outbound leg.
        let mut reference: Vec<Sample> = (0..=10)
            .map(|k| Sample {
                t: k as f64,
                p: [k as f64, 0.0, 0.0],
            })
            .collect();
        reference.extend((0..=10).map(|k| Sample {
            t: 11.0 + k as f64,
            p: [10.0 - k as f64, 0.0, 1.0],
        }));
        let e = contour_errors(
            &reference,
            &[Sample {
                t: 16.0,
                p: [5.0, 0.0, 0.0],
            }],
            2.0,
        );
        assert!((e[0] - 1.0).abs() < 1e-12, "{e:?}");
    }
}
