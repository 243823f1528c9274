//! `carina-viz`: records a Carina run for the [rerun](https://rerun.io) viewer.
//!
//! A [`Recorder`] writes an `.rrd` file ([`Recorder::to_file`]) or streams to a running viewer
//! ([`Recorder::connect`]). It is the workflow's [`carina_workflow::Observer`] (captures,
//! detections, masks, clouds, the fitted surface, the planned and predicted cuts, stages,
//! per-cycle scalars) and takes plain data from the simulator or the real cell (robot link
//! shapes and poses, the tool tip and cautery power, the tissue, the gripper, ground-truth
//! labels, the executed path, outcome scalars, free-form log lines). It depends on the workflow
//! side only (core, perception, surface, planner, workflow), never on the simulator.
//!
//! Clones share one stream and state, so the workflow can own one clone as its observer while
//! the backend logs through another. Time is set by the caller ([`Recorder::set_sim_time_s`])
//! and applies to everything logged next, on two timelines: [`SIM_TIME`] (seconds on the
//! backend clock) and [`CYCLE`] (set by the observer hooks, or [`Recorder::set_cycle`]).
//!
//! # Entity paths ([`paths`])
//!
//! ```text
//! world                         ViewCoordinates (z up), AnnotationContext (classes), static
//! ├── camera                    Transform3D world_from_camera + Pinhole, per capture
//! │   └── image
//! │       ├── color             EncodedImage (JPEG), per capture
//! │       ├── depth             EncodedDepthImage (16-bit PNG, 0.1 mm units), per capture
//! │       ├── boxes             Boxes2D (class ids, "class score" labels), per segmentation
//! │       ├── segmentation      SegmentationImage (predicted masks), per segmentation
//! │       └── truth             SegmentationImage (simulator labels), per capture (sim only)
//! ├── clouds/{trachea,tumor}    Points3D, world frame, decimated, per segmentation
//! ├── trachea                   Transform3D world_from_trachea, static
//! │   ├── surface               Mesh3D of z = P(x, y) over its domain, per cycle
//! │   └── paths/{planned,predicted}   LineStrips3D (trachea frame), per cycle
//! ├── paths/executed            LineStrips3D (world), as logged by the backend
//! ├── robots/<robot>/<link>     Transform3D world_from_link (≤ 30 Hz of sim time)
//! │   └── shape_<i>             static link_from_shape + Boxes3D / Cylinders3D / Ellipsoids3D
//! ├── tool/{tip,trace}          Points3D tip, LineStrips3D trace of the current cycle
//! ├── tool_check/camera         Transform3D + Pinhole + image/{color,depth}, per tool check
//! ├── tool_check/{believed_tip,seen_tip}   Points3D (+ Arrows3D offset), per tool check
//! ├── gripper                   Transform3D world_from_gripper + axes
//! └── tissue/{tumor,trachea,base,char,removed}   Points3D, decimated, replaced after each cut
//! log/stages                    TextLog, one line per stage
//! log/events                    TextLog: cycle summaries, supervisor decisions, warnings
//! metrics/<name>                Scalars, unit in the name: surface_fit_rmse_mm,
//!                               self_supervision_rmse_mm, executed_cut_rmse_mm, energized_s, cut_x_mm, cut_length_mm,
//!                               trachea_points, tumor_points, images, interventions (per
//!                               cycle), cautery_power_w, gripper_retraction_mm,
//!                               tumor_removed_pct, tool_offset_mm (per tool check),
//!                               trachea_mask_iou / tumor_mask_iou (sim, per segmentation), and whatever [`Recorder::log_metric`] adds
//! ```
//!
//! Class ids of images and boxes are the simulator's label codes ([`classes`]).

pub mod capture;
pub mod convert;
pub mod error;
pub mod observer;
pub mod paths;
pub mod plan;
pub mod recorder;
pub mod robot;
pub mod tissue;
pub mod tool_check;
pub mod urdf_robot;

pub use capture::{DEPTH_UNIT_M, classes};
pub use error::{Result, VizError};
pub use observer::Clocked;
pub use plan::surface_mesh;
pub use recorder::{APPLICATION_ID, CYCLE, Recorder, RecorderOptions, SIM_TIME};
pub use robot::{LINK_GREY, LinkGeometry, LinkShape, link_shapes_from_urdf};
pub use tissue::TissueMaterial;
pub use urdf_robot::RecordedRobot;
