//! Calibration end to end on simulated campaigns of the default machine: ranks per model
//! (notes-mechanism.md §7.2), recovery of a perturbed geometry with and without noise, the
//! accuracy targets of issue 8 (§7.3), unidentifiable set-ups, and pose planning.
//!
//! Every campaign is seeded (ChaCha): the figures are reproducible. `--nocapture` prints them.

use calibrate::simulate::{SimOptions, Simulation, simulate, truth_errors};
use calibrate::{CalibError, Fit, Frame, Model, Motion, Setup, analyse, fit};
use kinematics::Hexaglide;

fn campaign(opt: SimOptions) -> (Hexaglide, Simulation) {
    let base = Hexaglide::default_machine();
    let sim = simulate(&base, &opt).expect("simulation");
    (base, sim)
}

/// (identifiable structural parameters with all 42 free, gauge-fixed rank, unknowns).
fn ranks(opt: SimOptions) -> (usize, usize, usize, Vec<Motion>) {
    let (base, sim) = campaign(opt.clone());
    let setup = Setup::new(opt.model, opt.frame, &sim.fit);
    let id = analyse(&base, &setup, &sim.fit).expect("analysis");
    (id.all_free.2, id.rank, id.unknowns, id.gauge)
}

fn opts(model: Model, frame: Frame, tools: &[f64]) -> SimOptions {
    SimOptions {
        model,
        frame,
        poses: 40,
        validation: 1,
        tools: tools.to_vec(),
        seed: 3,
        ..SimOptions::default()
    }
}

#[test]
fn ranks_per_measurement_model() {
    use Motion::*;
    // Scenario A: full pose in the machine frame — all 42, no gauge.
    let (s, r, n, g) = ranks(opts(Model::Pose, Frame::Machine, &[0.0]));
    assert_eq!((s, r, n), (42, 42, 42));
    assert!(g.is_empty(), "{g:?}");
    // B: full pose in an external frame — 38 (base translation + rotation about X lost).
    let (s, r, n, g) = ranks(opts(Model::Pose, Frame::Instrument, &[0.0]));
    assert_eq!((s, r, n), (38, 44, 44));
    assert_eq!(
        g,
        [
            BaseTranslation(0),
            BaseTranslation(1),
            BaseTranslation(2),
            BaseRotation(0)
        ]
    );
    // C: TCP position in the machine frame — 39 (the platform orientation is invisible).
    let (s, r, n, g) = ranks(opts(Model::Position, Frame::Machine, &[0.0]));
    assert_eq!((s, r, n), (39, 39, 39));
    assert_eq!(
        g,
        [
            PlatformRotation(0),
            PlatformRotation(1),
            PlatformRotation(2)
        ]
    );
    // D: TCP position in the instrument frame — 35, gauge-fixed 35 + 6 registration.
    let (s, r, n, g) = ranks(opts(Model::Position, Frame::Instrument, &[0.0]));
    assert_eq!((s, r, n), (35, 41, 41));
    assert_eq!(g.len(), 7, "{g:?}");
    // G: two tool lengths — 37: only the spin about the tool axis stays hidden.
    let (s, r, n, g) = ranks(opts(Model::Position, Frame::Instrument, &[0.0, 200.0]));
    assert_eq!((s, r, n), (37, 43, 43));
    assert!(g.contains(&PlatformRotation(2)) && !g.contains(&PlatformRotation(0)));
    // E: six cups, ten orientations each — 35.
    let mut cups = opts(Model::Constraint, Frame::Machine, &[100.0]);
    cups.poses = 60;
    let (s, r, n, g) = ranks(cups);
    assert_eq!((s, r, n), (35, 35 + 18, 35 + 18));
    assert_eq!(g.len(), 7, "{g:?}");
    // F: three planes — 35.
    let mut planes = opts(Model::Constraint, Frame::Machine, &[100.0]);
    (planes.cups, planes.planes, planes.poses) = (0, 3, 90);
    let (s, r, n, _) = ranks(planes);
    assert_eq!((s, r, n), (35, 35 + 9, 35 + 9));
}

/// 60 poses planned by `calibrate::plan` (2000 candidates beyond the working box, ±20°).
fn planned(model: Model, frame: Frame, tools: &[f64]) -> Vec<(kinematics::Pose, f64)> {
    let base = Hexaglide::default_machine();
    calibrate::plan(
        &base,
        &calibrate::PlanOptions {
            model,
            frame,
            poses: 60,
            candidates: 2000,
            tools: tools.to_vec(),
            seed: 4,
            ..calibrate::PlanOptions::default()
        },
    )
    .expect("plan")
    .poses
}

fn run(opt: SimOptions, align: bool) -> (Fit, [(f64, f64); 3]) {
    let (base, sim) = campaign(opt.clone());
    let f = fit(&base, &sim.fit, opt.frame).expect("fit");
    let before = truth_errors(&sim.truth, &base, &sim.validation_poses, 200.0, align).unwrap();
    let after = truth_errors(&sim.truth, &f.machine, &sim.validation_poses, 200.0, align).unwrap();
    println!(
        "{:?}/{:?} tools {:?}, {} poses, noise {} mm: validation TCP error mean/max \
         {:.1}/{:.1} µm → {:.1}/{:.1} µm; 200 mm down the tool {:.1}/{:.1} µm; {} evaluations",
        opt.model,
        opt.frame,
        opt.tools,
        opt.poses,
        opt.noise,
        before.tcp.0 * 1e3,
        before.tcp.1 * 1e3,
        after.tcp.0 * 1e3,
        after.tcp.1 * 1e3,
        after.down.0 * 1e3,
        after.down.1 * 1e3,
        f.evaluations
    );
    (f, [before.tcp, after.tcp, after.down])
}

#[test]
fn recovers_a_perturbed_geometry_without_noise() {
    // Full pose: the identified geometry is the true one.
    let opt = SimOptions {
        model: Model::Pose,
        frame: Frame::Machine,
        noise: 0.0,
        encoder_noise: 0.0,
        poses: 30,
        validation: 30,
        seed: 11,
        ..SimOptions::default()
    };
    let (base, sim) = campaign(opt.clone());
    let f = fit(&base, &sim.fit, Frame::Machine).expect("fit");
    let truth = sim.truth.geometry().to_params();
    for c in &f.changes {
        assert!(
            (c.identified - truth[c.index]).abs() < 1e-6,
            "{}: {} vs {}",
            c.name,
            c.identified,
            truth[c.index]
        );
    }
    assert!(f.after.max() < 1e-6 && f.before.max() > 0.1);
    // Position in an instrument frame: the TCP is exact after the gauge alignment.
    let (_, e) = run(
        SimOptions {
            noise: 0.0,
            encoder_noise: 0.0,
            poses: 40,
            validation: 30,
            seed: 12,
            ..SimOptions::default()
        },
        true,
    );
    assert!(e[0].1 > 0.1 && e[1].1 < 1e-5, "{e:?}");
}

#[test]
fn full_pose_60_poses_10_um() {
    // 60 D-optimal poses, validated on 200 random poses inside the working box (±15°).
    let planned = planned(Model::Pose, Frame::Machine, &[0.0]);
    let (f, e) = run(
        SimOptions {
            model: Model::Pose,
            frame: Frame::Machine,
            poses: 60,
            validation: 200,
            planned: Some(planned),
            seed: 1,
            ..SimOptions::default()
        },
        false,
    );
    assert!(
        e[0].1 > 0.1,
        "nominal error should be hundreds of µm: {e:?}"
    );
    // Issue 8: ≤ 10 µm max (seeds 1–4 give 4.2 µm mean, ≤ 9.5 µm max: a thin margin).
    assert!(e[1].1 <= 0.010, "{e:?}");
    // The weighted residual RMS matches the noise: the model is complete.
    assert!(f.residual_rms.1 < 0.012, "{:?}", f.residual_rms);
}

#[test]
fn position_target_60_poses_10_um() {
    // Random poses in the working box (the notes' set-up) meet the target too.
    let (_, e) = run(
        SimOptions {
            poses: 60,
            validation: 200,
            seed: 22,
            ..SimOptions::default()
        },
        true,
    );
    assert!(e[1].0 <= 0.010 && e[1].1 <= 0.060, "{e:?}");
    // Planned poses: seeds 1–4 give 3.6 µm mean, ≤ 9.8 µm max.
    let (_, e) = run(
        SimOptions {
            poses: 60,
            validation: 200,
            planned: Some(planned(Model::Position, Frame::Instrument, &[0.0])),
            seed: 1,
            ..SimOptions::default()
        },
        true,
    );
    assert!(e[1].0 <= 0.010 && e[1].1 <= 0.060, "{e:?}");
}

#[test]
fn two_tool_lengths_target_and_the_tool_axis() {
    // Planned poses (random ones reach 52.7 µm max on one of four seeds).
    let tools = [0.0, 200.0];
    let (f, e) = run(
        SimOptions {
            poses: 60,
            validation: 200,
            tools: tools.to_vec(),
            planned: Some(planned(Model::Position, Frame::Instrument, &tools)),
            seed: 1,
            ..SimOptions::default()
        },
        true,
    );
    assert_eq!(f.identifiability.all_free.2, 37);
    assert!(e[1].1 <= 0.040, "{e:?}");
    // With two tool lengths the spindle axis is calibrated too.
    assert!(e[2].1 <= 0.040, "{e:?}");
}

#[test]
fn constraint_cups_identify_the_geometry() {
    let (f, e) = run(
        SimOptions {
            model: Model::Constraint,
            frame: Frame::Machine,
            poses: 60,
            validation: 60,
            cups: 6,
            tools: vec![100.0],
            seed: 24,
            ..SimOptions::default()
        },
        true,
    );
    assert_eq!(f.identifiability.all_free.2, 35);
    // Cups see only the local variation of the error around each cup (the platform turns about
    // the TCP), so the validation on other cups extrapolates: about 3× better than nominal
    // here, against 25× for position data (report of issue 8).
    assert!(e[1].0 < e[0].0 / 2.0, "{e:?}");
    // The fit itself reaches the seating noise (10 µm per coordinate).
    assert!(f.after.rms() < 0.025, "{}", f.after.rms());
}

#[test]
fn unidentifiable_setups_are_reported_not_converged() {
    // Pure translations (no tilt): b_i = P + B_i − S_i, so only B_i − S_i can be seen.
    let mut flat = SimOptions {
        poses: 60,
        validation: 1,
        seed: 5,
        ..SimOptions::default()
    };
    flat.envelope.tilt = 0.0;
    let (base, sim) = campaign(flat);
    match fit(&base, &sim.fit, Frame::Instrument) {
        Err(CalibError::Unidentifiable(id)) => {
            assert!(!id.full_rank(), "{}", id.summary());
            let words = id.summary();
            eprintln!("{words}");
            assert!(
                words.contains("NOT identifiable") && words.contains("S1x"),
                "{words}"
            );
        }
        other => panic!("expected Unidentifiable, got {other:?}"),
    }
    // One plane: full numerical rank, but combinations known only to tens of mm
    // (notes-mechanism.md §7.2 F: at least two planes).
    let (base, sim) = campaign(SimOptions {
        model: Model::Constraint,
        frame: Frame::Machine,
        poses: 80,
        validation: 1,
        cups: 0,
        planes: 1,
        seed: 5,
        ..SimOptions::default()
    });
    match fit(&base, &sim.fit, Frame::Machine) {
        Err(CalibError::Unidentifiable(id)) => {
            assert!(id.weakest > calibrate::MAX_UNCERTAINTY, "{}", id.summary());
            assert!(id.summary().contains("known only to"), "{}", id.summary());
        }
        other => panic!("expected Unidentifiable, got {other:?}"),
    }
    // Position data with no gauge parameter held: the 7 gauge motions, named in words.
    let (base, sim) = campaign(SimOptions {
        poses: 40,
        validation: 1,
        seed: 6,
        ..SimOptions::default()
    });
    let setup = Setup::new(Model::Position, Frame::Instrument, &sim.fit).all_free();
    match calibrate::fit_setup(&base, setup, &sim.fit) {
        Err(CalibError::Unidentifiable(id)) => {
            assert_eq!((id.rank, id.unknowns), (41, 48));
            let words = id.deficient.join("\n");
            assert!(words.contains("spindle-axis direction"), "{words}");
            assert!(
                words.contains("translation of the base frame along X"),
                "{words}"
            );
        }
        other => panic!("expected Unidentifiable, got {other:?}"),
    }
}

#[test]
fn planned_poses_beat_random_poses() {
    let base = Hexaglide::default_machine();
    let plan = calibrate::plan(
        &base,
        &calibrate::PlanOptions {
            poses: 20,
            candidates: 120,
            passes: 1,
            seed: 9,
            ..calibrate::PlanOptions::default()
        },
    )
    .expect("plan");
    assert_eq!(plan.poses.len(), 20);
    assert!(plan.identifiability.full_rank());
    assert!(
        plan.identifiability.o1 > 1.2 * plan.random_o1,
        "planned O1 {} vs random {}",
        plan.identifiability.o1,
        plan.random_o1
    );
    for (tcp, l) in &plan.poses {
        let p = tcp.tcp_to_platform(kinematics::Tool::new(*l));
        assert!(base.check_pose(&p).is_empty(), "{p:?}");
    }
}
