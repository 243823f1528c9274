//! Issue #14's acceptance on model 1, end to end on the simulated cell (CNN perception): with
//! an injected calibration error the tool check measures the offset (against the sim's truth),
//! the corrected run keeps the wall whole and removes what the error-free run removes, the same
//! run without the correction shows the failure, and an error past the limit stops the
//! procedure before the first cut with the cautery never on.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::scene::{InjectedErrors, PoseError, Scene};
use carina_trial::TrialOptions;
use carina_trial::sim::{SimTrial, run_scene};
use carina_workflow::{Ended, Stage};

fn model_1() -> Scene {
    Scene::load(carina_core::fixtures::scene_path("model_1")).unwrap()
}

fn trial(scene: Scene) -> SimTrial {
    let out = tempfile::tempdir().unwrap();
    let opts = TrialOptions {
        quiet: true,
        ..TrialOptions::default()
    };
    run_scene(scene, "model_1 (test)", out.path(), &opts).unwrap()
}

fn with_errors(errors: InjectedErrors, correct: bool, limit_m: Option<f64>) -> Scene {
    let mut s = model_1();
    s.errors = errors;
    s.planner.tool_correction = correct;
    if let Some(l) = limit_m {
        s.supervisor.tool_offset_limit_m = l;
    }
    s
}

fn resectable_pct(t: &SimTrial) -> f64 {
    t.summary.outcome.resectable_tumor_removed_pct
}

/// The tool check's measured offset minus the truth (mm).
fn estimate_error_mm(t: &SimTrial) -> f64 {
    t.truths[0]
        .tool_offset_error_mm
        .expect("a tool check with a truth")
}

/// Cycles whose snapshot judged the previous cut, and how many of those it flagged.
fn executed_cut_checks(t: &SimTrial) -> (usize, usize) {
    let all = || t.report.cycles.iter().chain(t.report.unfinished.iter());
    (
        all().filter(|c| c.executed_cut.is_some()).count(),
        all().filter(|c| c.executed_cut_flagged).count(),
    )
}

#[test]
fn a_hand_eye_error_is_measured_and_corrected_and_does_harm_uncorrected() {
    let baseline = trial(model_1());
    assert!(
        baseline.report.ended.is_complete(),
        "{:?}",
        baseline.report.ended
    );
    // 1 mm along z: the camera places the tissue 1 mm off in height.
    let he = InjectedErrors {
        hand_eye: PoseError {
            translation_m: [0.0, 0.0, 0.001],
            rotation_rad: [0.0; 3],
        },
        ..InjectedErrors::default()
    };
    let fixed = trial(with_errors(he, true, None));
    assert!(fixed.report.ended.is_complete(), "{:?}", fixed.report.ended);
    let o = &fixed.summary.outcome;
    assert!(!o.perforated);
    assert_eq!(o.healthy_volume_removed_mm3, 0.0, "{o:?}");
    assert!(
        (resectable_pct(&fixed) - resectable_pct(&baseline)).abs() <= 5.0,
        "{} vs {}",
        resectable_pct(&fixed),
        resectable_pct(&baseline)
    );
    assert!(estimate_error_mm(&fixed) < 0.3, "{:?}", fixed.truths[0]);
    // Re-imaged, the cuts of the error-free and the corrected runs lie on their plans.
    for t in [&baseline, &fixed] {
        let (judged, flagged) = executed_cut_checks(t);
        assert!(judged >= 3 && flagged == 0, "{:?}", t.summary.workflow);
    }

    let raw = trial(with_errors(he, false, None));
    let r = &raw.summary.outcome;
    assert!(
        r.healthy_volume_removed_mm3 > 0.0 || r.perforated,
        "uncorrected, the error should cut into the wall: {r:?}"
    );
    // The snapshots after the uncorrected cuts see them deeper than planned, by most of the
    // injected millimetre, and flag them (the plan compared with itself cannot).
    let (_, flagged) = executed_cut_checks(&raw);
    assert!(flagged >= 1, "{:?}", raw.summary.workflow);
    let deepest = raw
        .report
        .cycles
        .iter()
        .filter_map(|c| c.executed_cut.map(|e| e.median_m))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(deepest > 0.0005 && deepest < 0.0015, "{deepest}");
}

#[test]
fn a_one_degree_hand_eye_rotation_is_corrected_once_a_person_accepts_its_offset() {
    // 1° at the camera is ≈ 10 mm at the tissue 0.6 m away: over the default 2 mm limit,
    // which stops for a person; the run here stands for the person who accepts it.
    let rot = InjectedErrors {
        hand_eye: PoseError {
            translation_m: [0.0; 3],
            rotation_rad: [1.0_f64.to_radians(), 0.0, 0.0],
        },
        ..InjectedErrors::default()
    };
    let stopped = trial(with_errors(rot, true, None));
    assert!(
        matches!(
            stopped.report.ended,
            Ended::Stopped {
                cycle: 0,
                stage: Stage::ToolCheck,
                ..
            }
        ),
        "{:?}",
        stopped.report.ended
    );
    let fixed = trial(with_errors(rot, true, Some(0.015)));
    assert!(fixed.report.ended.is_complete(), "{:?}", fixed.report.ended);
    assert!(!fixed.summary.outcome.perforated);
    assert!(estimate_error_mm(&fixed) < 0.3, "{:?}", fixed.truths[0]);
    let raw = trial(with_errors(rot, false, Some(0.015)));
    assert!(raw.summary.outcome.perforated, "{:?}", raw.summary.outcome);
}

#[test]
fn a_five_millimetre_error_stops_before_the_first_cut_with_the_cautery_never_on() {
    let big = InjectedErrors {
        hand_eye: PoseError {
            translation_m: [0.005, 0.0, 0.0],
            rotation_rad: [0.0; 3],
        },
        ..InjectedErrors::default()
    };
    let t = trial(with_errors(big, true, None));
    assert!(
        matches!(
            t.report.ended,
            Ended::Stopped {
                cycle: 0,
                stage: Stage::ToolCheck,
                ..
            }
        ),
        "{:?}",
        t.report.ended
    );
    assert!(t.report.cycles.is_empty());
    let unfinished = t.report.unfinished.as_ref().unwrap();
    assert_eq!(unfinished.energized_s, 0.0);
    assert!(!unfinished.stage_clock_s.contains_key(&Stage::Resect));
    assert_eq!(t.summary.outcome.tumor_volume_removed_pct, 0.0);
    let check = unfinished.tool_check.unwrap();
    assert!((check.offset_norm_m() - 0.005).abs() < 3e-4, "{check:?}");
}
