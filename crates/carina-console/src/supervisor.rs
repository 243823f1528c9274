//! The workflow's questions, put to the person at the page.

use crate::image::project_path;
use crate::state::{ReviewKind, Shared};
use carina_core::DetectionClass;
use carina_hal::{CutReview, Decision, SegmentationReview, Supervisor, ToolCheckReview};
use std::sync::Arc;

/// The console as the workflow's supervisor: each review is shown on the page and waits for
/// the person's answer (a stop answers "reject").
pub struct ConsoleSupervisor {
    shared: Arc<Shared>,
}

impl ConsoleSupervisor {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

fn mm(v_m: f64) -> String {
    format!("{:.2} mm", v_m * 1e3)
}

impl Supervisor for ConsoleSupervisor {
    fn review_segmentation(&self, review: &SegmentationReview<'_>) -> Decision {
        self.shared.show_capture(review.frame, review.detections);
        let mut summary = vec![format!(
            "{} detection(s); boxes scoring below {:.2} need you",
            review.detections.len(),
            review.score_threshold
        )];
        let mut flags = Vec::new();
        for class in [DetectionClass::Trachea, DetectionClass::Tumor] {
            match review.detections.iter().find(|b| b.class == class) {
                None => flags.push(format!("no {class:?} box found").to_lowercase()),
                Some(b) => {
                    summary.push(format!("{class:?} score {:.2}", b.score).to_lowercase());
                    if b.score < review.score_threshold {
                        flags.push(
                            format!(
                                "{class:?} score {:.2} below {:.2}",
                                b.score, review.score_threshold
                            )
                            .to_lowercase(),
                        );
                    }
                }
            }
        }
        flags.extend(review.flags.iter().map(|f| f.describe()));
        self.shared
            .ask(ReviewKind::Segmentation, review.cycle, summary, flags)
    }

    fn review_cut(&self, review: &CutReview<'_>) -> Decision {
        let view = self.shared.lock().last_view;
        let px = view
            .map(|(pose, k)| project_path(review.path, &pose, &k))
            .unwrap_or_default();
        self.shared.update(|s| s.path_px = px);
        let mut summary = vec![format!(
            "path {:.1} mm long, {} tip poses, {:.1} mm/s at {:.0} W",
            review.path.length_m() * 1e3,
            review.path.frame_from_tip.len(),
            review.path.speed_m_per_s * 1e3,
            review.path.power_w
        )];
        let mut flags = Vec::new();
        match review.self_supervision_rmse_m {
            Some(r) => {
                summary.push(format!(
                    "self-supervision RMSE {} (threshold {})",
                    mm(r),
                    mm(review.threshold_m)
                ));
                if r >= review.threshold_m {
                    flags.push(format!(
                        "self-supervision RMSE {} over the threshold",
                        mm(r)
                    ));
                }
            }
            None => summary.push("self-supervision RMSE: none (first cut)".into()),
        }
        if let Some(r) = review.executed_cut_rmse_m {
            summary.push(format!(
                "last cut re-imaged vs planned {} RMS (threshold {})",
                mm(r),
                mm(review.executed_cut_threshold_m)
            ));
            if r >= review.executed_cut_threshold_m {
                flags.push(format!("last cut {} off its plan", mm(r)));
            }
        }
        self.shared
            .ask(ReviewKind::Cut, review.cycle, summary, flags)
    }

    fn review_tool_check(&self, review: &ToolCheckReview) -> Decision {
        let flags = if review.over_limit() {
            vec![format!(
                "tool offset {} over the limit {}",
                mm(review.offset_norm_m()),
                mm(review.limit_m)
            )]
        } else {
            Vec::new()
        };
        self.shared.ask(
            ReviewKind::ToolCheck,
            review.cycle,
            vec![review.describe()],
            flags,
        )
    }
}
