//! The sim trial's rerun recording (`recording.rrd`, [`carina_viz`]): the workflow's events at
//! the simulated clock's time, and what only the twin knows — the label image of each capture,
//! the executed tip track with the cautery power, the tissue (tumor, trachea, base, char and
//! removed voxels, the retracted flap) after each cut, the gripper, the removal so far and the
//! simulated expert's decisions.

use super::expert::SimExpert;
use super::truth::LabeledCamera;
use crate::robots::{CellRobots, CellUrdfs};
use carina_core::scene::Scene;
use carina_core::{LabeledBox, RgbdFrame};
use carina_perception::Segmentation;
use carina_planner::PlannedPath;
use carina_sim::{ArmId, SimBackend};
use carina_surface::FittedSurface;
use carina_tissue::{CutGoal, Material, TissueModel};
use carina_viz::{Clocked, Recorder, TissueMaterial};
use carina_workflow::{CycleRecord, Observer, Stage, ToolCheckRecord};
use nalgebra::Point3;
use std::path::Path;

/// The sim trial's recorder, an observer in the run's list. It must come before the
/// ground-truth observer, which stops the tip track when the retract begins: this one reads
/// the track then.
pub struct SimRecording<'a> {
    recorder: Recorder,
    clocked: Clocked<'a>,
    backend: &'a SimBackend,
    camera: &'a LabeledCamera,
    expert: &'a SimExpert<'a>,
    goal: CutGoal,
    /// The cautery power of the cut (W): the workflow energizes at it for the whole resect.
    cut_power_w: f64,
    /// The robots, drawn from the cell's samples at the recorder's link rate.
    robots: CellRobots,
    /// Expert lines already logged.
    expert_lines: usize,
    /// The first error of a part the recorder does not keep itself (the label images).
    error: Option<String>,
}

impl<'a> SimRecording<'a> {
    /// Starts recording into `recorder` (see [`crate::TrialOptions::record`]): logs the
    /// trachea frame, the robots' shapes and the pre-procedure tissue; the cell samples its
    /// configuration for the robots from now on.
    pub fn start(
        recorder: Recorder,
        scene: &Scene,
        backend: &'a SimBackend,
        camera: &'a LabeledCamera,
        expert: &'a SimExpert<'a>,
        goal: CutGoal,
        cut_power_w: f64,
    ) -> carina_viz::Result<Self> {
        let world_from_trachea = backend.with_cell(|c| c.tissue().world_from_trachea());
        recorder.set_world_from_trachea(&world_from_trachea);
        let robots = cell_robots(scene, backend)?;
        robots.log_geometry(&recorder);
        let rate_hz = recorder.link_rate_hz();
        backend.with_cell(|c| c.record_samples(Some(rate_hz)));
        let r = Self {
            clocked: recorder.clocked(&backend.clock),
            recorder,
            backend,
            camera,
            expert,
            goal,
            cut_power_w,
            robots,
            expert_lines: 0,
            error: None,
        };
        r.log_tissue();
        Ok(r)
    }

    /// The recorder (for other observers that log into the same recording).
    pub fn recorder(&self) -> &Recorder {
        &self.recorder
    }

    /// Ends the recording; the first error any part of it met, as the trial reports it.
    pub fn finish(self) -> Option<String> {
        self.log_robots();
        self.backend.with_cell(|c| c.record_samples(None));
        let finished = crate::finish_recording(&self.recorder);
        self.error
            .map(|e| format!("writing the recording: {e}"))
            .or(finished)
    }

    fn log_tissue(&self) {
        let (points, voxel_m) = self
            .backend
            .with_cell(|c| (tissue_points(c.tissue()), c.tissue().grid().voxel_size_m()));
        for (m, pts) in &points {
            self.recorder.log_tissue(*m, pts, voxel_m);
        }
    }

    /// The robots at every configuration sampled since the last call, each at its sim time;
    /// the recorder's time is left as it was.
    fn log_robots(&self) {
        let samples = self.backend.with_cell(|c| c.take_samples());
        let now = self.recorder.sim_time_s();
        for s in &samples {
            self.recorder.set_sim_time_s(s.time_s);
            self.robots.log_pose(&self.recorder, &s.pose);
        }
        self.recorder.set_sim_time_s(now);
    }

    /// The tip track of the cut just made: the tip at its sample times, the power on, and the
    /// executed path; then the power off at the start of the retract.
    fn log_cut_track(&self) {
        let track = self.backend.with_cell(|c| c.tip_track().to_vec());
        let now = self.recorder.sim_time_s();
        for (t, p) in &track {
            self.recorder.set_sim_time_s(*t);
            self.recorder.log_tool_tip(p, self.cut_power_w);
        }
        self.recorder.set_sim_time_s(now);
        if let Some((_, last)) = track.last() {
            self.recorder.log_tool_tip(last, 0.0);
            let points: Vec<Point3<f64>> = track.iter().map(|(_, p)| *p).collect();
            self.recorder.log_executed_path(&points);
        }
    }

    /// The expert's lines not logged yet.
    fn log_expert(&mut self) {
        let lines = self
            .expert
            .log
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone();
        for line in lines.iter().skip(self.expert_lines) {
            self.recorder
                .log_event(&format!("simulated expert: {line}"));
        }
        self.expert_lines = lines.len();
    }
}

/// The cell's robots from the scene's URDFs, standing where the cell put them (true poses).
fn cell_robots(scene: &Scene, backend: &SimBackend) -> carina_viz::Result<CellRobots> {
    let ur10e = scene.resolve(&scene.robots.ur10e.urdf);
    let ur5 = scene.resolve(&scene.robots.ur5.urdf);
    let mount = scene.resolve(&scene.camera.mount_urdf);
    let tool = scene.resolve(Path::new(carina_sim::cell::CAUTERY_URDF));
    let gripper = scene.resolve(Path::new(carina_sim::cell::GRIPPER_URDF));
    backend.with_cell(|c| {
        let urdfs = CellUrdfs {
            ur10e: &ur10e,
            ur5: &ur5,
            tool: &tool,
            camera_mount: Some(&mount),
            gripper: Some((&gripper, c.world_from_gripper_base())),
        };
        CellRobots::load(
            urdfs,
            (c.kinematics(ArmId::Ur10e), c.world_from_base(ArmId::Ur10e)),
            (c.kinematics(ArmId::Ur5), c.world_from_base(ArmId::Ur5)),
        )
    })
}

/// The tissue's surface voxels (world frame) per material, the flap at its pose, and the
/// voxels vaporized so far.
fn tissue_points(t: &TissueModel) -> Vec<(TissueMaterial, Vec<Point3<f64>>)> {
    let world_from_trachea = t.world_from_trachea();
    let mut out: Vec<(TissueMaterial, Vec<Point3<f64>>)> = TissueMaterial::ALL
        .iter()
        .map(|m| (*m, Vec::new()))
        .collect();
    let mut push = |m: TissueMaterial, p: Point3<f64>| {
        if let Some((_, v)) = out.iter_mut().find(|(k, _)| *k == m) {
            v.push(world_from_trachea * p);
        }
    };
    for s in t.surface_points() {
        let m = match s.material {
            Material::Tumor => TissueMaterial::Tumor,
            Material::Trachea => TissueMaterial::Trachea,
            Material::Base => TissueMaterial::Base,
            Material::Char => TissueMaterial::Char,
            Material::Air => continue,
        };
        push(m, s.point_in_trachea);
    }
    let g = t.grid();
    let [nx, ny, nz] = g.dims();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let v = g.voxels()[g.linear_index(i, j, k)];
                if v.material() == Material::Air && v.origin().is_tissue() && !v.moved() {
                    push(TissueMaterial::Removed, g.center_of(i, j, k));
                }
            }
        }
    }
    out
}

impl Observer for SimRecording<'_> {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.log_robots();
        self.clocked.stage(cycle, stage);
        if stage == Stage::Retract {
            self.log_cut_track();
        }
        self.log_expert();
    }

    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        self.log_robots();
        self.clocked.captured(cycle, image, frame);
        if let Some(truth) = self.camera.latest()
            && let Err(e) =
                self.recorder
                    .log_truth_labels(&truth.label, truth.width_px, truth.height_px)
        {
            self.error.get_or_insert(e.to_string());
        }
    }

    fn segmented(&mut self, cycle: u32, boxes: &[LabeledBox], segmentation: &Segmentation) {
        self.log_robots();
        self.clocked.segmented(cycle, boxes, segmentation);
    }

    fn planned(
        &mut self,
        cycle: u32,
        surface: &FittedSurface,
        path: &PlannedPath,
        predicted_next: Option<&PlannedPath>,
    ) {
        self.log_robots();
        self.clocked.planned(cycle, surface, path, predicted_next);
        self.log_expert();
    }

    fn tool_checked(&mut self, cycle: u32, frame: &RgbdFrame, check: &ToolCheckRecord) {
        self.log_robots();
        self.clocked.tool_checked(cycle, frame, check);
    }

    fn cycle_done(&mut self, record: &CycleRecord) {
        self.log_robots();
        self.clocked.cycle_done(record);
        let goal = self.goal;
        let (removed_pct, world_from_gripper, retraction_m) = self.backend.with_cell(|c| {
            (
                c.tissue().summary(&goal).tumor_volume_removed_pct,
                c.world_from_gripper_base(),
                c.gripper_retraction_m(),
            )
        });
        self.recorder.log_removal_pct(removed_pct);
        self.recorder.log_gripper(&world_from_gripper, retraction_m);
        self.log_tissue();
        self.log_expert();
    }
}
