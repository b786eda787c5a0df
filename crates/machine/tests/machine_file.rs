//! The machine file: the default loads and matches DESIGN.md §3; every kind of error names the
//! file, line and column of the offending value.

use kinematics::{Geometry, Hexaglide, IkError};
use machine::{DEFAULT_TOML, LoadErrorKind, Machine};

/// The default text with the first occurrence of `from` (after `after`) replaced by `to`.
fn edit(after: &str, from: &str, to: &str) -> String {
    let start = DEFAULT_TOML
        .find(after)
        .unwrap_or_else(|| panic!("{after:?} not in the default file"));
    let at = start
        + DEFAULT_TOML[start..]
            .find(from)
            .unwrap_or_else(|| panic!("{from:?} not after {after:?}"));
    format!(
        "{}{}{}",
        &DEFAULT_TOML[..at],
        to,
        &DEFAULT_TOML[at + from.len()..]
    )
}

/// Loads `text`, expecting an error at the 1-based line of the first line containing `marker`.
#[track_caller]
fn error_at(text: &str, marker: &str) -> machine::LoadError {
    let err = Machine::from_toml(text, "bad.toml").expect_err("the file must be refused");
    let line = text
        .lines()
        .position(|l| l.contains(marker))
        .expect("marker present")
        + 1;
    assert_eq!(err.file, "bad.toml");
    assert_eq!(err.line, line, "{err}");
    assert!(err.column >= 1);
    assert!(
        err.source_line().contains(marker),
        "{err}: {:?}",
        err.source_line()
    );
    err
}

#[test]
fn default_matches_the_design() {
    let m = machine::default_machine();
    assert_eq!(m.name, "hexaglide-default");
    assert_eq!(m.geometry(), &Geometry::default_machine());
    assert_eq!(m.kinematics, Hexaglide::default_machine());
    assert!((m.cartesian_limits.feed - 20000.0 / 60.0).abs() < 1e-12);
    assert!((m.cartesian_limits.angular_velocity - 90f64.to_radians()).abs() < 1e-15);
    assert_eq!(m.mcu.servo_rate, 5000);
    assert_eq!(m.mcu.dac_bits, 12);
    assert!((m.encoder.resolution - 0.001).abs() < 1e-15);
    assert!((m.drive.full_scale_velocity - 600.0).abs() < 1e-12);
    // Op-amp: V_out = (V_dac − 1.65)·20/3.3 spans ±10 V over 0 … 3.3 V.
    assert!(((3.3 - m.mcu.opamp_offset) * m.mcu.opamp_gain - 10.0).abs() < 1e-6);
}

#[test]
fn frame_conventions_are_reported() {
    let m = machine::default_machine();
    let c: Vec<(&str, bool)> = m
        .frame_conventions()
        .iter()
        .map(|c| (c.name, c.holds))
        .collect();
    assert_eq!(
        c,
        vec![
            ("S2 = 0", true),
            ("S3z = 0", true),
            ("B2z = B3z = B5z", false),
            ("B2y = B5y", true)
        ]
    );
}

#[test]
fn unknown_key() {
    let text = edit("[[joint]]\nid = 2", "arm_length", "arm_lenght");
    let err = error_at(&text, "arm_lenght");
    assert!(
        matches!(&err.kind, LoadErrorKind::Syntax(m) if m.contains("arm_lenght")),
        "{err}"
    );
}

#[test]
fn syntax_error() {
    let text = edit("[limits.joint]", "velocity = 500.0", "velocity = 500.0.0");
    error_at(&text, "velocity = 500.0.0");
}

#[test]
fn wrong_type() {
    let text = edit("[mcu]", "servo_rate = 5000", "servo_rate = \"fast\"");
    error_at(&text, "servo_rate = \"fast\"");
}

#[test]
fn duplicated_joint() {
    let text = edit("[[joint]]\nid = 5", "id = 5", "id = 4");
    let err = Machine::from_toml(&text, "bad.toml").unwrap_err();
    assert_eq!(err.kind, LoadErrorKind::DuplicateJoint(4));
    // The second `id = 4` is the culprit.
    let second = text.match_indices("id = 4").nth(1).unwrap().0;
    assert_eq!(err.line, text[..second].matches('\n').count() + 1);
    assert_eq!(err.column, 6);
}

#[test]
fn missing_joint() {
    let start = DEFAULT_TOML.find("[[joint]]\nid = 6").unwrap();
    let end = start + DEFAULT_TOML[start..].find("[cones]").unwrap();
    let text = format!("{}{}", &DEFAULT_TOML[..start], &DEFAULT_TOML[end..]);
    let err = Machine::from_toml(&text, "bad.toml").unwrap_err();
    assert_eq!(err.kind, LoadErrorKind::MissingJoint(6));
    assert!(err.line > 1);
}

#[test]
fn joint_id_out_of_range() {
    let text = edit("[[joint]]\nid = 6", "id = 6", "id = 7");
    let err = error_at(&text, "id = 7");
    assert_eq!(err.kind, LoadErrorKind::JointId(7));
}

#[test]
fn non_positive_length() {
    let text = edit(
        "[[joint]]\nid = 3",
        "arm_length = 1000.0",
        "arm_length = -1000.0",
    );
    let err = error_at(&text, "arm_length = -1000.0");
    assert_eq!(
        err.kind,
        LoadErrorKind::NonPositive {
            key: "arm_length",
            value: -1000.0
        }
    );
    assert_eq!(err.column, 14);
    let text = edit("[encoder]", "resolution = 0.001", "resolution = 0.0");
    error_at(&text, "resolution = 0.0");
}

#[test]
fn bad_branch() {
    let text = edit("[[joint]]\nid = 2", "branch = -1", "branch = 0");
    let err = error_at(&text, "branch = 0");
    assert_eq!(err.kind, LoadErrorKind::Branch(0));
}

#[test]
fn empty_travel() {
    let text = edit(
        "[[joint]]\nid = 4",
        "travel = [-1300.0, 1300.0]",
        "travel = [1300.0, -1300.0]",
    );
    error_at(&text, "travel = [1300.0, -1300.0]");
}

#[test]
fn rail_mismatch() {
    let text = edit("[[joint]]\nid = 4", "rail = 1", "rail = 2");
    let err = Machine::from_toml(&text, "bad.toml").unwrap_err();
    assert!(
        matches!(err.kind, LoadErrorKind::RailMismatch { joint: 4, .. }),
        "{err}"
    );
}

#[test]
fn unreachable_home() {
    let text = edit(
        "[home]",
        "pose = [0.0, 0.0, -560.0",
        "pose = [0.0, 0.0, -1200.0",
    );
    let err = error_at(&text, "pose = [0.0, 0.0, -1200.0");
    assert!(
        matches!(
            err.kind,
            LoadErrorKind::HomeUnreachable(IkError::Unreachable { .. })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("arm 1"), "{err}");
}

#[test]
fn home_outside_limits() {
    let text = edit(
        "[home]",
        "pose = [0.0, 0.0, -560.0",
        "pose = [0.0, 0.0, -930.0",
    );
    let err = error_at(&text, "pose = [0.0, 0.0, -930.0");
    assert!(matches!(err.kind, LoadErrorKind::HomeViolates(_)), "{err}");
    assert!(err.to_string().contains("Type-I"), "{err}");
}

#[test]
fn unknown_kinematics() {
    let text = edit("kinematics", "\"hexaglide\"", "\"hexapod\"");
    error_at(&text, "\"hexapod\"");
}

#[test]
fn missing_file_is_an_io_error() {
    let err = Machine::load(std::path::Path::new("/nonexistent/machine.toml")).unwrap_err();
    assert!(matches!(err.kind, LoadErrorKind::Io(_)));
}

#[test]
fn geometry_is_written_back_in_place() {
    let m = machine::default_machine();
    let mut g = *m.geometry();
    g.arms[2].s.x += 0.125;
    g.arms[4].b.z -= 0.3;
    g.arms[0].l = 1000.0625;
    let text = m.toml_with_geometry(&g);
    let back = Machine::from_toml(&text, "calibrated.toml").unwrap();
    assert_eq!(back.geometry(), &g);
    // Only the three edited values changed: the rest of the file, comments included, is intact.
    let changed: Vec<(&str, &str)> = DEFAULT_TOML
        .lines()
        .zip(text.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 3, "{changed:#?}");
    assert_eq!(
        m.toml_with_geometry(m.geometry()).lines().count(),
        DEFAULT_TOML.lines().count()
    );
}

/// `[planner] accel_share` is optional (the planner's default where absent) and must lie in
/// (0, 1].
#[test]
fn accel_share_is_optional_and_bounded() {
    assert_eq!(machine::default_machine().planner.accel_share, None);
    let with = |v: &str| {
        edit(
            "[planner]",
            "servo_period = 0.001",
            &format!("servo_period = 0.001\naccel_share = {v}"),
        )
    };
    let m = Machine::from_toml(&with("0.7"), "ok.toml").expect("0.7 is in range");
    assert_eq!(m.planner.accel_share, Some(0.7));
    let m = Machine::from_toml(&with("1.0"), "ok.toml").expect("1 is in range");
    assert_eq!(m.planner.accel_share, Some(1.0));
    for bad in ["0.0", "1.5", "-0.5"] {
        let text = with(bad);
        let err = error_at(&text, &format!("accel_share = {bad}"));
        assert!(
            matches!(
                err.kind,
                LoadErrorKind::OutOfRange {
                    key: "accel_share",
                    ..
                }
            ),
            "{err}"
        );
    }
}
