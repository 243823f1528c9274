//! The fake controller's robot: a kinematic model integrating servo targets under joint
//! velocity limits, the digital outputs, the safety state, and an interpreter of Carina's
//! control-program register protocol (not of URScript in general).

use crate::digital_out::{DigitalOutput, OutputKind};
use crate::script::{self, Command, ProgramParams, ProgramStatus};
use carina_core::{ForwardKinematics, UrPose};
use std::sync::Arc;

/// Safety mode values the fake produces.
pub const SAFETY_NORMAL: i32 = 1;
/// Protective stop.
pub const SAFETY_PROTECTIVE_STOP: i32 = 3;
/// Safeguard stop.
pub const SAFETY_SAFEGUARD_STOP: i32 = 5;

/// The program as the fake runs it.
#[derive(Debug, Clone)]
pub struct ProgramRun {
    /// Parameters from its header.
    pub params: ProgramParams,
    last_hb: i32,
    quiet_s: f64,
    last_seq: i32,
    movej: Option<MoveJ>,
}

#[derive(Debug, Clone)]
struct MoveJ {
    seq: i32,
    q0: [f64; 6],
    q1: [f64; 6],
    duration_s: f64,
    elapsed_s: f64,
}

/// The measured state of the robot a controller drives, when it is not the controller's own
/// kinematic model (the rehearsal's simulated arm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Joint positions (rad).
    pub q: [f64; 6],
    /// Joint velocities (rad/s).
    pub qd: [f64; 6],
}

/// The whole simulated controller state.
pub struct ControllerModel {
    /// Joint positions (rad).
    pub q: [f64; 6],
    /// Joint velocities (rad/s).
    pub qd: [f64; 6],
    /// Controller time (s).
    pub t_s: f64,
    /// Joint speed limits (rad/s).
    pub max_qd: [f64; 6],
    /// Forward kinematics for `actual_TCP_pose` (zeros without one).
    pub kinematics: Option<Arc<dyn ForwardKinematics>>,
    /// The measured joints of a plant the controller drives (a simulated robot, see
    /// [`ControllerModel::actual_q`]); `None`: the commanded joints are the measured ones.
    pub plant: Option<PlantState>,
    /// The tool offset reported as `tcp_offset` (`flange_from_tcp` of `kinematics`).
    pub tcp_offset: UrPose,
    /// Input int registers.
    pub in_int: [i32; 48],
    /// Input double registers.
    pub in_double: [f64; 48],
    /// Output int registers.
    pub out_int: [i32; 48],
    /// Output double registers.
    pub out_double: [f64; 48],
    /// Digital outputs: standard bits 0–7, configurable 8–15.
    pub digital_out: u16,
    /// Safety mode.
    pub safety_mode: i32,
    /// Robot mode (7 running).
    pub robot_mode: i32,
    /// Runtime state (1 stopped, 2 playing, 4 paused).
    pub runtime_state: u32,
    /// The last accepted program text and parameters.
    pub loaded: Option<(String, ProgramParams)>,
    /// The running program.
    pub program: Option<ProgramRun>,
    /// Servo target and the time left to reach it.
    servo: Option<([f64; 6], f64)>,
    /// Active deceleration (rad/s²).
    decel: Option<f64>,
    /// Log of notable events (refused programs, watchdog trips), oldest first.
    pub log: Vec<String>,
    /// Number of watchdog trips.
    pub watchdog_trips: u32,
}

impl ControllerModel {
    /// A robot at rest at `q`.
    pub fn new(
        q: [f64; 6],
        max_qd: [f64; 6],
        kinematics: Option<Arc<dyn ForwardKinematics>>,
    ) -> Self {
        Self {
            q,
            qd: [0.0; 6],
            t_s: 0.0,
            max_qd,
            kinematics,
            tcp_offset: UrPose([0.0; 6]),
            plant: None,
            in_int: [0; 48],
            in_double: [0.0; 48],
            out_int: [0; 48],
            out_double: [0.0; 48],
            digital_out: 0,
            safety_mode: SAFETY_NORMAL,
            robot_mode: 7,
            runtime_state: 1,
            loaded: None,
            program: None,
            servo: None,
            decel: None,
            log: Vec::new(),
            watchdog_trips: 0,
        }
    }

    /// Measured joint positions (rad): the plant's when one is attached, else the commanded.
    pub fn actual_q(&self) -> [f64; 6] {
        self.plant.map_or(self.q, |p| p.q)
    }

    /// Measured joint velocities (rad/s), as [`ControllerModel::actual_q`].
    pub fn actual_qd(&self) -> [f64; 6] {
        self.plant.map_or(self.qd, |p| p.qd)
    }

    /// Tool pose in the base frame (UR convention), of the measured joints.
    pub fn tcp_pose(&self) -> UrPose {
        match &self.kinematics {
            Some(k) => UrPose::from_isometry(&k.base_from_tcp(&self.actual_q())),
            None => UrPose([0.0; 6]),
        }
    }

    fn note(&mut self, msg: String) {
        if self.log.len() >= 256 {
            self.log.remove(0);
        }
        self.log.push(msg);
    }

    /// Handles a program received on the script port: Carina's program starts, anything else
    /// is refused (logged, not run).
    pub fn receive_program(&mut self, text: &str) -> bool {
        let Some((version, params)) = ProgramParams::parse(text) else {
            self.note("refused a program that is not a carina-ur control program".into());
            return false;
        };
        if version != script::PROTOCOL {
            self.note(format!("refused carina-ur program version {version}"));
            return false;
        }
        self.loaded = Some((text.to_string(), params));
        self.play()
    }

    /// Starts (or restarts) the loaded program; false if none or the robot cannot run.
    pub fn play(&mut self) -> bool {
        let Some((_, params)) = self.loaded.clone() else {
            return false;
        };
        if self.safety_mode != SAFETY_NORMAL || self.robot_mode != 7 {
            return false;
        }
        if self.runtime_state == 4
            && let Some(p) = self.program.as_mut()
        {
            // Resume a paused program.
            p.quiet_s = 0.0;
            p.last_hb = self.in_int[script::IN_HEARTBEAT as usize];
            self.runtime_state = 2;
            return true;
        }
        self.program = Some(ProgramRun {
            params,
            last_hb: self.in_int[script::IN_HEARTBEAT as usize],
            quiet_s: 0.0,
            last_seq: self.in_int[script::IN_SEQ as usize],
            movej: None,
        });
        self.out_int[script::OUT_VERSION as usize] = script::PROTOCOL;
        self.out_int[script::OUT_STATUS as usize] = ProgramStatus::Running as i32;
        self.runtime_state = 2;
        self.servo = None;
        true
    }

    /// Stops the program (dashboard `stop`): motion decelerates; outputs keep their state.
    pub fn stop_program(&mut self) {
        self.program = None;
        self.runtime_state = 1;
        self.servo = None;
        self.decel = Some(4.0);
    }

    /// Raises a protective (or safeguard) stop: motion halts at once, the program pauses.
    pub fn safety_stop(&mut self, mode: i32) {
        self.safety_mode = mode;
        self.qd = [0.0; 6];
        self.servo = None;
        self.decel = None;
        if let Some(p) = self.program.as_mut() {
            p.movej = None;
        }
        if self.program.is_some() {
            self.runtime_state = 4;
        }
    }

    /// Applies a digital output write from RTDE.
    pub fn write_outputs(&mut self, kind: OutputKind, mask: u8, value: u8) {
        let shift = match kind {
            OutputKind::Standard => 0,
            OutputKind::Configurable => 8,
        };
        let m = u16::from(mask) << shift;
        self.digital_out = (self.digital_out & !m) | ((u16::from(value) << shift) & m);
    }

    fn set_output(&mut self, o: DigitalOutput, on: bool) {
        let bit = 1u16 << o.bit();
        if on {
            self.digital_out |= bit;
        } else {
            self.digital_out &= !bit;
        }
    }

    fn end_program(&mut self, status: ProgramStatus) {
        if let Some(p) = self.program.take() {
            // stopj(4.0); set the cautery output low; report why.
            self.decel = Some(script::STOP_DECEL_RAD_PER_S2);
            self.servo = None;
            self.set_output(p.params.cautery, false);
            self.out_int[script::OUT_STATUS as usize] = status as i32;
            self.runtime_state = 1;
        }
    }

    fn target_q(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.in_double[script::IN_Q[i] as usize])
    }

    /// One controller step of `dt_s`.
    pub fn step(&mut self, dt_s: f64) {
        self.t_s += dt_s;
        if self.runtime_state == 2 && self.safety_mode == SAFETY_NORMAL {
            self.run_program(dt_s);
        }
        self.integrate(dt_s);
    }

    fn run_program(&mut self, dt_s: f64) {
        let hb = self.in_int[script::IN_HEARTBEAT as usize];
        let seq = self.in_int[script::IN_SEQ as usize];
        let cmd = Command::from_i32(self.in_int[script::IN_CMD as usize]);
        let target = self.target_q();
        let t = f64::from(self.in_int[script::IN_TIME_US as usize]) * 1e-6;
        let Some(p) = self.program.as_mut() else {
            return;
        };
        // Watchdog thread.
        if hb != p.last_hb {
            p.last_hb = hb;
            p.quiet_s = 0.0;
        } else {
            p.quiet_s += dt_s;
        }
        if p.quiet_s > p.params.watchdog.as_secs_f64() {
            let ms = p.quiet_s * 1e3;
            self.watchdog_trips += 1;
            self.note(format!(
                "watchdog: no heartbeat for {ms:.0} ms; stopj, cautery off, program ended"
            ));
            self.end_program(ProgramStatus::WatchdogStopped);
            return;
        }
        // A movej in progress continues while the sequence number is unchanged.
        if let Some(m) = p.movej.as_mut() {
            if seq == m.seq {
                m.elapsed_s += dt_s;
                let a = (m.elapsed_s / m.duration_s).min(1.0);
                let q: [f64; 6] = std::array::from_fn(|i| m.q0[i] + a * (m.q1[i] - m.q0[i]));
                let done = a >= 1.0;
                let mseq = m.seq;
                if done {
                    p.movej = None;
                    self.out_int[script::OUT_DONE as usize] = mseq;
                    self.out_int[script::OUT_STATUS as usize] = ProgramStatus::Running as i32;
                }
                self.servo = Some((q, dt_s));
                return;
            }
            let mseq = m.seq;
            p.movej = None;
            self.out_int[script::OUT_DONE as usize] = mseq;
            self.out_int[script::OUT_STATUS as usize] = ProgramStatus::Running as i32;
        }
        let Some(p) = self.program.as_mut() else {
            return;
        };
        if seq == p.last_seq {
            return;
        }
        p.last_seq = seq;
        match cmd {
            Some(Command::Servoj) if target.iter().all(|v| v.is_finite()) => {
                self.out_int[script::OUT_ACK as usize] = seq;
                self.decel = None;
                self.servo = Some((target, t.max(dt_s)));
            }
            Some(Command::Movej) if !(t > 0.0) => {
                // `n = ceil(t / steptime)` is 0 in the program: acknowledged, nothing moves.
                self.out_int[script::OUT_ACK as usize] = seq;
                self.out_int[script::OUT_DONE as usize] = seq;
            }
            Some(Command::Movej) if target.iter().all(|v| v.is_finite()) => {
                self.out_int[script::OUT_ACK as usize] = seq;
                self.out_int[script::OUT_STATUS as usize] = ProgramStatus::Moving as i32;
                self.decel = None;
                let q0 = self.q;
                if let Some(p) = self.program.as_mut() {
                    p.movej = Some(MoveJ {
                        seq,
                        q0,
                        q1: target,
                        duration_s: t.max(dt_s),
                        elapsed_s: 0.0,
                    });
                }
            }
            Some(Command::Stopj) => {
                self.out_int[script::OUT_ACK as usize] = seq;
                self.servo = None;
                self.decel = Some(script::STOP_DECEL_RAD_PER_S2);
            }
            Some(Command::Exit) => {
                self.out_int[script::OUT_ACK as usize] = seq;
                self.note("program exited on the host's request".into());
                self.end_program(ProgramStatus::Exited);
            }
            _ => {}
        }
    }

    fn integrate(&mut self, dt_s: f64) {
        if self.safety_mode != SAFETY_NORMAL {
            self.qd = [0.0; 6];
            return;
        }
        if let Some((target, remaining)) = self.servo {
            let horizon = remaining.max(dt_s);
            for (i, t) in target.iter().enumerate() {
                let v = ((t - self.q[i]) / horizon).clamp(-self.max_qd[i], self.max_qd[i]);
                self.qd[i] = v;
                self.q[i] += v * dt_s;
            }
            let left = remaining - dt_s;
            self.servo = if left > 0.0 {
                Some((target, left))
            } else {
                Some((target, 0.0))
            };
        } else if let Some(a) = self.decel {
            let mut moving = false;
            for i in 0..6 {
                let v = self.qd[i];
                let dv = a * dt_s;
                let nv = if v.abs() <= dv {
                    0.0
                } else {
                    v - dv * v.signum()
                };
                self.q[i] += 0.5 * (v + nv) * dt_s;
                self.qd[i] = nv;
                moving |= nv != 0.0;
            }
            if !moving {
                self.decel = None;
            }
        } else {
            self.qd = [0.0; 6];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::digital_out::OutputKind;
    use std::time::Duration;

    fn program() -> String {
        script::control_program(&ProgramParams {
            watchdog: Duration::from_millis(100),
            cautery: DigitalOutput {
                kind: OutputKind::Standard,
                index: 2,
            },
        })
    }

    #[test]
    fn servo_targets_are_tracked_under_the_velocity_limit() {
        let mut s = ControllerModel::new([0.0; 6], [1.0; 6], None);
        assert!(s.receive_program(&program()));
        s.in_double[script::IN_Q[0] as usize] = 10.0;
        s.in_int[script::IN_CMD as usize] = Command::Servoj as i32;
        s.in_int[script::IN_TIME_US as usize] = 8000;
        s.in_int[script::IN_SEQ as usize] = 1;
        for k in 0..50 {
            s.in_int[script::IN_HEARTBEAT as usize] = k;
            s.step(0.002);
        }
        // 50 steps of 2 ms at 1 rad/s.
        assert!((s.q[0] - 0.1).abs() < 1e-9, "{}", s.q[0]);
        assert_eq!(s.out_int[script::OUT_ACK as usize], 1);
    }

    #[test]
    fn watchdog_ends_the_program_and_switches_the_cautery_off() {
        let mut s = ControllerModel::new([0.0; 6], [1.0; 6], None);
        assert!(s.receive_program(&program()));
        s.write_outputs(OutputKind::Standard, 0b100, 0b100);
        for _ in 0..49 {
            s.step(0.002);
        }
        assert_eq!(s.runtime_state, 2, "still within 100 ms");
        for _ in 0..3 {
            s.step(0.002);
        }
        assert_eq!(s.runtime_state, 1);
        assert_eq!(s.digital_out & 0b100, 0);
        assert_eq!(
            s.out_int[script::OUT_STATUS as usize],
            ProgramStatus::WatchdogStopped as i32
        );
    }

    #[test]
    fn foreign_programs_and_other_versions_are_refused() {
        let mut s = ControllerModel::new([0.0; 6], [1.0; 6], None);
        assert!(!s.receive_program("def p():\n  movej([0,0,0,0,0,0])\nend\n"));
        assert!(!s.receive_program(&program().replacen(" v1", " v2", 1)));
        assert!(!s.play());
        assert_eq!(s.runtime_state, 1);
        s.safety_stop(SAFETY_PROTECTIVE_STOP);
        assert!(
            !s.receive_program(&program()),
            "no program starts in a protective stop"
        );
    }
}
