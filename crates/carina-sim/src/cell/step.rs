//! Stepping the cell and the commands that change it.

use super::motion::limit_violation;
use super::world::{tissue_collider, tissue_field};
use super::{ArmId, Owner, SimCell, SimEvent};
use crate::{Result, SimError};
use carina_core::kerf::{MIN_SPEED_M_PER_S, dwell_speed_m_per_s};
use carina_core::scene::JointModel;
use carina_core::{Pose, Trajectory};
use carina_hal::checks::{check_power, check_retraction, check_start};
use carina_hal::{HalError, MotionId, MotionStatus};
use carina_kinematics::q6;
use carina_tissue::{Material, RetractSpec};
use nalgebra::{Point3, Translation3, Vector3};
use rapier3d::prelude::ColliderSet;

/// Points sampled along the active electrode to measure how much of it is inside tissue.
const IMMERSION_SAMPLES: usize = 8;

impl SimCell {
    /// Advances physics by one step of `dt_s`: servo set-points from the active trajectories,
    /// the joints placed at them and rapier's collision detection (kinematic joints) or the
    /// motors' targets set and a rapier step (dynamic joints), actual joints read back, limit
    /// and contact faults, then ablation along the actual tip track and (rate-limited) the
    /// tissue collider refresh.
    pub fn step(&mut self) -> Result<()> {
        let next = self.step + 1;
        let (joints, gains) = (self.joint_model, self.options.gains);
        for i in 0..self.arms.len() {
            let (q, qd) = self.arms[i].motion.setpoint(next, self.dt_s);
            let (q, qd) = clamp_velocity(&self.arms[i].limits.max_velocity_rad_per_s, q, qd);
            let arm = &self.arms[i];
            arm.phys.follow(&mut self.world, joints, &q, &qd, gains)?;
        }
        self.gripper
            .follow(&mut self.world, joints, &[self.gripper_q_m], &[0.0], gains)?;
        match joints {
            JointModel::Kinematic => self.world.detect_collisions(&self.filter, &()),
            JointModel::Dynamic => self.world.step_with_events(&self.filter, &()),
        }
        self.step = next;
        self.refresh_state()?;
        for i in 0..self.arms.len() {
            let (q, qd) = (self.arms[i].q.clone(), self.arms[i].qd.clone());
            let reason = limit_violation(&self.arms[i].limits, &q, &qd)
                .or_else(|| self.arms[i].motion.update(next, self.dt_s, &q));
            if let Some(r) = reason {
                let id = self.arms[i].id;
                self.fault_arm(id, &r);
            }
        }
        self.check_contacts();
        self.cautery_step()?;
        self.refresh_tissue_collider(false);
        self.push_sample_if_due(false);
        Ok(())
    }

    /// Steps `n` times.
    pub fn step_n(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Reads the actual joint positions back from the multibodies; the velocities are their
    /// change over the step, as a robot derives them from its encoders (the multibody's own
    /// joint velocity reads about 7e-3 rad/s on a UR10e base joint holding still: rapier's
    /// solver velocity, not the motion the positions make).
    pub(crate) fn refresh_state(&mut self) -> Result<()> {
        let dt_s = self.dt_s;
        for arm in &mut self.arms {
            let q = arm.phys.positions(&self.world)?;
            arm.qd = q.iter().zip(&arm.q).map(|(a, b)| (a - b) / dt_s).collect();
            arm.q = q;
        }
        Ok(())
    }

    /// Reads the joint positions of a cell just built (at rest: velocities zero).
    pub(crate) fn read_initial_state(&mut self) -> Result<()> {
        for arm in &mut self.arms {
            arm.q = arm.phys.positions(&self.world)?;
            arm.qd = vec![0.0; arm.q.len()];
        }
        Ok(())
    }

    fn fault_arm(&mut self, id: ArmId, reason: &str) {
        let t = self.time_s();
        let arm = &mut self.arms[id.index()];
        let first = arm.motion.fault.is_none();
        let q = arm.q.clone();
        arm.motion.fault(reason, &q);
        if first {
            self.events.push(SimEvent::Fault {
                time_s: t,
                arm: id,
                reason: reason.to_string(),
            });
        }
        // Any fault switches the cautery off.
        self.power_w = 0.0;
    }

    /// Contacts touching now, as `(owner, owner)` descriptions, sorted.
    pub fn contacts(&self) -> Vec<(Owner, Owner)> {
        let mut out = Vec::new();
        for pair in self.world.narrow_phase.contact_pairs() {
            if !touching(&self.world.colliders, pair) {
                continue;
            }
            let (Some(a), Some(b)) = (
                self.owners.get(&pair.collider1),
                self.owners.get(&pair.collider2),
            ) else {
                continue;
            };
            let key = |o: &Owner| format!("{o:?}");
            let (a, b) = if key(a) <= key(b) { (a, b) } else { (b, a) };
            out.push((a.clone(), b.clone()));
        }
        out.sort_by_key(|(a, b)| format!("{a:?}{b:?}"));
        out.dedup();
        out
    }

    fn check_contacts(&mut self) {
        let any_arm = self.world.narrow_phase.contact_pairs().any(|p| {
            touching(&self.world.colliders, p)
                && [p.collider1, p.collider2]
                    .iter()
                    .any(|c| self.owners.get(c).is_some_and(|o| o.arm().is_some()))
        });
        if !any_arm {
            return;
        }
        for (a, b) in self.contacts() {
            let reason = format!("collision: {} with {}", a.describe(), b.describe());
            for id in [a.arm(), b.arm()].into_iter().flatten() {
                self.fault_arm(id, &reason);
            }
        }
    }

    /// The actual electrode tip pose in the world: FK of the actual joints through the URDF
    /// chain, then the injected tool bending (fixed deflection plus compliance × lateral
    /// load), applied as a translation of the tip perpendicular to the electrode.
    pub fn tip_world(&self) -> Pose {
        let nominal = self.nominal_tip_world();
        let x = nominal.rotation * Vector3::x();
        let mut offset = x * self.errors.tool_bend_m;
        if self.errors.tool_compliance_m_per_n > 0.0 {
            offset += self.bend_direction(&nominal)
                * (self.errors.tool_compliance_m_per_n * self.lateral_load_n);
        }
        Translation3::from(offset) * nominal
    }

    /// The electrode tip pose in the world by the URDF chain of the actual joints alone (the
    /// tool as built, no bending).
    pub fn nominal_tip_world(&self) -> Pose {
        let a = self.arm(ArmId::Ur10e);
        a.world_from_base * a.kin.fk(&q6(&a.q))
    }

    /// Direction the drag bends the tip: against the tip velocity, perpendicular to the
    /// electrode (zero when the tip is still).
    fn bend_direction(&self, nominal: &Pose) -> Vector3<f64> {
        let a = self.arm(ArmId::Ur10e);
        let Ok(j) = a.kin.jacobian_tcp(&q6(&a.q)) else {
            return Vector3::zeros();
        };
        let qd = nalgebra::Vector6::from_iterator(a.qd.iter().copied());
        let v_base = (j * qd).fixed_rows::<3>(0).into_owned();
        let v = a.world_from_base.rotation * v_base;
        let axis = nominal.rotation * Vector3::z();
        let perp = v - axis * axis.dot(&v);
        perp.try_normalize(1e-9).map_or(Vector3::zeros(), |d| -d)
    }

    /// Fraction of the active electrode inside tissue (0..1), at the nominal tip.
    fn immersion(&self, tip_in_trachea: &Point3<f64>, axis_in_trachea: &Vector3<f64>) -> f64 {
        let len = self.cautery_cfg.active_length_m;
        let inside = (0..IMMERSION_SAMPLES)
            .filter(|&k| {
                let s = (k as f64 + 0.5) / IMMERSION_SAMPLES as f64 * len;
                let p = tip_in_trachea + axis_in_trachea * s;
                self.tissue.material_at_point(&p).is_tissue()
            })
            .count();
        inside as f64 / IMMERSION_SAMPLES as f64
    }

    fn cautery_step(&mut self) -> Result<()> {
        let world_from_trachea = self.tissue.world_from_trachea();
        // The tip moves with the lateral load of the previous step (quasi-static bending).
        let tip = self.tip_world();
        let tip_w: Point3<f64> = tip.translation.vector.into();
        let prev = self.last_tip_world.replace(tip_w).unwrap_or(tip_w);
        if let Some(track) = self.tip_track.as_mut() {
            track.push((self.step as f64 * self.dt_s, tip_w));
        }
        let tip_t = world_from_trachea.inverse_transform_point(&tip_w);
        let prev_t = world_from_trachea.inverse_transform_point(&prev);
        let axis_w = -(tip.rotation * Vector3::z());
        let axis_t = world_from_trachea.inverse_transform_vector(&axis_w);
        let immersed = self.immersion(&tip_t, &axis_t) * self.cautery_cfg.active_length_m;
        self.lateral_load_n = self.options.cut_drag_n_per_m * immersed;
        if self.tissue.material_at_point(&tip_t) == Material::Trachea {
            self.events.push(SimEvent::TipInTracheaWall {
                time_s: self.time_s(),
                tip_in_world_m: [tip_w.x, tip_w.y, tip_w.z],
            });
        }
        let energized = self.power_w > 0.0 && self.fault(ArmId::Ur10e).is_none();
        if !energized {
            self.slow_energized_s = 0.0;
            self.footprint.clear();
            return Ok(());
        }
        let path_m = (tip_t - prev_t).norm();
        let speed = path_m / self.dt_s;
        // A tip at rest (before the cut moves off, after it stops, until the power is off)
        // burns by how long it dwells, not as a 10 s dwell per step.
        let speed = if speed < MIN_SPEED_M_PER_S {
            self.slow_energized_s += self.dt_s;
            speed
        } else {
            self.slow_energized_s = 0.0;
            self.footprint.push(path_m, self.dt_s)
        };
        let active_m = self.cautery_cfg.active_length_m;
        let speed = dwell_speed_m_per_s(speed, self.slow_energized_s, active_m);
        let report = self.tissue.ablate_segment(
            prev_t,
            tip_t,
            axis_t,
            self.power_w,
            speed.max(MIN_SPEED_M_PER_S),
            &self.cautery_cfg,
        )?;
        // The cut front is where the cautery last acted on tissue (the tip itself runs in the
        // air of its own kerf).
        if report.acted_on_tissue() {
            self.tissue_dirty_since.get_or_insert(self.step);
            self.last_energized_tip_in_trachea = Some(tip_t);
        }
        Ok(())
    }

    /// Rebuilds the tissue heightfield when cut, at most every `tissue_refresh_s` (or now
    /// when `force`).
    pub(crate) fn refresh_tissue_collider(&mut self, force: bool) {
        let Some(since) = self.tissue_dirty_since else {
            return;
        };
        let due = (self.step - since) as f64 * self.dt_s >= self.options.tissue_refresh_s;
        if !(due || force) {
            return;
        }
        self.tissue_dirty_since = None;
        let wft = self.tissue.world_from_trachea();
        let collider = tissue_collider(&wft, tissue_field(&mut self.tissue));
        self.owners.remove(&self.tissue_handle);
        self.world.remove_collider(self.tissue_handle);
        self.tissue_handle = self.world.insert_collider(collider, None);
        self.owners.insert(self.tissue_handle, Owner::Tissue);
    }

    /// Starts a trajectory on an arm (validated; must start at the actual joints).
    pub fn send_trajectory(
        &mut self,
        id: ArmId,
        trajectory: &Trajectory,
    ) -> carina_hal::Result<MotionId> {
        let tol = self.options.start_tolerance_rad;
        let step = self.step;
        let arm = self.arm_mut(id);
        trajectory.validate(arm.limits.dof())?;
        if let Some(f) = &arm.motion.fault {
            return Err(HalError::Fault(format!("{} is faulted: {f}", id.name())));
        }
        check_start(&arm.limits, trajectory, &arm.q, tol)?;
        Ok(arm.motion.start(trajectory.clone(), step))
    }

    /// Status of a motion.
    pub fn motion_status(&self, id: ArmId, motion: MotionId) -> carina_hal::Result<MotionStatus> {
        self.arm(id)
            .motion
            .status(motion)
            .ok_or(HalError::UnknownMotion(motion))
    }

    /// Servo mode, as a controller's joint servo: from the next step on the arm's set-point
    /// is `q_rad` with the velocity feed-forward `qd_rad_per_s` (the commanded velocity; a
    /// running motion ends `Stopped`). Refused while the arm is faulted, for the wrong number
    /// of joints, a non-finite velocity, or a position outside the joint limits.
    pub fn servo(
        &mut self,
        id: ArmId,
        q_rad: &[f64],
        qd_rad_per_s: &[f64],
    ) -> carina_hal::Result<()> {
        let arm = self.arm_mut(id);
        let dof = arm.limits.dof();
        if q_rad.len() != dof || qd_rad_per_s.len() != dof {
            return Err(HalError::InvalidCommand(format!(
                "{}: servo set-point has {} joints and {} velocities, the arm {dof} joints",
                id.name(),
                q_rad.len(),
                qd_rad_per_s.len(),
            )));
        }
        if qd_rad_per_s.iter().any(|v| !v.is_finite()) {
            return Err(HalError::InvalidCommand(format!(
                "{}: servo velocity feed-forward is not finite",
                id.name()
            )));
        }
        if let Some(f) = &arm.motion.fault {
            return Err(HalError::Fault(format!("{} is faulted: {f}", id.name())));
        }
        if let Some((i, name)) = arm.limits.position_violation(q_rad) {
            return Err(HalError::OutOfRange(format!(
                "{}: servo set-point joint {i} ({name}) = {} rad is outside its limits",
                id.name(),
                q_rad[i]
            )));
        }
        arm.motion.stop(q_rad);
        arm.motion.hold_qd = qd_rad_per_s.to_vec();
        Ok(())
    }

    /// Stops an arm where it is.
    pub fn stop(&mut self, id: ArmId) {
        let arm = self.arm_mut(id);
        let q = arm.q.clone();
        arm.motion.stop(&q);
    }

    /// Sets the cautery power (W); refused (unchanged) outside `[0, max_power_w]`, and any
    /// power > 0 is refused while the UR10e is faulted.
    pub fn set_power_w(&mut self, power_w: f64) -> carina_hal::Result<()> {
        check_power(power_w, self.options.max_power_w)?;
        if power_w > 0.0
            && let Some(f) = self.fault(ArmId::Ur10e)
        {
            return Err(HalError::Fault(format!(
                "cautery interlocked: ur10e is faulted: {f}"
            )));
        }
        // Each activation of the generator books a new cut in the tissue's per-cut breakdown.
        if power_w > 0.0 && self.power_w == 0.0 {
            self.tissue.begin_cut();
        }
        self.power_w = power_w;
        Ok(())
    }

    /// Moves the gripper stage by `distance_m` (positive retracts) and peels the severed
    /// tissue back about the last energized tip position: the flap turns by the retraction
    /// over the hinge-to-grip distance (rad), toward the gripper.
    pub fn retract_gripper(&mut self, distance_m: f64) -> carina_hal::Result<()> {
        let next = check_retraction(self.gripper_q_m, distance_m, self.gripper_travel_m)?;
        self.gripper_q_m = next;
        let Some(hinge) = self.last_energized_tip_in_trachea else {
            return Ok(());
        };
        if let Some(spec) = RetractSpec::gripper_peel(hinge, &self.gripper_pull(), next) {
            self.tissue
                .retract(&spec)
                .map_err(|e| HalError::Backend(SimError::from(e).to_string()))?;
            self.tissue_dirty_since.get_or_insert(self.step);
            self.refresh_tissue_collider(true);
        }
        Ok(())
    }
}

/// Gap (m) at or below which two colliders count as touching. rapier also reports
/// speculative contacts up to its prediction distance; those are not collisions.
pub const CONTACT_GAP_M: f64 = 1e-4;

/// True when the pair's manifolds report a contact within [`CONTACT_GAP_M`], the two
/// bounding boxes meet and an exact distance query agrees (manifolds and the distance query
/// of some cylinder/box pairs report contact while the shapes' bounding boxes are millimetres
/// apart).
fn touching(colliders: &ColliderSet, pair: &rapier3d::geometry::ContactPair) -> bool {
    let near = pair
        .find_deepest_contact()
        .is_some_and(|(_, c)| (c.dist as f64) <= CONTACT_GAP_M);
    if !near {
        return false;
    }
    let (Some(a), Some(b)) = (colliders.get(pair.collider1), colliders.get(pair.collider2)) else {
        return false;
    };
    // Bounding boxes contain their shapes: separated boxes mean separated shapes.
    let (ba, bb) = (a.compute_aabb(), b.compute_aabb());
    let gap = CONTACT_GAP_M as f32;
    let boxes_meet =
        (0..3).all(|i| ba.mins[i] <= bb.maxs[i] + gap && bb.mins[i] <= ba.maxs[i] + gap);
    boxes_meet && distance_m(a, b).is_some_and(|d| d <= CONTACT_GAP_M)
}

/// The exact distance of two colliders (m), queried in millimetres: parry's GJK works to
/// absolute tolerances meant for metre-sized shapes and at the metre scale reports a 0.8 mm
/// needle 1 mm from a jaw as touching (parry3d 0.31, f32); scaled by 1000 it is exact. `None`
/// when a shape cannot be scaled or the pair is unsupported.
fn distance_m(a: &rapier3d::geometry::Collider, b: &rapier3d::geometry::Collider) -> Option<f64> {
    const MM_PER_M: f32 = 1000.0;
    let scale = rapier3d::math::Vector::splat(MM_PER_M);
    let sa = a.shape().scale_dyn(scale, 16)?;
    let sb = b.shape().scale_dyn(scale, 16)?;
    let pose = |c: &rapier3d::geometry::Collider| {
        let p = c.position();
        rapier3d::math::Pose::from_parts(p.translation * MM_PER_M, p.rotation)
    };
    rapier3d::parry::query::distance(&pose(a), sa.as_ref(), &pose(b), sb.as_ref())
        .ok()
        .map(|d| f64::from(d.distance / MM_PER_M))
}

/// Clamps feed-forward velocities to the joint limits (the motor model does not enforce them).
fn clamp_velocity(limit: &[f64], q: Vec<f64>, qd: Vec<f64>) -> (Vec<f64>, Vec<f64>) {
    let qd = qd.iter().zip(limit).map(|(v, l)| v.clamp(-l, *l)).collect();
    (q, qd)
}
