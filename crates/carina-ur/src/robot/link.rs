//! The connection threads and the `Arm` implementation of one UR controller.

use super::state::{
    self, ROBOT_MODE_RUNNING, RUNTIME_PLAYING, RobotState, SAFETY_NORMAL, robot_mode_name,
    runtime_state_name, safety_mode_name,
};
use crate::dashboard::DashboardClient;
use crate::digital_out::{DigitalOutput, OutputKind};
use crate::rtde::client::{ControllerVersion, RtdeClient, send_on};
use crate::rtde::{DATA_PACKAGE, PacketReader, Recipe, Value};
use crate::script::{self, Command, ProgramParams, ProgramStatus};
use crate::{Result, UrError};
use carina_core::{JointLimits, JointState, Trajectory};
use carina_hal::checks::check_start;
use carina_hal::motion::MotionTracker;
use carina_hal::{Arm, HalError, MotionId, MotionStatus};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Everything needed to connect to one controller.
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// Arm name (`ur10e`, `ur5`).
    pub name: String,
    /// RTDE endpoint.
    pub rtde: SocketAddr,
    /// Dashboard endpoint.
    pub dashboard: SocketAddr,
    /// Script endpoint.
    pub script: SocketAddr,
    /// Joint limits the arm reports (guards may tighten them).
    pub limits: JointLimits,
    /// Connect/read/write timeout of setup steps.
    pub io_timeout: Duration,
    /// Longest gap between state packets before the host faults.
    pub state_timeout: Duration,
    /// The control program's heartbeat watchdog.
    pub watchdog: Duration,
    /// Period of the command stream (heartbeat, servo targets).
    pub command_period: Duration,
    /// RTDE output frequency (500 on e-Series).
    pub frequency_hz: f64,
    /// The cautery output (switched off by the program's watchdog).
    pub cautery: DigitalOutput,
    /// Every output the host drives (switched off on any fault).
    pub owned_outputs: Vec<DigitalOutput>,
    /// A motion succeeds when every joint is this close to the last sample (rad).
    pub settle_tolerance_rad: f64,
    /// How long past its duration a motion may take to settle.
    pub settle_timeout: Duration,
    /// A trajectory must start this close to the measured state (rad).
    pub start_tolerance_rad: f64,
}

impl LinkConfig {
    /// Defaults for a controller at `host` with the standard ports.
    pub fn new(
        name: &str,
        rtde: SocketAddr,
        dashboard: SocketAddr,
        script: SocketAddr,
        limits: JointLimits,
        cautery: DigitalOutput,
    ) -> Self {
        Self {
            name: name.to_string(),
            rtde,
            dashboard,
            script,
            limits,
            io_timeout: Duration::from_secs(2),
            state_timeout: Duration::from_millis(100),
            watchdog: Duration::from_millis(100),
            command_period: Duration::from_millis(8),
            frequency_hz: 500.0,
            cautery,
            owned_outputs: vec![cautery],
            settle_tolerance_rad: 5e-4,
            settle_timeout: Duration::from_secs(2),
            start_tolerance_rad: 2e-3,
        }
    }
}

/// How many command periods ahead a servo target lies (and how long `servoj` is given to
/// reach it): the command stream tolerates one late command without the arm stopping.
const SERVO_LEAD_PERIODS: f64 = 3.0;

struct Shared {
    state: Option<RobotState>,
    last_rx: Instant,
    /// The controller time the current servo target was computed at: one target per
    /// controller cycle, however often the writer ticks.
    servo_at_s: Option<f64>,
    /// How many controller times (state `timestamp`s) have been seen (the writer waits for
    /// the next).
    clock_count: u64,
    fault: Option<String>,
    program_expected: bool,
    /// The motions the writer streams, each started at a controller time
    /// ([`Shared::controller_now_s`] then, s): a trajectory is played on the controller's
    /// clock, so host jitter neither bunches nor stretches its set-points.
    motions: MotionTracker<f64>,
    seq: i32,
    cmd: Command,
    q_cmd: [f64; 6],
    time_s: f64,
    heartbeat: i32,
    /// Desired output values (standard, configurable) and the masks the host owns.
    out: [u8; 2],
    mask: [u8; 2],
    writer: TcpStream,
    writer_dead: bool,
}

impl Shared {
    /// The controller's time (s): the newest state's `timestamp`.
    fn controller_now_s(&self) -> Option<f64> {
        self.state.as_ref().map(|s| s.timestamp_s)
    }
}

struct Inner {
    cfg: LinkConfig,
    recipe_in: Recipe,
    shared: Mutex<Shared>,
    /// Signalled when a state packet brings a new controller time (the writer answers it).
    new_time: Condvar,
    stop: AtomicBool,
}

fn lock(m: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn bank(o: &DigitalOutput) -> usize {
    match o.kind {
        OutputKind::Standard => 0,
        OutputKind::Configurable => 1,
    }
}

impl Inner {
    fn values(&self, sh: &Shared) -> Vec<Value> {
        let mut v = vec![
            Value::Int32(sh.seq),
            Value::Int32(sh.cmd as i32),
            Value::Int32(sh.heartbeat),
            Value::Int32((sh.time_s * 1e6).round().clamp(0.0, f64::from(i32::MAX)) as i32),
        ];
        v.extend(sh.q_cmd.iter().map(|q| Value::Double(*q)));
        v.extend([
            Value::Uint8(sh.mask[0]),
            Value::Uint8(sh.out[0]),
            Value::Uint8(sh.mask[1]),
            Value::Uint8(sh.out[1]),
        ]);
        v
    }

    /// Sends the current inputs (caller holds the lock, so packets never reorder).
    fn send(&self, sh: &mut Shared) {
        if sh.writer_dead {
            return;
        }
        let values = self.values(sh);
        let what = format!("{} rtde {}", self.cfg.name, self.cfg.rtde);
        if let Err(e) = send_on(&mut sh.writer, &self.recipe_in, &values, &what) {
            sh.writer_dead = true;
            self.trip(sh, format!("command stream lost: {e}"));
        }
    }

    fn new_command(sh: &mut Shared, cmd: Command) {
        sh.seq = sh.seq.wrapping_add(1);
        sh.cmd = cmd;
    }

    /// Latches a fault: outputs low, stopj, motion faulted.
    fn trip(&self, sh: &mut Shared, reason: String) {
        if sh.fault.is_some() {
            return;
        }
        let reason = format!("{}: {reason}", self.cfg.name);
        sh.out = [0, 0];
        sh.motions.end(MotionStatus::Faulted {
            reason: reason.clone(),
        });
        sh.fault = Some(reason);
        Self::new_command(sh, Command::Stopj);
        self.send(sh);
    }

    fn health(&self, sh: &Shared, now: Instant) -> Option<String> {
        let gap = now.saturating_duration_since(sh.last_rx);
        if gap > self.cfg.state_timeout {
            return Some(format!(
                "no state packet for {} ms (limit {} ms)",
                gap.as_millis(),
                self.cfg.state_timeout.as_millis()
            ));
        }
        let s = sh.state.as_ref()?;
        if s.safety_mode != SAFETY_NORMAL {
            return Some(format!(
                "safety mode {} ({})",
                safety_mode_name(s.safety_mode),
                s.safety_mode
            ));
        }
        if s.robot_mode != ROBOT_MODE_RUNNING {
            return Some(format!(
                "robot mode {} ({})",
                robot_mode_name(s.robot_mode),
                s.robot_mode
            ));
        }
        let status_ok = matches!(
            ProgramStatus::from_i32(s.program_status),
            Some(ProgramStatus::Running | ProgramStatus::Moving)
        );
        if sh.program_expected && (s.runtime_state != RUNTIME_PLAYING || !status_ok) {
            return Some(format!(
                "control program not running (runtime {}, program status {})",
                runtime_state_name(s.runtime_state),
                s.program_status
            ));
        }
        None
    }

    /// One writer cycle.
    fn tick(&self) {
        let now = Instant::now();
        let mut sh = lock(&self.shared);
        if sh.fault.is_none()
            && let Some(reason) = self.health(&sh, now)
        {
            self.trip(&mut sh, reason);
        }
        if sh.fault.is_none() {
            self.advance_motion(&mut sh);
        }
        sh.heartbeat = sh.heartbeat.wrapping_add(1);
        self.send(&mut sh);
    }

    fn advance_motion(&self, sh: &mut Shared) {
        // Each servo target lies this far ahead on the controller's clock and is given as
        // long to reach: a command that arrives a period late (host or network jitter, a
        // controller cycle that does not divide the period) still finds the arm moving
        // toward the previous one, instead of stopped on it and then jumping.
        let period_s = self.cfg.command_period.as_secs_f64();
        let lead_s = SERVO_LEAD_PERIODS * period_s;
        let Some(m) = sh.motions.running() else {
            return;
        };
        let Some(now_s) = sh.controller_now_s() else {
            return;
        };
        let t = (now_s - m.start).max(0.0);
        let duration = m.trajectory.duration_s();
        let Some(target) = m.trajectory.sample_positions(t + lead_s) else {
            return;
        };
        let mut status = MotionStatus::Running {
            progress: if duration > 0.0 {
                (t / duration).min(1.0)
            } else {
                1.0
            },
        };
        if t >= duration {
            let err = sh.state.as_ref().map_or(f64::INFINITY, |s| {
                s.actual_q
                    .iter()
                    .zip(&target)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            });
            if err <= self.cfg.settle_tolerance_rad {
                status = MotionStatus::Succeeded;
            } else if t > duration + self.cfg.settle_timeout.as_secs_f64() {
                status = MotionStatus::Faulted {
                    reason: format!(
                        "{}: did not settle: {err:.2e} rad from the target after {:.2} s",
                        self.cfg.name,
                        t - duration
                    ),
                };
            }
        }
        let terminal = status.is_terminal();
        let faulted = matches!(status, MotionStatus::Faulted { .. });
        if let Some(m) = sh.motions.running_mut() {
            m.status = status;
        }
        if faulted {
            Self::new_command(sh, Command::Stopj);
        } else if !terminal {
            // A writer tick without a new controller time (a late packet) re-sends the
            // packet as it was: a fresh command for the same target would restart its
            // `servoj` time and slow the arm.
            if sh.servo_at_s != Some(now_s) {
                sh.servo_at_s = Some(now_s);
                for (c, q) in sh.q_cmd.iter_mut().zip(&target) {
                    *c = *q;
                }
                sh.time_s = lead_s;
                Self::new_command(sh, Command::Servoj);
            }
        } else {
            sh.cmd = Command::Idle;
        }
    }

    fn reader_loop(self: Arc<Self>, mut stream: TcpStream, recipe: Recipe) {
        let what = format!("{} rtde {}", self.cfg.name, self.cfg.rtde);
        let mut reader = PacketReader::new();
        while !self.stop.load(Ordering::Relaxed) {
            let result = (|| -> Result<()> {
                while let Some(p) = reader.next_packet()? {
                    if p.kind == DATA_PACKAGE && p.payload.first() == Some(&recipe.id) {
                        let v = recipe.decode_data(&p.payload)?;
                        let s = RobotState::from_values(&recipe, &v)?;
                        if !s.is_finite() {
                            return Err(UrError::Protocol("non-finite joint state".into()));
                        }
                        let mut sh = lock(&self.shared);
                        if sh.controller_now_s() != Some(s.timestamp_s) {
                            sh.clock_count += 1;
                            self.new_time.notify_all();
                        }
                        sh.state = Some(s);
                        sh.last_rx = Instant::now();
                    }
                }
                reader.fill(&mut stream, &what).map(|_| ())
            })();
            if let Err(e) = result {
                if !self.stop.load(Ordering::Relaxed) {
                    let mut sh = lock(&self.shared);
                    self.trip(&mut sh, format!("state stream lost: {e}"));
                }
                return;
            }
        }
    }

    /// Ticks once per new controller time, as soon as its state packet arrives (a servo
    /// target computed at the start of the controller's cycle, not some way into it), and at
    /// least every `command_period` (heartbeat and health checks while packets are late).
    fn writer_loop(self: Arc<Self>) {
        let mut seen = lock(&self.shared).clock_count;
        let mut next = Instant::now();
        while !self.stop.load(Ordering::Relaxed) {
            self.tick();
            next += self.cfg.command_period;
            let now = Instant::now();
            if next <= now {
                next = now;
                continue;
            }
            let sh = lock(&self.shared);
            let (sh, _) = self
                .new_time
                .wait_timeout_while(sh, next - now, |sh| sh.clock_count == seen)
                .unwrap_or_else(|e| e.into_inner());
            if sh.clock_count != seen {
                seen = sh.clock_count;
                next = Instant::now();
            }
        }
    }
}

/// One connected UR arm running Carina's control program. Implements [`Arm`].
pub struct UrRobot {
    inner: Arc<Inner>,
    threads: Vec<JoinHandle<()>>,
    shutdown_handle: TcpStream,
    controller_version: ControllerVersion,
}

impl UrRobot {
    /// Connects (dashboard checks, RTDE recipes, command stream) and starts the control
    /// program. Fails with a clear error if the robot is not running normally, a recipe field
    /// is refused, or the program does not start.
    pub fn connect(cfg: LinkConfig) -> Result<Self> {
        cfg.limits.validate()?;
        if cfg.limits.dof() != 6 {
            return Err(UrError::Hal(HalError::InvalidCommand(format!(
                "{}: UR arms have 6 joints, limits list {}",
                cfg.name,
                cfg.limits.dof()
            ))));
        }
        let mut db = DashboardClient::connect(cfg.dashboard, cfg.io_timeout)?;
        let mode = db.robot_mode()?;
        if mode != "RUNNING" {
            return Err(UrError::Fault(format!(
                "{}: robot mode {mode}: power on and release the brakes first",
                cfg.name
            )));
        }
        let safety = db.safety_status()?;
        if safety != "NORMAL" {
            return Err(UrError::Fault(format!(
                "{}: safety status {safety}: clear it on the pendant or dashboard first",
                cfg.name
            )));
        }
        let mut rtde = RtdeClient::connect(cfg.rtde, cfg.io_timeout)?;
        rtde.negotiate_protocol_version()?;
        let controller_version = rtde.controller_version()?;
        let recipe_out = rtde.setup_outputs(state::OUTPUT_FIELDS, cfg.frequency_hz)?;
        let names = state::input_fields();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let recipe_in = rtde.setup_inputs(&names)?;
        rtde.start()?;
        let first = rtde.receive(&recipe_out)?;
        let first = RobotState::from_values(&recipe_out, &first)?;
        let writer = rtde.try_clone_stream()?;
        let reader = rtde.try_clone_stream()?;
        let shutdown_handle = rtde.try_clone_stream()?;
        reader
            .set_read_timeout(Some(Duration::from_millis(20)))
            .map_err(|e| UrError::io("rtde: socket options", e))?;
        let mut mask = [0u8; 2];
        for o in &cfg.owned_outputs {
            mask[bank(o)] |= 1 << o.index;
        }
        let inner = Arc::new(Inner {
            recipe_in,
            shared: Mutex::new(Shared {
                q_cmd: first.actual_q,
                servo_at_s: None,
                clock_count: 0,
                state: Some(first),
                last_rx: Instant::now(),
                fault: None,
                program_expected: false,
                motions: MotionTracker::new(),
                seq: 0,
                cmd: Command::Idle,
                time_s: 0.0,
                heartbeat: 0,
                out: [0, 0],
                mask,
                writer,
                writer_dead: false,
            }),
            new_time: Condvar::new(),
            stop: AtomicBool::new(false),
            cfg,
        });
        let r = Arc::clone(&inner);
        let recipe = recipe_out.clone();
        let w = Arc::clone(&inner);
        let threads = vec![
            std::thread::spawn(move || r.reader_loop(reader, recipe)),
            std::thread::spawn(move || w.writer_loop()),
        ];
        let robot = UrRobot {
            inner,
            threads,
            shutdown_handle,
            controller_version,
        };
        robot.start_program()?;
        drop(rtde);
        Ok(robot)
    }

    fn start_program(&self) -> Result<()> {
        let cfg = &self.inner.cfg;
        let program = script::control_program(&ProgramParams {
            watchdog: cfg.watchdog,
            cautery: cfg.cautery,
        });
        script::upload(cfg.script, &program, cfg.io_timeout)?;
        let deadline = Instant::now() + cfg.io_timeout;
        loop {
            {
                let mut sh = lock(&self.inner.shared);
                if let Some(f) = &sh.fault {
                    return Err(UrError::Fault(f.clone()));
                }
                if let Some(s) = &sh.state
                    && s.runtime_state == RUNTIME_PLAYING
                    && s.program_version == script::PROTOCOL
                    && s.program_status == ProgramStatus::Running as i32
                {
                    sh.program_expected = true;
                    return Ok(());
                }
                if Instant::now() > deadline {
                    let (rt, st) = sh
                        .state
                        .as_ref()
                        .map_or((0, 0), |s| (s.runtime_state, s.program_status));
                    return Err(UrError::Refused(format!(
                        "{}: control program did not start within {:?} (runtime {}, program status {st})",
                        cfg.name,
                        cfg.io_timeout,
                        runtime_state_name(rt)
                    )));
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// The controller version read at connect.
    pub fn controller_version(&self) -> ControllerVersion {
        self.controller_version
    }

    /// The newest state sample.
    pub fn state(&self) -> Option<RobotState> {
        lock(&self.inner.shared).state.clone()
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<String> {
        lock(&self.inner.shared).fault.clone()
    }

    /// Latches a fault from outside (e.g. a supervisor abort): outputs low, stopj.
    pub fn trip(&self, reason: &str) {
        let mut sh = lock(&self.inner.shared);
        self.inner.trip(&mut sh, reason.to_string());
    }

    /// Sets a host-owned digital output and waits until the controller reports it.
    /// Switching on is refused after a fault; switching off always goes out.
    pub fn set_output(&self, output: DigitalOutput, on: bool) -> Result<()> {
        let cfg = &self.inner.cfg;
        if !cfg.owned_outputs.contains(&output) {
            return Err(UrError::Refused(format!(
                "{}: output {}:{} is not owned by this link",
                cfg.name,
                output.kind_name(),
                output.index
            )));
        }
        {
            let mut sh = lock(&self.inner.shared);
            if on && let Some(f) = &sh.fault {
                return Err(UrError::Fault(f.clone()));
            }
            let b = bank(&output);
            if on {
                sh.out[b] |= 1 << output.index;
            } else {
                sh.out[b] &= !(1 << output.index);
            }
            self.inner.send(&mut sh);
        }
        let deadline = Instant::now() + cfg.io_timeout;
        loop {
            {
                let sh = lock(&self.inner.shared);
                if let Some(s) = &sh.state {
                    let bit = (s.digital_outputs >> output.bit()) & 1 == 1;
                    if bit == on {
                        return Ok(());
                    }
                }
                if on && let Some(f) = &sh.fault {
                    return Err(UrError::Fault(f.clone()));
                }
            }
            if Instant::now() > deadline {
                return Err(UrError::Timeout(format!(
                    "{}: output {}:{} not reported {} within {:?}",
                    cfg.name,
                    output.kind_name(),
                    output.index,
                    if on { "on" } else { "off" },
                    cfg.io_timeout
                )));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Whether the controller reports the output on (newest state).
    pub fn output_is_on(&self, output: DigitalOutput) -> bool {
        lock(&self.inner.shared)
            .state
            .as_ref()
            .is_some_and(|s| (s.digital_outputs >> output.bit()) & 1 == 1)
    }
}

impl Drop for UrRobot {
    fn drop(&mut self) {
        {
            let mut sh = lock(&self.inner.shared);
            sh.out = [0, 0];
            Inner::new_command(&mut sh, Command::Exit);
            self.inner.send(&mut sh);
        }
        self.inner.stop.store(true, Ordering::Relaxed);
        let _ = self.shutdown_handle.shutdown(std::net::Shutdown::Both);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Arm for UrRobot {
    fn name(&self) -> &str {
        &self.inner.cfg.name
    }

    fn joint_limits(&self) -> JointLimits {
        self.inner.cfg.limits.clone()
    }

    fn joint_state(&self) -> carina_hal::Result<JointState> {
        let sh = lock(&self.inner.shared);
        let gap = Instant::now().saturating_duration_since(sh.last_rx);
        if gap > self.inner.cfg.state_timeout {
            return Err(HalError::Fault(sh.fault.clone().unwrap_or_else(|| {
                format!(
                    "{}: no fresh state ({} ms old)",
                    self.inner.cfg.name,
                    gap.as_millis()
                )
            })));
        }
        let s = sh
            .state
            .as_ref()
            .ok_or_else(|| HalError::Backend(format!("{}: no state yet", self.inner.cfg.name)))?;
        Ok(JointState {
            positions_rad: s.actual_q.to_vec(),
            velocities_rad_per_s: s.actual_qd.to_vec(),
            timestamp_s: s.timestamp_s,
        })
    }

    fn send_trajectory(&self, trajectory: &Trajectory) -> carina_hal::Result<MotionId> {
        let cfg = &self.inner.cfg;
        trajectory.validate(cfg.limits.dof())?;
        let mut sh = lock(&self.inner.shared);
        if let Some(f) = &sh.fault {
            return Err(HalError::Fault(f.clone()));
        }
        let (q, now_s) = sh
            .state
            .as_ref()
            .map(|s| (s.actual_q, s.timestamp_s))
            .ok_or_else(|| HalError::Backend(format!("{}: no state yet", cfg.name)))?;
        check_start(&cfg.limits, trajectory, &q, cfg.start_tolerance_rad)?;
        sh.servo_at_s = None;
        Ok(sh.motions.start(trajectory.clone(), now_s))
    }

    fn motion_status(&self, id: MotionId) -> carina_hal::Result<MotionStatus> {
        lock(&self.inner.shared).motions.arm_status(id)
    }

    fn stop(&self) -> carina_hal::Result<()> {
        let mut sh = lock(&self.inner.shared);
        sh.motions.end(MotionStatus::Stopped);
        Inner::new_command(&mut sh, Command::Stopj);
        self.inner.send(&mut sh);
        if sh.writer_dead {
            return Err(HalError::Fault(sh.fault.clone().unwrap_or_else(|| {
                format!("{}: command stream lost", self.inner.cfg.name)
            })));
        }
        Ok(())
    }
}
