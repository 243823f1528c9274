//! The tool check: hold the electrode over the tissue where the camera sees it, find it in
//! the capture, and measure the offset between where the cell believes the tip is and where
//! it is seen (calibration and tool errors the plan cannot see otherwise).

mod fit;
mod hover;
mod model;

pub use fit::{MIN_TIP_POINTS, TipEstimate, TipView, estimate_tip_offset};
pub use hover::{
    TOOL_CHECK_HOVER_M, TOOL_CHECK_MIN_CLEARANCE_M, hover_tip_in_trachea, plan_tool_check,
};
pub use model::ToolModel;
