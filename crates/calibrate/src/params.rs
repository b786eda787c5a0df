//! The 42 geometric parameters by name, and the gauge parameters each set-up holds at nominal.
//!
//! Owns parameter naming (`S2x`, `B5z`, `l4`; the order of `Geometry::to_params`: per arm
//! S_x S_y S_z B_x B_y B_z l) and the gauge choice. The choice follows DESIGN.md §2 and
//! notes-mechanism.md §7.2: position-type data (TCP positions, cups, planes) cannot see a
//! translation of the base frame nor its rotation about the rail axis X (4 freedoms) and, with a
//! single tool length, the orientation of the platform frame about the TCP (3 freedoms). Holding
//! S2x, S2y, S2z, S3z (base) and B2x, B3z, B5z (platform) fixes those 7 for the default machine;
//! with two tool lengths only the rotation about the tool axis stays free, fixed by B2x.

/// Number of geometric parameters (DESIGN.md §2).
pub const PARAMS: usize = 42;

/// S2x, S2y, S2z: hold a translation of the base frame.
pub const GAUGE_BASE_TRANSLATION: [usize; 3] = [7, 8, 9];
/// S3z: holds a rotation of the base frame about the rail axis X.
pub const GAUGE_BASE_ROTATION_X: usize = 16;
/// B3z, B5z: hold a tilt of the platform frame (the spindle-axis direction).
pub const GAUGE_PLATFORM_TILT: [usize; 2] = [19, 33];
/// B2x: holds a rotation of the platform frame about its z (tool) axis.
pub const GAUGE_PLATFORM_SPIN: usize = 10;

/// The name of parameter `i` (0-based, `Geometry::to_params` order), e.g. `S2x`, `B5z`, `l4`.
pub fn param_name(i: usize) -> String {
    let arm = i / 7 + 1;
    match i % 7 {
        0 => format!("S{arm}x"),
        1 => format!("S{arm}y"),
        2 => format!("S{arm}z"),
        3 => format!("B{arm}x"),
        4 => format!("B{arm}y"),
        5 => format!("B{arm}z"),
        _ => format!("l{arm}"),
    }
}

/// The index of a parameter name as [`param_name`] writes it (case-insensitive).
pub fn param_index(name: &str) -> Option<usize> {
    (0..PARAMS).find(|&i| param_name(i).eq_ignore_ascii_case(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_gauge_names_match_design() {
        for i in 0..PARAMS {
            assert_eq!(param_index(&param_name(i)), Some(i));
        }
        let gauge: Vec<String> = GAUGE_BASE_TRANSLATION
            .iter()
            .chain([GAUGE_BASE_ROTATION_X, GAUGE_PLATFORM_SPIN].iter())
            .chain(GAUGE_PLATFORM_TILT.iter())
            .map(|&i| param_name(i))
            .collect();
        assert_eq!(gauge, ["S2x", "S2y", "S2z", "S3z", "B2x", "B3z", "B5z"]);
        assert_eq!(param_index("l6"), Some(41));
        assert_eq!(param_index("X9"), None);
    }
}
