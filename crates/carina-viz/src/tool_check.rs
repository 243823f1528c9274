//! The tool check: its capture (the electrode in view), where the tip was believed to be and
//! where the camera saw it, the offset as a scalar and a log line.

use crate::Result;
use crate::convert::p3;
use crate::paths;
use crate::recorder::Recorder;
use carina_core::RgbdFrame;
use carina_workflow::ToolCheckRecord;
use nalgebra::{Point3, Vector3};
use re_sdk_types::archetypes::{Arrows3D, Points3D};
use re_sdk_types::datatypes::Rgba32;

impl Recorder {
    /// Logs one tool check: the frame under [`paths::TOOL_CHECK_CAMERA`], the believed and the
    /// seen tip (world; when the trachea frame is set), an arrow between them,
    /// `metrics/tool_offset_mm` and a line in `log/events`.
    pub fn log_tool_check(
        &self,
        cycle: u32,
        frame: &RgbdFrame,
        check: &ToolCheckRecord,
    ) -> Result<()> {
        self.set_cycle(cycle);
        self.log_capture_at(paths::TOOL_CHECK_CAMERA, frame)?;
        let offset = Vector3::from(check.offset_world_m);
        let world_from_trachea = self.with(|st, _| st.world_from_trachea);
        if let Some(w) = world_from_trachea {
            let believed = w * Point3::from(check.hover_tip_in_trachea_m);
            let seen = believed + offset;
            self.with(|st, rec| {
                let point = |p: &Point3<f64>, c: Rgba32| {
                    Points3D::new([p3(p)])
                        .with_radii([0.0008_f32])
                        .with_colors([c])
                };
                st.log(
                    rec,
                    paths::TOOL_CHECK_BELIEVED,
                    &point(&believed, Rgba32::from_rgb(230, 230, 230)),
                );
                st.log(
                    rec,
                    paths::TOOL_CHECK_SEEN,
                    &point(&seen, Rgba32::from_rgb(80, 140, 255)),
                );
                let arrow =
                    Arrows3D::from_vectors([[offset.x as f32, offset.y as f32, offset.z as f32]])
                        .with_origins([p3(&believed)])
                        .with_colors([Rgba32::from_rgb(80, 140, 255)]);
                st.log(rec, paths::TOOL_CHECK_SEEN, &arrow);
            });
        }
        self.log_metric("tool_offset_mm", check.offset_norm_m() * 1e3);
        let [x, y, z] = check.offset_world_m.map(|v| v * 1e3);
        let [sx, sy, sz] = check.sigma_world_m.map(|v| v * 1e3);
        self.log_event(&format!(
            "cycle {}: tool check: tip seen {x:+.2} {y:+.2} {z:+.2} mm (± {sx:.2} {sy:.2} {sz:.2}) \
             from where it was believed, {} points, fit rms {:.2} mm, {}",
            cycle + 1,
            check.points,
            check.fit_rms_m * 1e3,
            if check.applied {
                "correction applied"
            } else {
                "not applied"
            }
        ));
        Ok(())
    }
}
