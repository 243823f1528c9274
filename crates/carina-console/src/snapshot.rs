//! The state as the page reads it (JSON).

use crate::state::Shared;
use serde_json::{Value, json};

/// Everything the page shows, as one JSON object.
pub(crate) fn snapshot(shared: &Shared) -> Value {
    let s = shared.lock();
    json!({
        "stage": s.stage,
        "cycle": s.cycle,
        "status": s.status,
        "image": {
            "seq": s.images.seq,
            "width_px": s.images.width_px,
            "height_px": s.images.height_px,
            "capture": s.images.capture_png.is_some(),
            "overlay": s.images.overlay_png.is_some(),
        },
        "boxes": s.boxes,
        "path_px": s.path_px,
        "profile": s.profile,
        "cuts": s.cuts,
        "pending": s.pending,
        "stop_requested": s.stop_requested || shared.interrupt.is_raised(),
        "finished": s.finished,
    })
}
