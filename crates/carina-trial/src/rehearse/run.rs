//! The rehearsal's physics loop: controllers' commands into the sim, the sim's joints back,
//! the cautery output, captures, injected faults and what the cell did after them.

use super::capture::write_rehearsal_capture;
use crate::Result;
use carina_sim::{ArmId, SimCell};
use carina_tissue::{CutGoal, OutcomeSummary};
use carina_ur::fake::FakeController;
use carina_ur::fake::model::{PlantState, SAFETY_PROTECTIVE_STOP};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// A fault the rehearsal injects.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum InjectionKind {
    /// The UR10e controller enters a protective stop.
    ProtectiveStop,
    /// The UR10e controller closes every connection (RTDE, dashboard, script).
    DropConnection,
    /// The camera writes nothing from then on.
    CameraSilent,
    /// The UR10e controller's state packets stop for `stall_ms`.
    LatePacket {
        /// How long (ms).
        stall_ms: u64,
    },
}

/// When to inject a fault: `delay_s` of sim time after the cautery first switches on in cut
/// `cut` (1-based), or after the start when `cut` is 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Injection {
    /// What.
    pub kind: InjectionKind,
    /// The cut whose start it follows (0: the rehearsal's start).
    pub cut: u32,
    /// Sim time after that (s).
    pub delay_s: f64,
}

/// What happened to one injected fault.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InjectionRecord {
    /// The fault.
    pub injection: Injection,
    /// Sim time it was injected (s).
    pub at_sim_s: f64,
    /// Whether the sim's cautery was energised then.
    pub cautery_was_on: bool,
    /// Sim time from the injection until the sim's cautery was off (s; 0 when it was off).
    pub cautery_off_after_s: Option<f64>,
    /// The UR10e's largest joint speed 0.5 s (sim) after the injection (rad/s), if reached.
    pub ur10e_speed_after_0_5_s_rad_per_s: Option<f64>,
}

/// Something the rehearsal saw.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RehearsalEvent {
    /// Sim time (s).
    pub sim_time_s: f64,
    /// What.
    pub what: String,
}

/// The rehearsal's report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RehearsalReport {
    /// Sim time run (s).
    pub sim_time_s: f64,
    /// Wall time run (s).
    pub wall_time_s: f64,
    /// Captures written.
    pub captures: u32,
    /// Cuts (cautery activations).
    pub cautery_activations: u32,
    /// The ground truth at the end.
    pub outcome: OutcomeSummary,
    /// Injected faults and what followed.
    pub injections: Vec<InjectionRecord>,
    /// Controller watchdog trips: (sim time of the trip, sim time from it until the sim's
    /// cautery was off, s).
    pub watchdog_trips: Vec<(f64, Option<f64>)>,
    /// Faults, captures, cautery switches, in order.
    pub events: Vec<RehearsalEvent>,
    /// The sim's cautery power at the end (W).
    pub final_power_w: f64,
    /// The UR10e's largest joint speed at the end (rad/s).
    pub final_ur10e_speed_rad_per_s: f64,
}

pub(super) struct Runner {
    pub cell: Mutex<SimCell>,
    pub controllers: Arc<[FakeController; 2]>,
    pub stop: Arc<AtomicBool>,
    pub bound: Duration,
    pub camera_dir: PathBuf,
    pub trigger: PathBuf,
    pub gripper_request: PathBuf,
    pub render_threads: usize,
    pub injections: Vec<Injection>,
    pub offset_m: f64,
    pub power_w: f64,
}

/// State of the loop.
#[derive(Default)]
struct Book {
    events: Vec<RehearsalEvent>,
    records: Vec<InjectionRecord>,
    pending: Vec<Injection>,
    cut_starts: Vec<f64>,
    camera_silent: bool,
    captures: u32,
    watchdog_seen: u32,
    watchdog: Vec<(f64, Option<f64>)>,
    faulted: [bool; 2],
}

const ARMS: [ArmId; 2] = [ArmId::Ur10e, ArmId::Ur5];

/// Steps the physics may run back to back to make up for a late one (more is dropped).
const MAX_CATCH_UP: u32 = 2;

fn lock(m: &Mutex<SimCell>) -> MutexGuard<'_, SimCell> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Runner {
    pub(super) fn run(self) -> Result<RehearsalReport> {
        let start = Instant::now();
        let dt = lock(&self.cell).dt_s();
        let mut book = Book {
            pending: self.injections.clone(),
            ..Book::default()
        };
        let period = Duration::from_secs_f64(dt);
        let mut due = start;
        while !self.stop.load(Ordering::SeqCst) && start.elapsed() < self.bound {
            // The physics keeps pace with the wall clock and never runs ahead of it. A step
            // that ran late (a render, a loaded machine) is not caught up: a burst of steps
            // would age the host's heartbeat by controller time it never had to send in.
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            } else if now - due > MAX_CATCH_UP * period {
                due = now;
            }
            self.tick(&mut book, dt)?;
            due += period;
            if self.trigger.exists() {
                let _ = std::fs::remove_file(&self.trigger);
                self.capture(&mut book)?;
            }
            if self.gripper_request.exists() {
                self.move_gripper(&mut book);
            }
        }
        let cell = lock(&self.cell);
        let outcome = cell.tissue().summary(&CutGoal {
            offset_m: self.offset_m,
        });
        Ok(RehearsalReport {
            sim_time_s: cell.time_s(),
            wall_time_s: start.elapsed().as_secs_f64(),
            captures: book.captures,
            cautery_activations: book.cut_starts.len() as u32,
            outcome,
            injections: book.records,
            watchdog_trips: book.watchdog,
            events: book.events,
            final_power_w: cell.power_w(),
            final_ur10e_speed_rad_per_s: cell
                .actual_qd(ArmId::Ur10e)
                .iter()
                .fold(0.0_f64, |a, v| a.max(v.abs())),
        })
    }

    /// One controller cycle and one physics step of `dt_s` with the controllers' commands,
    /// and the sim's joints reported back.
    fn tick(&self, book: &mut Book, dt_s: f64) -> Result<()> {
        let [ur10e, ur5] = &*self.controllers;
        // One clock: the controllers' programs, servo and `timestamp` advance with the
        // physics, so a host that plays its trajectories on the controller's clock cuts the
        // same path however the two processes are scheduled.
        ur10e.step(dt_s);
        ur5.step(dt_s);
        // The controllers' commanded joints and velocities: the drives' position reference
        // and velocity feed-forward.
        let (cmd10, outputs, trips) =
            ur10e.with_model(|m| ((m.q, m.qd), m.digital_out, m.watchdog_trips));
        let cmd5 = ur5.with_model(|m| (m.q, m.qd));
        let mut cell = lock(&self.cell);
        let t = cell.time_s();
        for (i, (id, cmd)) in ARMS.iter().zip([cmd10, cmd5]).enumerate() {
            if cell.fault(*id).is_none()
                && let Err(e) = cell.servo(*id, &cmd.0, &cmd.1)
                && !book.faulted[i]
            {
                book.event(t, format!("{}: servo set-point refused: {e}", id.name()));
            }
        }
        let on = outputs & (1 << super::CAUTERY_OUTPUT) != 0;
        let want = if on { self.power_w } else { 0.0 };
        if want != cell.power_w() {
            match cell.set_power_w(want) {
                Ok(()) if want > 0.0 => {
                    book.cut_starts.push(t);
                    book.event(t, format!("cautery on (cut {})", book.cut_starts.len()));
                }
                Ok(()) => book.event(t, "cautery off".into()),
                Err(e) => book.event(t, format!("cautery refused: {e}")),
            }
        }
        cell.step()?;
        let t = cell.time_s();
        for (i, (id, ctl)) in ARMS.iter().zip([ur10e, ur5]).enumerate() {
            if let Some(f) = cell.fault(*id)
                && !book.faulted[i]
            {
                book.faulted[i] = true;
                book.event(t, format!("{}: sim fault, protective stop: {f}", id.name()));
                ctl.safety_stop(SAFETY_PROTECTIVE_STOP);
            }
            let q = carina_kinematics::q6(cell.actual_q(*id));
            let qd = carina_kinematics::q6(cell.actual_qd(*id));
            ctl.with_model(|m| m.plant = Some(PlantState { q, qd }));
        }
        let power = cell.power_w();
        let speed10 = cell
            .actual_qd(ArmId::Ur10e)
            .iter()
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        drop(cell);
        self.follow_up(book, t, power, speed10, trips);
        self.inject_due(book, t, power);
        Ok(())
    }

    /// Fills in what the cell did after each injected fault and watchdog trip.
    fn follow_up(&self, book: &mut Book, t: f64, power_w: f64, speed10: f64, trips: u32) {
        for r in &mut book.records {
            if r.cautery_off_after_s.is_none() && power_w == 0.0 {
                r.cautery_off_after_s = Some(t - r.at_sim_s);
            }
            if r.ur10e_speed_after_0_5_s_rad_per_s.is_none() && t - r.at_sim_s >= 0.5 {
                r.ur10e_speed_after_0_5_s_rad_per_s = Some(speed10);
            }
        }
        if trips > book.watchdog_seen {
            book.watchdog_seen = trips;
            book.watchdog.push((t, None));
            book.event(t, "ur10e: control program watchdog tripped".into());
        }
        for w in &mut book.watchdog {
            if w.1.is_none() && power_w == 0.0 {
                w.1 = Some(t - w.0);
            }
        }
    }

    /// Injects the faults whose time has come.
    fn inject_due(&self, book: &mut Book, t: f64, power_w: f64) {
        let due: Vec<Injection> = book
            .pending
            .iter()
            .filter(|j| {
                let since = if j.cut == 0 {
                    Some(0.0)
                } else {
                    book.cut_starts.get(j.cut as usize - 1).copied()
                };
                since.is_some_and(|s| t >= s + j.delay_s)
            })
            .copied()
            .collect();
        book.pending.retain(|j| !due.contains(j));
        let ur10e = &self.controllers[0];
        for j in due {
            match j.kind {
                InjectionKind::ProtectiveStop => ur10e.safety_stop(SAFETY_PROTECTIVE_STOP),
                InjectionKind::DropConnection => ur10e.drop_connections(),
                InjectionKind::CameraSilent => book.camera_silent = true,
                InjectionKind::LatePacket { stall_ms } => {
                    ur10e.stall_outputs(Duration::from_millis(stall_ms))
                }
            }
            book.event(t, format!("injected {:?}", j.kind));
            book.records.push(InjectionRecord {
                injection: j,
                at_sim_s: t,
                cautery_was_on: power_w > 0.0,
                cautery_off_after_s: (power_w == 0.0).then_some(0.0),
                ur10e_speed_after_0_5_s_rad_per_s: None,
            });
        }
    }

    /// Moves the sim's gripper stage to the position the cell's gripper command asked for,
    /// then removes the request (what the command waits for); a refusal is written for the
    /// command to report.
    fn move_gripper(&self, book: &mut Book) {
        let mut cell = lock(&self.cell);
        let t = cell.time_s();
        let moved = std::fs::read_to_string(&self.gripper_request)
            .map_err(|e| format!("reading {}: {e}", self.gripper_request.display()))
            .and_then(|text| {
                let target: f64 = text
                    .trim()
                    .parse()
                    .map_err(|_| format!("`{}` is not a stage position in m", text.trim()))?;
                let from = cell.gripper_retraction_m();
                cell.retract_gripper(target - from)
                    .map(|()| (from, target))
                    .map_err(|e| e.to_string())
            });
        drop(cell);
        match moved {
            Ok((from, to)) => book.event(
                t,
                format!("gripper stage {:.2} → {:.2} mm", from * 1e3, to * 1e3),
            ),
            Err(why) => {
                book.event(t, format!("gripper move refused: {why}"));
                let _ = std::fs::write(
                    super::cell_file::gripper_error_file(&self.gripper_request),
                    &why,
                );
            }
        }
        let _ = std::fs::remove_file(&self.gripper_request);
    }

    /// Renders a capture from the sim's true state into the camera folder (unless the camera
    /// was silenced).
    fn capture(&self, book: &mut Book) -> Result<()> {
        let t = lock(&self.cell).time_s();
        if book.camera_silent {
            book.event(t, "capture asked; the camera is silent".into());
            return Ok(());
        }
        let stem = format!("rehearsal_{:04}", book.captures);
        let frame = {
            let mut cell = lock(&self.cell);
            carina_sim::camera::render_cell(&mut cell, self.render_threads)?
        };
        write_rehearsal_capture(&self.camera_dir, &stem, &frame)?;
        book.captures += 1;
        book.event(t, format!("capture {stem} written"));
        Ok(())
    }
}

impl Book {
    fn event(&mut self, sim_time_s: f64, what: String) {
        self.events.push(RehearsalEvent { sim_time_s, what });
    }
}
