//! The procedure against the hal dummies: a synthetic half-pipe with a tumor seen by a
//! downward camera, perception that reads the synthetic labels (this tests the workflow's
//! mechanics, not a model), the real UR10e kinematics and planner.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::scene::{PlannerConfig, SupervisorConfig, ToolCheckMode};
use carina_core::{
    Box2, CameraIntrinsics, DetectionClass, JointLimits, LabeledBox, Mask, Pose, RgbdFrame,
    Trajectory,
};
use carina_hal::dummy::{
    ApproveAll, DummyArm, DummyCautery, DummyGripper, ManualClock, ScriptedSupervisor,
};
use carina_hal::{
    Arm, Cautery, Clock, Decision, Gripper, Interrupt, MotionId, MotionStatus, RgbdCamera,
    Supervisor,
};
use carina_kinematics::ArmModel;
use carina_perception::{Detector, Segmenter};
use carina_planner::CellModel;
use carina_workflow::{
    Devices, Ended, NoObserver, Observer, Perception, ProcedureConfig, Stage, run,
};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

const W: u32 = 200;
const H: u32 = 160;
const R_M: f64 = 0.010;
const TUMOR_R_M: f64 = 0.008;
const TUMOR_H_M: f64 = 0.006;
/// model_1's UR10e home.
const HOME: [f64; 6] = [
    -0.605780, -2.343443, 2.126341, 1.192082, 1.598293, -0.525374,
];

fn repo() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

fn kinematics() -> ArmModel {
    let r = repo();
    ArmModel::ur10e_from_urdf(
        r.join("urdf/ur10e.urdf"),
        Some(&r.join("urdf/cautery_tool.urdf")),
    )
    .unwrap()
}

/// Height of the scene at (x, y) and its label (0 background, 1 trachea, 2 tumor).
fn height(x: f64, y: f64, tumor: bool) -> (f64, u8) {
    if y.abs() >= 0.9 * R_M || x.abs() > 0.0375 {
        return (-0.012, 0);
    }
    let lumen = -(R_M * R_M - y * y).sqrt();
    let d2 = x * x + y * y;
    let bump = TUMOR_H_M * (1.0 - d2 / (TUMOR_R_M * TUMOR_R_M));
    if tumor && bump > 0.0003 {
        (lumen + bump, 2)
    } else {
        (lumen, 1)
    }
}

/// A camera 0.4 m above the origin looking straight down, and the labels of what it sees.
fn scene(tumor: bool) -> (RgbdFrame, Vec<u8>) {
    let k = CameraIntrinsics {
        width_px: W,
        height_px: H,
        fx_px: 1000.0,
        fy_px: 1000.0,
        cx_px: W as f64 / 2.0,
        cy_px: H as f64 / 2.0,
    };
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        Vector3::x(),
        -Vector3::y(),
        -Vector3::z(),
    ]));
    let world_from_camera = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.4),
        UnitQuaternion::from_rotation_matrix(&rot),
    );
    let mut depth = Vec::new();
    let mut label = Vec::new();
    let mut color = Vec::new();
    for v in 0..H {
        for u in 0..W {
            let dx = (u as f64 + 0.5 - k.cx_px) / k.fx_px;
            let dy = (v as f64 + 0.5 - k.cy_px) / k.fy_px;
            // Ray in the world: (dx, -dy, -1) per unit depth; fixed point on the height field.
            let mut z = -0.005;
            let mut l = 0;
            for _ in 0..30 {
                let t = 0.4 - z;
                let (h, lab) = height(t * dx, -t * dy, tumor);
                z = h;
                l = lab;
            }
            depth.push((0.4 - z) as f32);
            label.push(l);
            color.push([[20, 20, 20], [200, 170, 160], [150, 60, 60]][l as usize]);
        }
    }
    let frame = RgbdFrame::new(color, depth, k, world_from_camera, 0.0).unwrap();
    (frame, label)
}

/// Perception that reads the synthetic labels of the frame it is given (matched by depth).
struct LabelPerception {
    frames: Vec<(RgbdFrame, Vec<u8>)>,
}

impl LabelPerception {
    fn labels(&self, frame: &RgbdFrame) -> &[u8] {
        &self
            .frames
            .iter()
            .find(|(f, _)| f.depth_m == frame.depth_m)
            .expect("a known frame")
            .1
    }
}

fn bbox(label: &[u8], id: u8) -> Option<Box2> {
    carina_perception::mask_box(&Mask {
        width_px: W,
        height_px: H,
        data: label.iter().map(|l| *l == id).collect(),
    })
}

fn id_of(class: DetectionClass) -> u8 {
    match class {
        DetectionClass::Trachea => 1,
        DetectionClass::Tumor => 2,
    }
}

impl Detector for LabelPerception {
    fn detect(&self, frame: &RgbdFrame) -> carina_perception::Result<Vec<LabeledBox>> {
        let l = self.labels(frame);
        Ok([DetectionClass::Trachea, DetectionClass::Tumor]
            .into_iter()
            .filter_map(|class| {
                bbox(l, id_of(class)).map(|bbox| LabeledBox {
                    class,
                    bbox,
                    score: 0.9,
                })
            })
            .collect())
    }
}

impl Segmenter for LabelPerception {
    fn segment(&self, frame: &RgbdFrame, prompt: &LabeledBox) -> carina_perception::Result<Mask> {
        let l = self.labels(frame);
        let b = prompt.bbox;
        let data = l
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (x, y) = ((i as u32 % W) as f64, (i as u32 / W) as f64);
                *v == id_of(prompt.class)
                    && x >= b.min_x_px
                    && x < b.max_x_px
                    && y >= b.min_y_px
                    && y < b.max_y_px
            })
            .collect();
        Ok(Mask {
            width_px: W,
            height_px: H,
            data,
        })
    }
}

/// A camera that shows each frame in turn, repeating the last.
struct SequenceCamera {
    frames: Vec<RgbdFrame>,
    next: AtomicUsize,
}

impl RgbdCamera for SequenceCamera {
    fn capture(&self) -> carina_hal::Result<RgbdFrame> {
        let i = self.next.fetch_add(1, Ordering::SeqCst);
        Ok(self.frames[i.min(self.frames.len() - 1)].clone())
    }
}

/// An arm that faults `after_polls` status polls into its `nth` trajectory (1-based).
struct FaultyArm {
    inner: DummyArm,
    nth: usize,
    after_polls: usize,
    sent: AtomicUsize,
    polls: AtomicUsize,
}

impl Arm for FaultyArm {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.inner.joint_limits()
    }
    fn joint_state(&self) -> carina_hal::Result<carina_core::JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, t: &Trajectory) -> carina_hal::Result<MotionId> {
        self.sent.fetch_add(1, Ordering::SeqCst);
        self.inner.send_trajectory(t)
    }
    fn motion_status(&self, id: MotionId) -> carina_hal::Result<MotionStatus> {
        if self.sent.load(Ordering::SeqCst) == self.nth
            && self.polls.fetch_add(1, Ordering::SeqCst) >= self.after_polls
        {
            let _ = self.inner.stop();
            return Ok(MotionStatus::Faulted {
                reason: "protective stop".into(),
            });
        }
        self.inner.motion_status(id)
    }
    fn stop(&self) -> carina_hal::Result<()> {
        self.inner.stop()
    }
}

/// Records every power the cautery was set to.
struct RecordingCautery {
    inner: DummyCautery,
    log: Mutex<Vec<f64>>,
}

impl Cautery for RecordingCautery {
    fn set_power_w(&self, p: f64) -> carina_hal::Result<()> {
        self.log.lock().unwrap().push(p);
        self.inner.set_power_w(p)
    }
    fn power_w(&self) -> carina_hal::Result<f64> {
        self.inner.power_w()
    }
}

struct Rig {
    clock: Arc<ManualClock>,
    arm: Box<dyn Arm>,
    cautery: RecordingCautery,
    gripper: DummyGripper,
    kin: ArmModel,
    cfg: ProcedureConfig,
}

fn rig(cuts: u32, fault: Option<(usize, usize)>, max_retraction_m: f64) -> Rig {
    let clock = Arc::new(ManualClock::new());
    let kin = kinematics();
    let inner = DummyArm::new(
        "ur10e",
        kin.limits().clone(),
        HOME.to_vec(),
        clock.clone() as Arc<dyn Clock>,
    )
    .unwrap();
    let arm: Box<dyn Arm> = match fault {
        None => Box::new(inner),
        Some((nth, after_polls)) => Box::new(FaultyArm {
            inner,
            nth,
            after_polls,
            sent: AtomicUsize::new(0),
            polls: AtomicUsize::new(0),
        }),
    };
    // The rendered frames here are the tissue alone (no tool in view): no tool check.
    let planner = PlannerConfig {
        cuts,
        tool_check: ToolCheckMode::Off,
        ..PlannerConfig::default()
    };
    Rig {
        clock,
        arm,
        cautery: RecordingCautery {
            inner: DummyCautery::new(30.0),
            log: Mutex::new(Vec::new()),
        },
        gripper: DummyGripper::new(max_retraction_m),
        kin,
        cfg: ProcedureConfig::new(planner, SupervisorConfig::default()),
    }
}

fn world_from_base() -> Pose {
    Isometry3::from_parts(
        Translation3::new(-0.55, 0.0, 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::PI),
    )
}

fn go(
    rig: &Rig,
    camera: &dyn RgbdCamera,
    supervisor: &dyn Supervisor,
    perception: &LabelPerception,
) -> carina_workflow::Report {
    go_until(rig, camera, supervisor, perception, &Interrupt::default())
}

fn go_until(
    rig: &Rig,
    camera: &dyn RgbdCamera,
    supervisor: &dyn Supervisor,
    perception: &LabelPerception,
    interrupt: &Interrupt,
) -> carina_workflow::Report {
    go_observed(
        rig,
        camera,
        supervisor,
        perception,
        interrupt,
        &mut NoObserver,
    )
}

fn go_observed(
    rig: &Rig,
    camera: &dyn RgbdCamera,
    supervisor: &dyn Supervisor,
    perception: &LabelPerception,
    interrupt: &Interrupt,
    observer: &mut dyn Observer,
) -> carina_workflow::Report {
    let cell = CellModel {
        arm: &rig.kin,
        world_from_base: world_from_base(),
        world_from_trachea: Pose::identity(),
        home_q_rad: HOME,
        tool_solids: &[],
        obstacles_in_trachea: &[],
        arm_solids: None,
        standing_in_base: &[],
        tool_model: None,
        seen_from_believed: carina_core::Pose::identity(),
    };
    let dev = Devices {
        arm: rig.arm.as_ref(),
        camera,
        cautery: &rig.cautery,
        gripper: &rig.gripper,
        clock: rig.clock.as_ref(),
        supervisor,
        interrupt,
    };
    run(
        dev,
        Perception {
            detector: perception,
            segmenter: perception,
        },
        &cell,
        &rig.cfg,
        observer,
    )
    .unwrap()
}

fn camera_of(frames: &[(RgbdFrame, Vec<u8>)]) -> SequenceCamera {
    SequenceCamera {
        frames: frames.iter().map(|f| f.0.clone()).collect(),
        next: AtomicUsize::new(0),
    }
}

#[test]
fn a_tool_check_without_a_tool_model_faults_before_the_arm_moves_to_cut() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let mut r = rig(3, None, 0.03);
    r.cfg.planner.tool_check = ToolCheckMode::FirstCycle;
    let report = go(&r, &camera_of(&frames), &ApproveAll, &perception);
    match &report.ended {
        Ended::Faulted {
            cycle,
            stage,
            error,
        } => {
            assert_eq!((*cycle, *stage), (0, Stage::ToolCheck));
            assert!(error.contains("planner.tool_check"), "{error}");
        }
        other => panic!("{other:?}"),
    }
    assert!(report.cycles.is_empty());
    assert!(r.cautery.log.lock().unwrap().iter().all(|p| *p == 0.0));
}

#[test]
fn three_cuts_end_to_end() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let r = rig(3, None, 0.03);
    let report = go(&r, &camera_of(&frames), &ApproveAll, &perception);
    // The same frame every cycle: the passes run out over the tumor's low far edge, which lies
    // within the clearance, before the budget does — the run ends with nothing left to cut.
    assert!(
        matches!(report.ended, Ended::CutsDone | Ended::TumorDetached { .. }),
        "{:?}",
        report.ended
    );
    let n = report.cycles.len();
    assert!(n >= 2, "{n} cycles");
    // The tumor spans x in ±8 mm; the passes step toward −x by the kerf-model spacing, each
    // cycle taking its share of those left.
    let l = report.tumor_length_m.unwrap();
    assert!((l - 0.016).abs() < 0.0015, "tumor length {l}");
    let x = &report.schedule_x_m;
    assert!(x.len() > 3 * n, "{x:?}");
    let kerf = r.cfg.kerf().kerf_radius_m;
    let spacing = carina_planner::pass_spacing_m(kerf, r.cfg.planner.scallop_height_m).unwrap();
    for w in x.windows(2) {
        assert!(w[0] > w[1] && w[0] - w[1] <= spacing + 1e-9, "{x:?}");
    }
    let passes: usize = report.cycles.iter().map(|c| c.passes).sum();
    assert_eq!(passes, x.len());
    // The same frame every cycle: the predicted pass is exactly the one planned next.
    assert!(report.cycles[0].self_supervision_rmse_m.is_none());
    for c in &report.cycles[1..] {
        let rmse = c.self_supervision_rmse_m.unwrap();
        assert!(rmse < 1e-9, "cycle {}: {rmse}", c.cycle);
        assert!(!c.self_supervision_flagged);
    }
    for c in &report.cycles {
        // Along every pass and the steps between them at 2 mm/s.
        let expect_s = c.cut_length_m / 0.002;
        assert!(
            (c.energized_s - expect_s).abs() < 0.05 * expect_s,
            "{} vs {expect_s}",
            c.energized_s
        );
        assert!(c.surface_fit_rmse_m < 0.0005, "{}", c.surface_fit_rmse_m);
        assert!(c.trachea_points > 1000 && c.tumor_points > 500);
        assert!(c.stage_clock_s[&Stage::Resect] >= c.energized_s - 0.02);
    }
    // Cautery: on for each cut, off around it, off at the end.
    let log = r.cautery.log.lock().unwrap().clone();
    assert_eq!(log.iter().filter(|p| **p == 24.0).count(), n, "{log:?}");
    assert_eq!(r.cautery.power_w().unwrap(), 0.0);
    assert!((r.gripper.retraction_m().unwrap() - 0.003 * n as f64).abs() < 1e-12);
    let q = r.arm.joint_state().unwrap().positions_rad;
    assert!(q.iter().zip(HOME).all(|(a, b)| (a - b).abs() < 1e-6));
}

#[test]
fn rejected_cut_reimages_and_drawn_boxes_are_used() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let (_, labels) = &frames[0];
    let drawn = vec![
        LabeledBox {
            class: DetectionClass::Trachea,
            bbox: bbox(labels, 1).unwrap(),
            score: 1.0,
        },
        LabeledBox {
            class: DetectionClass::Tumor,
            bbox: bbox(labels, 2).unwrap(),
            score: 1.0,
        },
    ];
    let supervisor = ScriptedSupervisor::new([
        Decision::Approve,
        Decision::Reject {
            reason: "looks off".into(),
        },
        Decision::ReplaceBoxes(drawn),
        Decision::Approve,
    ]);
    let r = rig(1, None, 0.03);
    let report = go(&r, &camera_of(&frames), &supervisor, &perception);
    assert_eq!(report.ended, Ended::CutsDone, "{:?}", report.ended);
    let c = &report.cycles[0];
    assert_eq!((c.images, c.rejections), (2, 1));
    assert!(c.boxes_from_supervisor);
    assert_eq!(report.interventions(), 2);
}

/// The boxes each hook saw, in call order: `(hook, cycle, boxes)`.
#[derive(Default)]
struct BoxLog(Vec<(&'static str, u32, Vec<LabeledBox>)>);

impl Observer for BoxLog {
    fn detected(&mut self, cycle: u32, detections: &[LabeledBox]) {
        self.0.push(("detected", cycle, detections.to_vec()));
    }
    fn segmented(
        &mut self,
        cycle: u32,
        boxes: &[LabeledBox],
        _segmentation: &carina_perception::Segmentation,
    ) {
        self.0.push(("segmented", cycle, boxes.to_vec()));
    }
}

#[test]
fn observers_see_the_detectors_own_boxes_before_review_and_the_boxes_used_after() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let (_, labels) = &frames[0];
    // The supervisor draws a tumor box twice the detector's width.
    let mut wide = bbox(labels, 2).unwrap();
    wide.max_x_px += wide.max_x_px - wide.min_x_px;
    let drawn = vec![
        LabeledBox {
            class: DetectionClass::Trachea,
            bbox: bbox(labels, 1).unwrap(),
            score: 1.0,
        },
        LabeledBox {
            class: DetectionClass::Tumor,
            bbox: wide,
            score: 1.0,
        },
    ];
    let supervisor = ScriptedSupervisor::new([
        Decision::Reject {
            reason: "look again".into(),
        },
        Decision::ReplaceBoxes(drawn.clone()),
        Decision::Approve,
    ]);
    let mut log = BoxLog::default();
    let r = rig(1, None, 0.03);
    let report = go_observed(
        &r,
        &camera_of(&frames),
        &supervisor,
        &perception,
        &Interrupt::default(),
        &mut log,
    );
    assert_eq!(report.ended, Ended::CutsDone, "{:?}", report.ended);
    let hooks: Vec<&str> = log.0.iter().map(|(h, _, _)| *h).collect();
    // One detection per snapshot (the rejected one and the one segmented), then segmentation.
    assert_eq!(hooks, ["detected", "detected", "segmented"]);
    for (_, cycle, boxes) in &log.0[..2] {
        assert_eq!(*cycle, 0);
        assert_eq!(boxes.len(), 2);
        assert!(boxes.iter().all(|b| b.score == 0.9), "{boxes:?}");
        let tumor = boxes.iter().find(|b| b.class == DetectionClass::Tumor);
        assert_eq!(tumor.map(|b| b.bbox), bbox(labels, 2));
    }
    assert_eq!(log.0[2].2, drawn);
    assert_eq!(report.cycles[0].detections, log.0[1].2);
}

#[test]
fn supervisor_that_keeps_rejecting_stops_the_run_before_any_cut() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let r = rig(2, None, 0.03);
    // The script runs out at once: every review is a rejection.
    let report = go(
        &r,
        &camera_of(&frames),
        &ScriptedSupervisor::new([]),
        &perception,
    );
    let Ended::Stopped { cycle, stage, .. } = &report.ended else {
        panic!("{:?}", report.ended)
    };
    assert_eq!((*cycle, *stage), (0, Stage::SegmentationReview));
    assert!(report.cycles.is_empty());
    assert_eq!(report.unfinished.as_ref().unwrap().images, 3);
    assert!(r.cautery.log.lock().unwrap().iter().all(|p| *p == 0.0));
}

#[test]
fn tumor_gone_in_the_second_snapshot_ends_as_detached() {
    let frames = vec![scene(true), scene(false)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let r = rig(4, None, 0.03);
    let report = go(&r, &camera_of(&frames), &ApproveAll, &perception);
    assert_eq!(report.ended, Ended::TumorDetached { cycle: 1 });
    assert_eq!(report.cycles.len(), 1);
    assert!(report.ended.is_complete());
}

#[test]
fn a_fault_mid_cut_switches_the_cautery_off_and_keeps_the_record() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    // Trajectory 2 is the first cut; fault 300 polls (3 s) into it.
    let r = rig(3, Some((2, 300)), 0.03);
    let report = go(&r, &camera_of(&frames), &ApproveAll, &perception);
    let Ended::Faulted {
        cycle,
        stage,
        error,
    } = &report.ended
    else {
        panic!("{:?}", report.ended)
    };
    assert_eq!((*cycle, *stage), (0, Stage::Resect));
    assert!(error.contains("protective stop"), "{error}");
    assert_eq!(r.cautery.power_w().unwrap(), 0.0);
    assert_eq!(r.cautery.log.lock().unwrap().last(), Some(&0.0));
    let u = report.unfinished.as_ref().unwrap();
    assert!(u.trachea_points > 0 && u.cut_length_m > 0.0);
    assert!(!report.ended.is_complete());
}

#[test]
fn a_gripper_at_the_end_of_its_travel_faults_in_tension() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    // 4 mm of travel: the second 3 mm tension fails.
    let r = rig(3, None, 0.004);
    let report = go(&r, &camera_of(&frames), &ApproveAll, &perception);
    let Ended::Faulted { cycle, stage, .. } = &report.ended else {
        panic!("{:?}", report.ended)
    };
    assert_eq!((*cycle, *stage), (1, Stage::Tension));
    assert_eq!(report.cycles.len(), 1);
    assert_eq!(r.cautery.power_w().unwrap(), 0.0);
}

/// An arm that raises `interrupt` (as a signal handler would) `after_polls` status polls into its
/// `nth` trajectory (1-based).
struct InterruptingArm {
    inner: DummyArm,
    nth: usize,
    after_polls: usize,
    sent: AtomicUsize,
    polls: AtomicUsize,
    interrupt: Interrupt,
}

impl Arm for InterruptingArm {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.inner.joint_limits()
    }
    fn joint_state(&self) -> carina_hal::Result<carina_core::JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, t: &Trajectory) -> carina_hal::Result<MotionId> {
        self.sent.fetch_add(1, Ordering::SeqCst);
        self.inner.send_trajectory(t)
    }
    fn motion_status(&self, id: MotionId) -> carina_hal::Result<MotionStatus> {
        if self.sent.load(Ordering::SeqCst) == self.nth
            && self.polls.fetch_add(1, Ordering::SeqCst) >= self.after_polls
        {
            self.interrupt.raise();
        }
        self.inner.motion_status(id)
    }
    fn stop(&self) -> carina_hal::Result<()> {
        self.inner.stop()
    }
}

#[test]
fn an_interrupt_mid_cut_stops_the_arm_switches_the_cautery_off_and_keeps_the_completed_cycle() {
    let frames = vec![scene(true)];
    let perception = LabelPerception {
        frames: frames.clone(),
    };
    let mut r = rig(3, None, 0.03);
    let interrupt = Interrupt::new();
    let inner = DummyArm::new(
        "ur10e",
        r.kin.limits().clone(),
        HOME.to_vec(),
        r.clock.clone() as Arc<dyn Clock>,
    )
    .unwrap();
    // Trajectories 1-3 are cycle 0 (reach-in, cut, retract); 5 is cycle 1's cut.
    r.arm = Box::new(InterruptingArm {
        inner,
        nth: 5,
        after_polls: 100,
        sent: AtomicUsize::new(0),
        polls: AtomicUsize::new(0),
        interrupt: interrupt.clone(),
    });
    let report = go_until(
        &r,
        &camera_of(&frames),
        &ApproveAll,
        &perception,
        &interrupt,
    );
    assert_eq!(
        report.ended,
        Ended::Interrupted {
            cycle: 1,
            stage: Stage::Resect
        }
    );
    assert!(!report.ended.is_complete());
    assert_eq!(report.cycles.len(), 1, "the completed cycle is kept");
    assert_eq!(r.cautery.power_w().unwrap(), 0.0);
    assert_eq!(r.cautery.log.lock().unwrap().last(), Some(&0.0));
    // The arm was stopped where it was, short of the cut's end.
    let u = report.unfinished.as_ref().unwrap();
    assert!(
        u.energized_s == 0.0,
        "the cut never finished: {}",
        u.energized_s
    );
    assert_eq!(
        r.arm.motion_status(MotionId(5)).unwrap(),
        MotionStatus::Stopped,
        "the cut motion was stopped"
    );
}
