//! Golden transcripts: each `tests/data/canon/*.ngc` pinned to what
//! `hexaglide canon` prints (`cargo insta review` accepts changes). The
//! snapshots were checked call for call against LinuxCNC 2.9's `rs274`
//! (`tests/oracle.rs` compares such programs when it is installed).

/// The one function that calls the API: transcript plus the error, if any.
fn canon(src: &str) -> String {
    let mut setup = gcode::Setup::default();
    setup
        .load_tool_table("T1 P1 Z0.1 D0\nT2 P2 Z0.25 D0\n")
        .expect("tool table");
    let t = gcode::transcript("test.ngc", src, &setup);
    match t.error {
        None => t.text,
        Some(e) => format!("{}error: {}:{}: {e}\n", t.text, e.span.line, e.span.col),
    }
}

#[test]
fn canon_transcripts() {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/canon"));
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("tests/data/canon")
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for path in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "ngc"))
    {
        let src = std::fs::read_to_string(path).expect("test program");
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("file name");
        insta::assert_snapshot!(name, canon(&src));
    }
}

#[test]
fn error_names_line_and_column() {
    let out = canon("g21 g0 x0\ng1 x[1 + ] y2\nm2\n");
    assert!(
        out.ends_with("error: 2:10: bad number format (conversion failed) parsing ''\n"),
        "{out}"
    );
}

#[test]
fn unsupported_is_an_error_not_a_skip() {
    let out = canon("g0 x0\ng33.1 z-1 k1\nm2\n");
    assert!(out.contains("error: 2:1: unsupported: G33/G33.1"), "{out}");
}

#[test]
fn check_finds_errors_before_anything_runs() {
    let setup = gcode::Setup::default();
    let err = gcode::check("p.ngc", "g0 x1\ng0 x2\ng2 x3\nm2\n", &setup).unwrap_err();
    assert_eq!(err.span.line, 3);
    assert_eq!(gcode::check("p.ngc", "g0 x1\nm2\n", &setup), Ok(14));
}

#[test]
fn positions_are_machine_millimetres() {
    // G20, G55 offset and 90° rotation: the op carries machine mm.
    let src = "g20 g10 l2 p2 x1 y0 r90\ng55 g0 x1 y0\nm2\n";
    let ops: Vec<gcode::Canon> = gcode::Interpreter::new("p", src, gcode::Setup::default())
        .collect::<Result<_, _>>()
        .expect("runs");
    let end = ops
        .iter()
        .find_map(|c| match c.op {
            gcode::Op::StraightTraverse(p) => Some(p),
            _ => None,
        })
        .expect("a traverse");
    assert!(
        (end.x() - 25.4).abs() < 1e-9 && (end.y() - 25.4).abs() < 1e-9,
        "{end:?}"
    );
}

#[test]
fn endless_loops_stop_at_the_line_limit() {
    let setup = gcode::Setup {
        line_limit: Some(1000),
        ..gcode::Setup::default()
    };
    let err = gcode::check("p", "o1 while [1]\no1 endwhile\nm2\n", &setup).unwrap_err();
    assert_eq!(err.kind, gcode::ErrorKind::LineLimit(1000));
}

/// The moves (op debug text) an interpreter yields for `src`, up to its end or first error.
fn moves(src: &str) -> Vec<String> {
    let setup = gcode::Setup {
        machine_units: gcode::Units::Mm,
        ..gcode::Setup::default()
    };
    gcode::Interpreter::new("t.ngc", src, setup)
        .map_while(Result::ok)
        .filter(|c| {
            matches!(
                c.op,
                gcode::Op::StraightFeed(_)
                    | gcode::Op::StraightTraverse(_)
                    | gcode::Op::ArcFeed { .. }
            )
        })
        .map(|c| format!("{:?}", c.op))
        .collect()
}

#[test]
fn the_modal_block_carries_the_state_to_a_fresh_interpreter() {
    let first = "G20\nG91 G91.1 G18 G55 F12.5 S3000 G64 P0.002 Q0.001\nG1 X1 Z1\n";
    let setup = gcode::Setup {
        machine_units: gcode::Units::Mm,
        ..gcode::Setup::default()
    };
    let mut it = gcode::Interpreter::new("t.ngc", first, setup);
    for c in it.by_ref() {
        if c.is_err() {
            break;
        }
    }
    let block = it.modal_block();
    assert_eq!(
        block, "G20\nG91 G91.1 G18 G94 F12.5 S3000 G55 G64 P0.002 Q0.001\n",
        "{block}"
    );
    // The next line means the same after the block as after the first program.
    let next = "G1 X1 Z-2\nG2 X1 Z1 I1 K0\n";
    let whole = moves(&format!("{first}{next}M2\n"));
    let fresh = moves(&format!("G20 G90 G55 G0 X1 Z1\n{block}{next}M2\n"));
    // The fresh run starts where the first program ended, so the same moves follow.
    assert_eq!(whole.len(), 3);
    assert_eq!(fresh.len(), 3);
    assert_eq!(whole[1..], fresh[1..], "{whole:?}\n{fresh:?}");
    let g93 = "G21 G90 G93 G61\nG1 X1 F2\n";
    let mut it = gcode::Interpreter::new("t.ngc", g93, gcode::Setup::default());
    for c in it.by_ref() {
        if c.is_err() {
            break;
        }
    }
    assert_eq!(it.modal_block(), "G21\nG90 G91.1 G17 G93 G54 G61\n");
}
