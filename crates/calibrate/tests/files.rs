//! Measurement files: the formats round-trip, and bad files get every bad line with its line
//! and column; rows the model cannot use (too few, unreachable) are named by line.

use calibrate::io::{ParseErrorKind, parse, parse_poses, write, write_poses};
use calibrate::simulate::{SimOptions, simulate};
use calibrate::{CalibError, Frame, Model, Observed, fit};
use kinematics::Hexaglide;

fn sim(model: Model, frame: Frame, tools: Vec<f64>, poses: usize) -> Vec<calibrate::Measurement> {
    let base = Hexaglide::default_machine();
    let opt = SimOptions {
        model,
        frame,
        poses,
        validation: 1,
        tools,
        cups: 2,
        seed: 2,
        ..SimOptions::default()
    };
    simulate(&base, &opt).expect("simulation").fit
}

#[test]
fn every_format_round_trips() {
    for (model, frame, tools) in [
        (Model::Pose, Frame::Machine, vec![120.0]),
        (Model::Position, Frame::Instrument, vec![0.0, 200.0]),
        (Model::Constraint, Frame::Machine, vec![100.0]),
    ] {
        let rows = sim(model, frame, tools, 12);
        let text = write(&rows, "a header\nof two lines");
        assert!(text.starts_with("# a header\n# of two lines\n"));
        let back = parse(&text, model, 0.0).expect("parses");
        assert_eq!(back.len(), rows.len());
        for (a, b) in rows.iter().zip(&back) {
            assert!((a.q - b.q).amax() < 1e-6, "{model:?}");
            assert!((a.tool - b.tool).abs() < 1e-6);
            match (a.observed, b.observed) {
                (Observed::Pose(p), Observed::Pose(q)) => assert!(p.max_error(&q) < 1e-6),
                (Observed::Point(p), Observed::Point(q)) => assert!((p - q).amax() < 1e-6),
                (Observed::Fixture(f), Observed::Fixture(g)) => assert_eq!(f, g),
                other => panic!("{other:?}"),
            }
        }
    }
    let poses = vec![(
        kinematics::Pose::from_mm_deg([1.0, 2.0, -500.0, 3.0, -4.0, 5.0]),
        50.0,
    )];
    let back = parse_poses(&write_poses(&poses, "plan"), 0.0).unwrap();
    assert!(back[0].0.max_error(&poses[0].0) < 1e-6 && back[0].1 == 50.0);
}

#[test]
fn without_a_tool_column_the_default_tool_applies() {
    let rows = parse("1 2 3 4 5 6 7 8 9 # comment\n", Model::Position, 75.0).unwrap();
    assert_eq!(rows[0].tool, 75.0);
    assert_eq!(rows[0].line, 1);
    let rows = parse("\n# c\n1 2 3 4 5 6 7 8 9 10\n", Model::Position, 75.0).unwrap();
    assert_eq!((rows[0].tool, rows[0].line), (10.0, 3));
}

#[test]
fn bad_files_get_every_bad_line_with_line_and_column() {
    let text = "# q1..q6 x y z\n\
                1 2 3 4 5 6 7 8 9\n\
                1 2 3 4 5 6 7 8\n\
                1 2 3 four 5 6 7 8 9\n\
                1 2 3 4 5 6 7 8 inf\n";
    let e = parse(text, Model::Position, 0.0).unwrap_err().0;
    assert_eq!(e.len(), 3, "{e:?}");
    assert_eq!((e[0].line, e[0].column), (3, 1));
    assert!(matches!(
        e[0].kind,
        ParseErrorKind::Columns { found: 8, .. }
    ));
    assert_eq!((e[1].line, e[1].column), (4, 7));
    assert_eq!(e[1].kind, ParseErrorKind::NotANumber("four".into()));
    assert_eq!(&text[e[1].span.clone()], "four");
    assert_eq!((e[2].line, e[2].column), (5, 17));
    assert_eq!(e[2].kind, ParseErrorKind::NotFinite("inf".into()));
    // Fixtures must be c<k> or p<k>.
    let e = parse("1 2 3 4 5 6 x1\n", Model::Constraint, 0.0)
        .unwrap_err()
        .0;
    assert_eq!(e[0].kind, ParseErrorKind::Fixture("x1".into()));
    // Pose rows have 12 or 13 columns; an empty file is an error too.
    let e = parse("1 2 3 4 5 6 7 8 9\n", Model::Pose, 0.0)
        .unwrap_err()
        .0;
    assert!(matches!(
        e[0].kind,
        ParseErrorKind::Columns { found: 9, .. }
    ));
    let e = parse("# nothing\n\n", Model::Pose, 0.0).unwrap_err().0;
    assert_eq!(e[0].kind, ParseErrorKind::Empty);
}

#[test]
fn too_few_rows_and_unreachable_rows_are_named() {
    let base = Hexaglide::default_machine();
    let rows = sim(Model::Position, Frame::Instrument, vec![0.0], 12);
    match fit(&base, &rows[..10], Frame::Instrument) {
        Err(CalibError::TooFewMeasurements {
            rows: 10,
            unknowns: 41,
            needed: 14,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // A pose row 3 m below the rails: no arm reaches it.
    let mut text = write(&sim(Model::Pose, Frame::Machine, vec![0.0], 12), "");
    text += "-864 -853 -783 864 853 783 0 0 -3000 0 0 0\n";
    let rows = parse(&text, Model::Pose, 0.0).unwrap();
    let last = rows.last().unwrap().line;
    match fit(&base, &rows, Frame::Machine) {
        Err(CalibError::Unreachable { line, .. }) => assert_eq!(line, last),
        other => panic!("{other:?}"),
    }
    // Joint readings no forward kinematics can explain (sliders crossed far apart).
    let bad = "5000 -5000 5000 -5000 5000 -5000 1 2 3\n";
    let pos = parse(
        &(write(&sim(Model::Position, Frame::Instrument, vec![0.0], 20), "") + bad),
        Model::Position,
        0.0,
    )
    .unwrap();
    let last = pos.last().unwrap().line;
    match fit(&base, &pos, Frame::Instrument) {
        Err(CalibError::Fk { line, .. }) => assert_eq!(line, last),
        other => panic!("{other:?}"),
    }
}

#[test]
fn nonsense_options_are_errors_not_panics() {
    let base = Hexaglide::default_machine();
    let mut opt = SimOptions {
        poses: 5,
        validation: 1,
        ..SimOptions::default()
    };
    opt.envelope.tilt = f64::NAN;
    assert!(matches!(simulate(&base, &opt), Err(CalibError::Option(_))));
    opt.envelope.tilt = 0.1;
    opt.noise = -1.0;
    assert!(matches!(simulate(&base, &opt), Err(CalibError::Option(_))));
    opt.noise = 0.01;
    opt.perturb = f64::NAN;
    assert!(simulate(&base, &opt).is_err());
    let plan = calibrate::PlanOptions {
        poses: 10,
        candidates: 5,
        ..calibrate::PlanOptions::default()
    };
    assert!(matches!(
        calibrate::plan(&base, &plan),
        Err(CalibError::Option(_))
    ));
}
