//! What the page shows and what the workflow waits for, shared by the server's handlers, the
//! supervisor and the observer.

use crate::image::capture_png;
use crate::record::Record;
use carina_core::RgbdFrame;
use carina_hal::{Decision, Interrupt, LabeledBox};
use serde::Serialize;
use std::sync::{Condvar, Mutex, MutexGuard};
use tokio::sync::watch;

/// The cell as the backend reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellStatus {
    /// Cautery output (W); 0 = off.
    pub cautery_power_w: f64,
    /// UR10e joint positions (rad).
    pub ur10e_q_rad: Vec<f64>,
    /// UR10e fastest joint speed (rad/s).
    pub ur10e_speed_rad_per_s: f64,
    /// UR5 joint positions (rad).
    pub ur5_q_rad: Vec<f64>,
    /// UR5 fastest joint speed (rad/s).
    pub ur5_speed_rad_per_s: f64,
    /// A read that failed (the backend's words), if any.
    pub error: Option<String>,
}

/// Which question a review asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReviewKind {
    /// Accept the detector's boxes, draw others, or re-image.
    Segmentation,
    /// Approve the planned cut or re-image.
    Cut,
    /// Go on after a tool check, or stop.
    ToolCheck,
}

/// The review the workflow waits on.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Pending {
    pub id: u64,
    pub kind: ReviewKind,
    pub cycle: u32,
    /// What the person is told (the review's figures and flags).
    pub summary: Vec<String>,
    /// Conditions that need a person's eye.
    pub flags: Vec<String>,
}

/// A capture as the page gets it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Images {
    /// Bumped with every new capture or overlay.
    pub seq: u64,
    pub width_px: u32,
    pub height_px: u32,
    pub capture_png: Option<Vec<u8>>,
    pub overlay_png: Option<Vec<u8>>,
    /// Which capture `capture_png` shows: its timestamp and camera pose.
    pub shown: Option<(f64, carina_core::Pose)>,
}

/// A point of the cut's side profile (trachea frame, mm).
#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct ProfilePoint {
    pub y_mm: f64,
    pub path_z_mm: f64,
    pub surface_z_mm: f64,
}

/// A cut made.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct CutDone {
    pub cycle: u32,
    pub x_mm: f64,
    pub length_mm: f64,
    pub self_supervision_rmse_mm: Option<f64>,
    pub images: u32,
    pub boxes_from_supervisor: bool,
}

/// Everything the page shows.
#[derive(Debug, Default)]
pub(crate) struct State {
    pub stage: Option<carina_workflow::Stage>,
    pub cycle: u32,
    pub status: Option<CellStatus>,
    pub images: Images,
    /// The boxes on the image: the detector's (with scores) or those in use.
    pub boxes: Vec<LabeledBox>,
    /// The latest capture's camera (pose as the workflow believes it, intrinsics).
    pub last_view: Option<(carina_core::Pose, carina_core::CameraIntrinsics)>,
    /// The planned path projected into the latest capture (px).
    pub path_px: Vec<[f64; 2]>,
    pub profile: Vec<ProfilePoint>,
    pub cuts: Vec<CutDone>,
    pub pending: Option<Pending>,
    answer: Option<(u64, Decision)>,
    next_id: u64,
    pub stop_requested: bool,
    pub finished: Option<String>,
}

/// The shared state and its signals.
pub(crate) struct Shared {
    state: Mutex<State>,
    answered: Condvar,
    /// Bumped on every change: the live-update streams wait on it.
    pub version: watch::Sender<u64>,
    pub token: String,
    pub interrupt: Interrupt,
    pub record: Record,
}

impl Shared {
    pub fn new(token: String, interrupt: Interrupt) -> Self {
        Self {
            state: Mutex::new(State::default()),
            answered: Condvar::new(),
            version: watch::channel(0).0,
            token,
            interrupt,
            record: Record::default(),
        }
    }

    pub fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Changes the state and tells the page.
    pub fn update(&self, f: impl FnOnce(&mut State)) {
        f(&mut self.lock());
        self.bump();
    }

    /// Puts `frame` on the page with `boxes`, no masks and no path. The PNG is encoded only
    /// when the frame is not the capture already shown (a segmentation review shows the
    /// capture the observer put up moments before).
    pub fn show_capture(&self, frame: &RgbdFrame, boxes: &[LabeledBox]) {
        let key = (frame.timestamp_s, frame.world_from_camera);
        let shown = self.lock().images.shown == Some(key);
        let png = (!shown).then(|| capture_png(frame));
        let k = frame.intrinsics;
        self.update(|s| {
            s.images.seq += 1;
            if let Some(png) = png {
                s.images.width_px = k.width_px;
                s.images.height_px = k.height_px;
                s.images.capture_png = png;
                s.images.shown = Some(key);
            }
            s.images.overlay_png = None;
            s.boxes = boxes.to_vec();
            s.path_px.clear();
            s.last_view = Some((frame.world_from_camera, k));
        });
    }

    pub fn bump(&self) {
        self.version.send_modify(|v| *v += 1);
    }

    pub fn pending(&self) -> Option<(ReviewKind, u64)> {
        self.lock().pending.as_ref().map(|p| (p.kind, p.id))
    }

    /// Puts a review up and waits for its answer. A stop (button or Ctrl-C) answers
    /// "reject"; nothing else does: a page that went away leaves the workflow waiting.
    pub fn ask(
        &self,
        kind: ReviewKind,
        cycle: u32,
        summary: Vec<String>,
        flags: Vec<String>,
    ) -> Decision {
        let mut s = self.lock();
        s.next_id += 1;
        let id = s.next_id;
        s.pending = Some(Pending {
            id,
            kind,
            cycle,
            summary,
            flags,
        });
        s.answer = None;
        drop(s);
        self.bump();
        let mut s = self.lock();
        let decision = loop {
            if let Some((a, _)) = &s.answer
                && *a == id
                && let Some((_, d)) = s.answer.take()
            {
                break d;
            }
            if self.interrupt.is_raised() || s.stop_requested {
                break Decision::Reject {
                    reason: "stopped by the supervisor".into(),
                };
            }
            s = self
                .answered
                .wait_timeout(s, std::time::Duration::from_millis(100))
                .map(|(g, _)| g)
                .unwrap_or_else(|e| e.into_inner().0);
        };
        s.pending = None;
        drop(s);
        self.bump();
        decision
    }

    /// Answers review `id`; `Err` (and nothing applied) when it is not the one pending.
    pub fn answer(
        &self,
        id: u64,
        decision: Decision,
    ) -> std::result::Result<(ReviewKind, u32), String> {
        let mut s = self.lock();
        let Some(p) = &s.pending else {
            return Err("no review is waiting for an answer".into());
        };
        if p.id != id {
            return Err(format!(
                "review {id} is not the one waiting (review {} is)",
                p.id
            ));
        }
        if s.answer.is_some() {
            return Err(format!("review {id} was already answered"));
        }
        let (kind, cycle) = (p.kind, p.cycle);
        s.answer = Some((id, decision));
        drop(s);
        self.answered.notify_all();
        Ok((kind, cycle))
    }

    /// The stop button: raises the run's interrupt and answers any pending review.
    pub fn stop(&self) {
        self.interrupt.raise();
        self.lock().stop_requested = true;
        self.answered.notify_all();
        self.bump();
    }
}
