//! `carina rehearse`: the real cell's software (the UR backend, its RTDE client, control
//! program, dashboard calls, capture folder and supervisor) against the twin.
//!
//! Two fake UR controllers ([`carina_ur::fake`]) listen on loopback. Their control programs
//! run as on a real controller, but the joints they report are those of the simulated cell's
//! arms, which servo to the controllers' commanded joints every physics step; the UR10e's
//! cautery output keys the sim's generator; a capture is rendered from the sim's true state
//! (at the UR5's actual pose) into the camera folder when the trigger command asks. The
//! physics runs paced by the wall clock, as the robots would, never ahead of it; the
//! controllers' cycles are its steps (one clock for their programs, watchdogs and
//! `timestamp`), and the host plays trajectories on that clock, so a physics step that runs
//! late delays the cut instead of reshaping it. A fault of the sim's arm (a
//! collision, a limit) is the controller's protective stop. Faults can be injected from this
//! side ([`Injection`]); the rehearsal records when each happened and when the sim's cautery
//! went off after it. At the end it writes the ground-truth outcome of the tissue.

mod capture;
pub mod cell_file;
mod run;

pub use run::{Injection, InjectionKind, RehearsalEvent, RehearsalReport};

use crate::{Result, TrialError};
use carina_core::scene::Scene;
use carina_kinematics::DhTable;
use carina_sim::{ArmId, SimCell};
use carina_ur::fake::{FakeConfig, FakeController};
use cell_file::{CellFileParts, Endpoints, cell_toml};
use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// How a rehearsal runs.
#[derive(Debug, Clone)]
pub struct RehearsalOptions {
    /// The UR10e controller's loopback address.
    pub ur10e_ip: IpAddr,
    /// The UR5 controller's loopback address.
    pub ur5_ip: IpAddr,
    /// Bind the standard UR ports (RTDE 30004, dashboard 29999, script 30002, primary 30001);
    /// `false`: ephemeral ports (parallel tests).
    pub standard_ports: bool,
    /// The capture folder (created; the trigger file lives in it).
    pub camera_dir: PathBuf,
    /// The rehearsal ends by itself after this much wall time (s).
    pub bound_s: f64,
    /// Threads for rendering a capture.
    pub render_threads: usize,
    /// Faults to inject.
    pub injections: Vec<Injection>,
    /// The cell file's control-program watchdog and host state timeout (ms).
    pub timeout_ms: u64,
}

/// The UR10e digital output that keys the cautery in the rehearsal's cell file.
pub const CAUTERY_OUTPUT: u8 = 0;

/// The file the cell's trigger command touches.
pub const TRIGGER_FILE: &str = ".rehearse-trigger";

/// The file the cell's gripper command writes the stage's new position into.
pub const GRIPPER_FILE: &str = ".rehearse-gripper";

/// A running rehearsal.
pub struct Rehearsal {
    cell_toml: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<RehearsalReport>>>,
    controllers: Arc<[FakeController; 2]>,
}

fn endpoints(f: &FakeController) -> Endpoints {
    Endpoints {
        rtde: f.rtde_addr(),
        dashboard: f.dashboard_addr(),
        script: f.script_addr(),
        primary: f.primary_addr(),
    }
}

impl Rehearsal {
    /// Builds the scene's cell, starts both controllers and the physics.
    pub fn start(scene: &Scene, opts: RehearsalOptions) -> Result<Self> {
        for ip in [opts.ur10e_ip, opts.ur5_ip] {
            if !ip.is_loopback() {
                return Err(TrialError::Refused(format!(
                    "the rehearsal binds loopback addresses only, not {ip}"
                )));
            }
        }
        if !(opts.bound_s.is_finite() && opts.bound_s > 0.0) {
            return Err(TrialError::Refused(format!(
                "the rehearsal's bound must be > 0 s, got {}",
                opts.bound_s
            )));
        }
        std::fs::create_dir_all(&opts.camera_dir)
            .map_err(|e| TrialError::Refused(format!("{}: {e}", opts.camera_dir.display())))?;
        let cell = SimCell::from_scene(scene)?;
        let calibration = cell.estimated_calibration();
        let controller = |id: ArmId, ip: IpAddr| -> Result<FakeController> {
            let kin = Arc::new(cell.kinematics(id).clone());
            let q0 = carina_kinematics::q6(cell.actual_q(id));
            // The sim's arms move as their URDFs say: the controllers' tables are nominal.
            let base = FakeConfig::for_arm_with_deltas(kin, q0, &DhTable::ZERO)?;
            let (rtde_port, dashboard_port, script_port, primary_port) = if opts.standard_ports {
                (30004, 29999, 30002, 30001)
            } else {
                (0, 0, 0, 0)
            };
            Ok(FakeController::start(FakeConfig {
                ip,
                rtde_port,
                dashboard_port,
                script_port,
                primary_port,
                external_clock: true,
                ..base
            })?)
        };
        let ur10e = controller(ArmId::Ur10e, opts.ur10e_ip)?;
        let ur5 = controller(ArmId::Ur5, opts.ur5_ip)?;
        let camera_dir =
            std::fs::canonicalize(&opts.camera_dir).unwrap_or_else(|_| opts.camera_dir.clone());
        let trigger = camera_dir.join(TRIGGER_FILE);
        let gripper_request = camera_dir.join(GRIPPER_FILE);
        let text = cell_toml(&CellFileParts {
            scene,
            calibration: &calibration,
            ur10e: endpoints(&ur10e),
            ur5: endpoints(&ur5),
            camera_dir: &camera_dir,
            trigger_file: &trigger,
            gripper_request: &gripper_request,
            cautery_output: CAUTERY_OUTPUT,
            gripper_travel_m: cell.gripper_travel_m(),
            timeout_ms: opts.timeout_ms,
            world_from_gripper_base: cell.world_from_gripper_base(),
            grip_x_m: cell.gripper_pull().grip_in_trachea.x,
        })
        .map_err(|e| TrialError::Refused(format!("writing the cell file: {e}")))?;
        let controllers = Arc::new([ur10e, ur5]);
        let stop = Arc::new(AtomicBool::new(false));
        let runner = run::Runner {
            cell: Mutex::new(cell),
            controllers: Arc::clone(&controllers),
            stop: Arc::clone(&stop),
            bound: Duration::from_secs_f64(opts.bound_s),
            camera_dir,
            trigger,
            gripper_request,
            render_threads: opts.render_threads.max(1),
            injections: opts.injections.clone(),
            offset_m: scene.planner.offset_m,
            power_w: scene.cautery.power_w,
        };
        let thread = std::thread::Builder::new()
            .name("rehearsal".into())
            .spawn(move || runner.run())
            .map_err(|e| TrialError::Refused(format!("starting the rehearsal thread: {e}")))?;
        Ok(Self {
            cell_toml: text,
            stop,
            thread: Some(thread),
            controllers,
        })
    }

    /// The `cell.toml` to run `carina trial --backend ur` with.
    pub fn cell_toml(&self) -> &str {
        &self.cell_toml
    }

    /// The UR10e's fake controller (for inspection).
    pub fn ur10e(&self) -> &FakeController {
        &self.controllers[0]
    }

    /// Asks the rehearsal to end.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Whether the physics thread has ended (stopped, bound reached or failed).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Waits for the end (stop or bound) and returns what happened.
    pub fn wait(mut self) -> Result<RehearsalReport> {
        let Some(t) = self.thread.take() else {
            return Err(TrialError::Refused(
                "the rehearsal was already waited for".into(),
            ));
        };
        t.join()
            .map_err(|_| TrialError::Refused("the rehearsal thread panicked".into()))?
    }
}

impl Drop for Rehearsal {
    fn drop(&mut self) {
        self.stop();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
