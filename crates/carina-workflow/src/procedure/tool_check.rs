//! The tool check stage: hold the electrode over the tumor, image it, measure where its tip
//! is seen against where the cell believes it is, and correct the following paths by that
//! offset once the supervisor lets the procedure go on.

use super::{Failure, InStage, Run};
use crate::WorkflowError;
use crate::record::{CycleRecord, ToolCheckRecord};
use crate::state::Stage;
use carina_core::Trajectory;
use carina_core::scene::ToolCheckMode;
use carina_hal::sequence::run_motion_until;
use carina_hal::{Decision, ToolCheckReview, safety};
use carina_perception::Segmentation;
use nalgebra::Point3;

/// Distance from the tip, back along the electrode, of the centre of the sphere in which the
/// capture's tool points are taken (m): the middle of the coated electrode and the start of
/// the shaft above its bend, whose different direction pins the tip along the electrode.
const ROI_CENTER_FROM_TIP_M: f64 = 0.02;
/// Radius of that sphere (m): the electrode, 10 mm of shaft, and room for a tip 15 mm from
/// where it is believed (far past the limit, so that a large error is measured, not missed).
const ROI_RADIUS_M: f64 = 0.035;
/// Step by which the hover point moves away from the gripper when the tool would come too
/// close to it (m).
const HOVER_STEP_M: f64 = 0.001;

fn config_failure(field: &'static str, message: &str) -> Failure {
    Failure {
        stage: Stage::ToolCheck,
        error: WorkflowError::Config {
            field,
            message: message.into(),
        },
    }
}

impl Run<'_, '_> {
    /// Whether this attempt runs a tool check: the first cycle's first snapshot (and the first
    /// of any cycle whose snapshot flagged the last cut's execution), or every cycle's, as
    /// configured.
    pub(super) fn tool_check_due(&self, rec: &CycleRecord) -> bool {
        match self.cfg.planner.tool_check {
            ToolCheckMode::Off => false,
            ToolCheckMode::FirstCycle => {
                (rec.cycle == 0 || rec.executed_cut_flagged) && rec.tool_check.is_none()
            }
            ToolCheckMode::EveryCycle => rec.tool_check.is_none(),
        }
    }

    /// The obstacles as the plan's tip meets them: moved as the tool check saw the tool move
    /// (the tip is commanded at the inverse of that motion, so relative to the plan the
    /// obstacles sit where the motion puts them).
    pub(super) fn obstacles_seen_from_the_tip(&self) -> Vec<carina_planner::Solid> {
        let e = self.cell.seen_from_believed_in_trachea();
        self.cell
            .obstacles_in_trachea
            .iter()
            .map(|o| carina_planner::Solid {
                pose: e * o.pose,
                ..o.clone()
            })
            .collect()
    }

    /// Where to hold the tip, and the motions there and back: over the middle of the tumor,
    /// or, where the tool would come too close to the gripper there, the first point clear of
    /// it stepping away from the jaws ([`HOVER_STEP_M`]) over the tumor.
    fn hover(
        &self,
        tumor: &[Point3<f64>],
        tissue: &[Point3<f64>],
        model: &carina_planner::ToolModel,
    ) -> carina_planner::Result<(Point3<f64>, Trajectory, Trajectory)> {
        let pitch = self.cfg.planner.pitch_rad;
        let e = carina_planner::tumor_extent(tumor)?;
        let cy = (e.y_min_m + e.y_max_m) / 2.0;
        let mut x = (e.x_min_m + e.x_max_m) / 2.0;
        loop {
            let hover =
                carina_planner::hover_tip_in_trachea((x, cy), &e, tumor, tissue, model, pitch)?;
            match carina_planner::plan_tool_check(&self.cell, &hover, pitch) {
                Ok((to, back)) => return Ok((hover, to, back)),
                Err(carina_planner::PlannerError::Collision { .. })
                    if x - HOVER_STEP_M >= e.x_min_m =>
                {
                    x -= HOVER_STEP_M;
                }
                Err(err) => return Err(err),
            }
        }
    }

    /// Runs the tool check; `Some(reason)` stops the procedure (the supervisor would not go
    /// on, or the tool was not found in the capture).
    pub(super) fn tool_check(
        &mut self,
        rec: &mut CycleRecord,
        seg: &Segmentation,
    ) -> std::result::Result<Option<String>, Failure> {
        const S: Stage = Stage::ToolCheck;
        self.enter(rec, S)?;
        let model = self.cell.tool_model.ok_or_else(|| {
            config_failure(
                "planner.tool_check",
                "needs the cell's tool model (\"off\" runs without a tool check)",
            )
        })?;
        let tumor = self.in_trachea(&seg.tumor_cloud_in_world);
        let tissue = self.in_trachea(&seg.trachea_cloud_in_world);
        let (hover, to, back) = self.hover(&tumor, &tissue, model).in_stage(S)?;
        let (arm, cautery, clock) = (self.dev.arm, self.dev.cautery, self.dev.clock);
        let (margin, stop) = (self.cfg.motion_margin, self.dev.interrupt);
        safety::guarded(cautery, &[arm], || {
            cautery.set_power_w(0.0)?;
            run_motion_until(arm, clock, &to, margin, stop)
        })
        .in_stage(S)?;

        // The tip's pose comes from the joints, so the arm must hold it for the whole
        // exposure: a motion succeeds while the arm still creeps onto its last sample (in
        // the rehearsal 0.2 mm of tool travel during the capture, the size of what the check
        // measures). The joints read once it is still, just before the trigger, are the
        // exposure's.
        let q = safety::guarded(cautery, &[arm], || {
            carina_hal::sequence::wait_until_still(arm, clock, stop)
        })
        .in_stage(S)?
        .positions_rad;
        let frame = self.dev.camera.capture().in_stage(S)?;
        let q: [f64; 6] = q
            .as_slice()
            .try_into()
            .map_err(|_| config_failure("arm", "joint state is not 6-dof"))?;
        // Where the cell believes the tip is: the measured joints through the nominal tool.
        // (The check itself is commanded with the correction so far, so what it measures is
        // the whole motion again, not what the correction left.)
        let world_from_tcp = self.cell.world_from_base * self.cell.arm.fk(&q);
        let roi_center = world_from_tcp * Point3::new(0.0, 0.0, -ROI_CENTER_FROM_TIP_M);
        let camera: Point3<f64> = frame.world_from_camera.translation.vector.into();
        let estimate =
            carina_perception::tool_points(&frame, model.chroma, &roi_center, ROI_RADIUS_M)
                .in_stage(S)
                .and_then(|cloud| {
                    carina_planner::estimate_tip_offset(
                        &cloud.points_m,
                        &world_from_tcp,
                        model,
                        &carina_planner::TipView {
                            camera_in_world: camera,
                            roi_center_in_world: roi_center,
                            roi_radius_m: ROI_RADIUS_M,
                        },
                    )
                    .in_stage(S)
                });
        let mut check = ToolCheckRecord {
            hover_tip_in_trachea_m: hover.coords.into(),
            ..ToolCheckRecord::default()
        };
        if let Ok(e) = &estimate {
            check.offset_world_m = e.offset_world_m.into();
            check.sigma_world_m = e.sigma_world_m.into();
            check.rotation_world_rad = e.rotation_world_rad.into();
            check.points = e.points;
            check.fit_rms_m = e.rms_m;
        }
        self.observer.tool_checked(rec.cycle, &frame, &check);
        safety::guarded(cautery, &[arm], || {
            run_motion_until(arm, clock, &back, margin, stop)
        })
        .in_stage(S)?;
        rec.tool_check = Some(check);
        let estimate = match estimate {
            Ok(e) => e,
            Err(f) => {
                return Ok(Some(format!(
                    "tool check: the electrode was not measured in the capture ({})",
                    f.error
                )));
            }
        };
        let review = ToolCheckReview {
            cycle: rec.cycle,
            offset_world_m: check.offset_world_m,
            sigma_world_m: check.sigma_world_m,
            points: check.points,
            limit_m: self.cfg.supervisor.tool_offset_limit_m,
            correcting: self.cfg.planner.tool_correction,
        };
        match self.dev.supervisor.review_tool_check(&review) {
            Decision::Approve => {
                if self.cfg.planner.tool_correction {
                    // Each check measures the whole offset (the believed tip is the commanded
                    // one), so the latest measurement replaces the correction. The correction
                    // is the tip's offset: the rotation, measured to place the tip right, would
                    // move a tip 10 mm away by a tenth of a millimetre per 0.6°, less than its
                    // own uncertainty about the electrode's axis adds.
                    self.cell.seen_from_believed = carina_core::Pose::from_parts(
                        estimate.offset_world_m.into(),
                        Default::default(),
                    );
                    if let Some(c) = rec.tool_check.as_mut() {
                        c.applied = true;
                    }
                }
                Ok(None)
            }
            Decision::Reject { reason } => Ok(Some(reason)),
            Decision::ReplaceBoxes(_) => Ok(Some("boxes are no answer to a tool check".into())),
        }
    }
}
