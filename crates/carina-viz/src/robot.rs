//! Robots (link shapes once, link poses at a capped rate), the tool tip and its trace, the
//! cautery power and the gripper.

use crate::convert::{p3, transform};
use crate::paths;
use crate::recorder::Recorder;
use carina_core::Pose;
use nalgebra::Point3;
use re_sdk_types::archetypes::{
    Boxes3D, Cylinders3D, Ellipsoids3D, LineStrips3D, Points3D, Scalars, TransformAxes3D,
};
use re_sdk_types::components::FillMode;
use re_sdk_types::datatypes::Rgba32;

/// A primitive of a link's visual geometry (the URDF primitives; URDF cylinders run along z).
pub use carina_kinematics::UrdfShape as LinkGeometry;

/// One visual shape of one link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// The link's name (its entity is `world/robots/<robot>/<link>`).
    pub link: String,
    /// Where the shape sits in the link frame (the URDF `<visual><origin>`).
    pub link_from_shape: Pose,
    /// The primitive.
    pub geometry: LinkGeometry,
    /// RGBA colour (the URDF material's, else grey).
    pub rgba: [u8; 4],
}

/// Default colour of a link without a material.
pub const LINK_GREY: [u8; 4] = [170, 175, 185, 255];

/// The primitive visual shapes of a parsed URDF (mesh visuals are skipped; they are counted in
/// the second value). Colours come from the visual's material or the robot's named materials.
pub fn link_shapes_from_urdf(robot: &urdf_rs::Robot) -> (Vec<LinkShape>, usize) {
    let (mut shapes, mut skipped) = (Vec::new(), 0);
    for e in carina_kinematics::link_elements(robot, carina_kinematics::ShapeSet::Visual) {
        let Some(geometry) = e.shape else {
            skipped += 1;
            continue;
        };
        shapes.push(LinkShape {
            link: e.link,
            link_from_shape: e.link_from_shape,
            geometry,
            rgba: rgba_u8(e.rgba),
        });
    }
    (shapes, skipped)
}

/// A URDF material colour (RGBA in [0, 1]) as 8-bit RGBA; [`LINK_GREY`] when there is none.
pub(crate) fn rgba_u8(rgba: Option<[f64; 4]>) -> [u8; 4] {
    rgba.map_or(LINK_GREY, |c| {
        c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)
    })
}

/// The trace keeps a tip position only this far (m) from the last one it kept.
pub const TRACE_STEP_M: f64 = 0.0005;

/// A link whose pose moved less than this (m, and rad) since its last row is not logged again:
/// a hundredth of a millimetre, far below what a viewer shows, and above the micrometre
/// jitter of a servo holding position.
pub const LINK_STILL_M: f64 = 1e-5;

/// The tool tip's trace in the current cycle.
#[derive(Debug, Default)]
pub(crate) struct TipTrace {
    points: Vec<[f32; 3]>,
    last_kept: Option<Point3<f64>>,
    last_point_s: Option<f64>,
    last_strip_s: Option<f64>,
    last_power_w: Option<f64>,
}

impl TipTrace {
    pub(crate) fn clear(&mut self) {
        self.points.clear();
        self.last_kept = None;
        self.last_point_s = None;
        self.last_strip_s = None;
    }
}

/// True when `now` is at least `1 / rate_hz` after `last` (or there is no `last`, or `now` went
/// back in time).
fn due(last: Option<f64>, now: f64, rate_hz: f64) -> bool {
    match last {
        None => true,
        Some(l) => now < l || rate_hz <= 0.0 || now - l >= 1.0 / rate_hz - 1e-9,
    }
}

impl Recorder {
    /// Logs a robot's link shapes once (static): `world/robots/<robot>/<link>/shape_<i>`.
    pub fn log_robot_geometry(&self, robot: &str, shapes: &[LinkShape]) {
        self.with(|st, rec| {
            let mut index = std::collections::BTreeMap::<&str, usize>::new();
            for s in shapes {
                let i = index.entry(s.link.as_str()).or_default();
                let entity = format!("{}/shape_{i}", paths::link(robot, &s.link));
                *i += 1;
                let [r, g, b, a] = s.rgba;
                let color = Rgba32::from_unmultiplied_rgba(r, g, b, a);
                st.log_static(rec, &entity, &transform(&s.link_from_shape));
                match s.geometry {
                    LinkGeometry::Box { size_m } => {
                        let h = size_m.map(|v| (v / 2.0) as f32);
                        let b = Boxes3D::from_half_sizes([h])
                            .with_colors([color])
                            .with_fill_mode(FillMode::Solid);
                        st.log_static(rec, &entity, &b);
                    }
                    LinkGeometry::Cylinder { radius_m, length_m } => {
                        let c = Cylinders3D::from_lengths_and_radii(
                            [length_m as f32],
                            [radius_m as f32],
                        )
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid);
                        st.log_static(rec, &entity, &c);
                    }
                    LinkGeometry::Sphere { radius_m } => {
                        let e = Ellipsoids3D::from_radii([radius_m as f32])
                            .with_colors([color])
                            .with_fill_mode(FillMode::Solid);
                        st.log_static(rec, &entity, &e);
                    }
                }
            }
        });
    }

    /// Logs `world_from_link` for each `(link, pose)` of `robot`, at most at
    /// [`crate::RecorderOptions::link_rate_hz`] of sim time and only for links that moved
    /// (more than [`LINK_STILL_M`] m or rad) since their last row: call it every physics step.
    /// Returns whether this call was due (whether any link then moved or not).
    pub fn log_link_poses(&self, robot: &str, world_from_link: &[(&str, Pose)]) -> bool {
        self.with(|st, rec| {
            let now = st.sim_time_s;
            if !due(
                st.last_link_s.get(robot).copied(),
                now,
                st.options.link_rate_hz,
            ) {
                return false;
            }
            st.last_link_s.insert(robot.to_owned(), now);
            for (link, pose) in world_from_link {
                let entity = paths::link(robot, link);
                let still = st.last_link_pose.get(&entity).is_some_and(|last| {
                    let (dt, dr) = carina_core::pose::pose_distance(last, pose);
                    dt < LINK_STILL_M && dr < LINK_STILL_M
                });
                if !still {
                    st.log(rec, &entity, &transform(pose));
                    st.last_link_pose.insert(entity, *pose);
                }
            }
            true
        })
    }

    /// Logs the tool tip (world frame) and the cautery power (`metrics/cautery_power_w`): the
    /// point and the power at most at the link rate (a power change always), the growing trace
    /// of the current cycle at [`crate::RecorderOptions::trace_rate_hz`]. Call it every step.
    pub fn log_tool_tip(&self, tip_in_world: &Point3<f64>, cautery_power_w: f64) {
        self.with(|st, rec| {
            let now = st.sim_time_s;
            let (link_hz, trace_hz) = (st.options.link_rate_hz, st.options.trace_rate_hz);
            let changed = st.trace.last_power_w != Some(cautery_power_w);
            if !changed && !due(st.trace.last_point_s, now, link_hz) {
                return;
            }
            st.trace.last_point_s = Some(now);
            st.trace.last_power_w = Some(cautery_power_w);
            if st
                .trace
                .last_kept
                .is_none_or(|k| (tip_in_world - k).norm() >= TRACE_STEP_M)
            {
                st.trace.last_kept = Some(*tip_in_world);
                st.trace.points.push(p3(tip_in_world));
            }
            let on = cautery_power_w > 0.0;
            let color = if on {
                Rgba32::from_rgb(255, 200, 0)
            } else {
                Rgba32::from_rgb(230, 230, 230)
            };
            let tip = Points3D::new([p3(tip_in_world)])
                .with_radii([0.0015_f32])
                .with_colors([color]);
            st.log(rec, paths::TOOL_TIP, &tip);
            st.log(
                rec,
                &paths::metric("cautery_power_w"),
                &Scalars::single(cautery_power_w),
            );
            if due(st.trace.last_strip_s, now, trace_hz) && st.trace.points.len() > 1 {
                st.trace.last_strip_s = Some(now);
                let strip = LineStrips3D::new([st.trace.points.clone()])
                    .with_radii([0.0002_f32])
                    .with_colors([Rgba32::from_rgb(255, 220, 80)]);
                st.log(rec, paths::TOOL_TRACE, &strip);
            }
        });
    }

    /// Logs the gripper pose (`world/gripper`, with axes 2 cm long) and how far it has
    /// retracted the tumor (`metrics/gripper_retraction_mm`).
    pub fn log_gripper(&self, world_from_gripper: &Pose, retraction_m: f64) {
        self.with(|st, rec| {
            st.log(rec, paths::GRIPPER, &transform(world_from_gripper));
            st.log(rec, paths::GRIPPER, &TransformAxes3D::new(0.02_f32));
            st.log(
                rec,
                &paths::metric("gripper_retraction_mm"),
                &Scalars::single(retraction_m * 1e3),
            );
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::pose::pose_from_xyz_rpy;

    #[test]
    fn rate_limit() {
        assert!(due(None, 0.0, 30.0));
        assert!(!due(Some(0.0), 0.01, 30.0));
        assert!(due(Some(0.0), 1.0 / 30.0, 30.0));
        assert!(due(Some(1.0), 0.5, 30.0), "time went back: log");
    }

    #[test]
    fn urdf_shapes_with_colours_and_origins() {
        let xml = r#"<robot name="r">
          <material name="blue"><color rgba="0 0 1 1"/></material>
          <link name="a"><visual><origin xyz="0 0 0.1" rpy="0 0 0"/>
            <geometry><box size="0.1 0.2 0.3"/></geometry><material name="blue"/></visual>
            <visual><geometry><cylinder radius="0.02" length="0.5"/></geometry></visual></link>
          <link name="b"><visual><geometry><mesh filename="x.stl"/></geometry></visual></link>
        </robot>"#;
        let robot = urdf_rs::read_from_string(xml).unwrap();
        let (shapes, skipped) = link_shapes_from_urdf(&robot);
        assert_eq!(skipped, 1);
        assert_eq!(shapes.len(), 2);
        assert_eq!(shapes[0].rgba, [0, 0, 255, 255]);
        assert_eq!(shapes[1].rgba, LINK_GREY);
        assert!((shapes[0].link_from_shape.translation.vector.z - 0.1).abs() < 1e-12);
        assert_eq!(
            shapes[1].geometry,
            LinkGeometry::Cylinder {
                radius_m: 0.02,
                length_m: 0.5
            }
        );
    }

    #[test]
    fn link_poses_and_tip_are_rate_limited() {
        let dir = tempfile::tempdir().unwrap();
        let r = Recorder::to_file(dir.path().join("r.rrd")).unwrap();
        let mut logged = 0;
        for step in 0..=100 {
            // 1 s of sim time at 100 Hz physics; the base stands still, tool0 moves 1 mm/step
            r.set_sim_time_s(step as f64 * 0.01);
            let tool0 = pose_from_xyz_rpy([step as f64 * 1e-3, 0.0, 0.0], [0.0; 3]);
            let links = [("base", Pose::identity()), ("tool0", tool0)];
            logged += usize::from(r.log_link_poses("ur10e", &links));
            let power = if step >= 50 { 24.0 } else { 0.0 };
            r.log_tool_tip(&Point3::new(step as f64 * 1e-3, 0.0, 0.0), power);
        }
        r.finish().unwrap();
        let rows = r.rows();
        // 0, 0.04, 0.08, … (every 4th step at 30 Hz) → 26 rows in 1 s.
        assert_eq!(logged, 26);
        assert_eq!(rows["world/robots/ur10e/tool0"], 26);
        assert_eq!(
            rows["world/robots/ur10e/base"], 1,
            "a still link is logged once"
        );
        // The tip follows the same grid (0, 0.04, …, 0.48: 13 rows) until the power change at
        // step 50 (0.50 s), which is logged at once though it is off the grid and restarts it
        // (0.54, …, 0.98: 12 more; 1.00 is only 0.02 s after 0.98) → 13 + 1 + 12.
        assert_eq!(rows[paths::TOOL_TIP], 26);
        assert_eq!(rows["metrics/cautery_power_w"], 26);
        // The trace is re-logged at 2 Hz on tip samples: at 0.04 (the first with 2 points) and
        // 0.54 (the first sample ≥ 0.5 s later); 1.04 is past the end.
        assert_eq!(rows[paths::TOOL_TRACE], 2, "{rows:?}");
    }
}
