//! Carina's URScript control program and its register protocol.
//!
//! The host uploads the program over the script port (30002/30003). It polls the input
//! registers every controller step and acknowledges in output registers. The layout fits the
//! registers that generic RTDE tools can write (`ur_rtde`'s IO interface writes int and
//! double registers 18–22), so an independent client can drive it (joints 0–4; joint 5's
//! target lives in double register 23).
//!
//! | register | meaning |
//! |---|---|
//! | `input_int_register_18` | command sequence number (host increments per command) |
//! | `input_int_register_19` | command: 0 idle, 1 servoj, 2 movej, 3 stopj, 4 exit |
//! | `input_int_register_20` | heartbeat: must change within the watchdog period |
//! | `input_int_register_21` | servoj time / movej duration (µs) |
//! | `input_double_register_18..23` | joint target q0..q5 (rad) |
//! | `output_int_register_12` | last accepted sequence number |
//! | `output_int_register_13` | program status (see [`ProgramStatus`]) |
//! | `output_int_register_14` | protocol version ([`PROTOCOL`]) |
//! | `output_int_register_15` | last completed movej sequence number |
//!
//! **Watchdog.** If the heartbeat does not change within the watchdog period, or the host
//! sends `exit`, the program calls `stopj`, switches the cautery output low, reports the
//! reason in `output_int_register_13` and ends.

use crate::digital_out::DigitalOutput;
use crate::{Result, UrError};
use std::io::Write;
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// The first line of every program Carina uploads; the fake controller refuses anything else.
pub const HEADER: &str = "# carina-ur control program";
/// Protocol version in the header and `output_int_register_14`.
pub const PROTOCOL: i32 = 1;

/// Input int register: sequence number.
pub const IN_SEQ: u32 = 18;
/// Input int register: command.
pub const IN_CMD: u32 = 19;
/// Input int register: heartbeat.
pub const IN_HEARTBEAT: u32 = 20;
/// Input int register: servoj time / movej duration (µs).
pub const IN_TIME_US: u32 = 21;
/// Input double registers: joint target.
pub const IN_Q: [u32; 6] = [18, 19, 20, 21, 22, 23];
/// Deceleration of `stopj` in the program (rad/s²).
pub const STOP_DECEL_RAD_PER_S2: f64 = 4.0;
/// Output int register: acknowledged sequence number.
pub const OUT_ACK: u32 = 12;
/// Output int register: program status.
pub const OUT_STATUS: u32 = 13;
/// Output int register: protocol version.
pub const OUT_VERSION: u32 = 14;
/// Output int register: completed movej sequence number.
pub const OUT_DONE: u32 = 15;

/// Commands in `input_int_register_19`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Command {
    /// Hold position.
    Idle = 0,
    /// Servo to the target within the given time (streamed by the host).
    Servoj = 1,
    /// Move to the target in joint space over the given duration.
    Movej = 2,
    /// Decelerate to rest.
    Stopj = 3,
    /// Stop and end the program.
    Exit = 4,
}

impl Command {
    /// From the register value.
    pub fn from_i32(v: i32) -> Option<Self> {
        [
            Command::Idle,
            Command::Servoj,
            Command::Movej,
            Command::Stopj,
            Command::Exit,
        ]
        .into_iter()
        .find(|c| *c as i32 == v)
    }
}

/// Values of `output_int_register_13`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum ProgramStatus {
    /// Not started (register still 0).
    NotStarted = 0,
    /// Running and polling commands.
    Running = 1,
    /// Executing a movej.
    Moving = 2,
    /// Ended by the watchdog (host went quiet); arm stopped, cautery off.
    WatchdogStopped = 3,
    /// Ended on the host's `exit`.
    Exited = 4,
}

impl ProgramStatus {
    /// From the register value.
    pub fn from_i32(v: i32) -> Option<Self> {
        [
            ProgramStatus::NotStarted,
            ProgramStatus::Running,
            ProgramStatus::Moving,
            ProgramStatus::WatchdogStopped,
            ProgramStatus::Exited,
        ]
        .into_iter()
        .find(|c| *c as i32 == v)
    }
}

/// Parameters baked into a program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgramParams {
    /// Heartbeat watchdog period.
    pub watchdog: Duration,
    /// The cautery's digital output.
    pub cautery: DigitalOutput,
}

impl ProgramParams {
    /// The machine-readable parameter line (second line of the program).
    pub fn param_line(&self) -> String {
        format!(
            "# carina-param watchdog_ms={} cautery={}:{}",
            self.watchdog.as_millis(),
            self.cautery.kind_name(),
            self.cautery.index
        )
    }

    /// Parses the header and parameter lines of a program; `None` if it is not Carina's.
    pub fn parse(program: &str) -> Option<(i32, ProgramParams)> {
        let mut lines = program.lines();
        let version: i32 = lines
            .next()?
            .strip_prefix(HEADER)?
            .trim()
            .strip_prefix('v')?
            .parse()
            .ok()?;
        let params = lines.next()?.strip_prefix("# carina-param ")?;
        let mut watchdog = None;
        let mut cautery = None;
        for kv in params.split_whitespace() {
            match kv.split_once('=')? {
                ("watchdog_ms", v) => watchdog = Some(Duration::from_millis(v.parse().ok()?)),
                ("cautery", v) => cautery = DigitalOutput::parse(v),
                _ => return None,
            }
        }
        Some((
            version,
            ProgramParams {
                watchdog: watchdog?,
                cautery: cautery?,
            },
        ))
    }
}

/// The URScript program text.
pub fn control_program(p: &ProgramParams) -> String {
    let wd_s = p.watchdog.as_secs_f64();
    let set_do = p.cautery.urscript_set(false);
    let q = IN_Q
        .iter()
        .map(|r| format!("read_input_float_register({r})"))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "{HEADER} v{PROTOCOL}
{params}
def carina_control():
  WATCHDOG_S = {wd_s}
  global quit = False
  global reason = 0
  global last_hb = read_input_integer_register({IN_HEARTBEAT})
  global quiet_s = 0.0
  def lerp6(a, b, s):
    return [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2]), a[3] + s * (b[3] - a[3]), a[4] + s * (b[4] - a[4]), a[5] + s * (b[5] - a[5])]
  end
  thread watchdog():
    while not quit:
      hb = read_input_integer_register({IN_HEARTBEAT})
      if hb != last_hb:
        last_hb = hb
        quiet_s = 0.0
      else:
        quiet_s = quiet_s + get_steptime()
      end
      if quiet_s > WATCHDOG_S:
        reason = {wd}
        quit = True
      end
      sync()
    end
  end
  write_output_integer_register({OUT_VERSION}, {PROTOCOL})
  write_output_integer_register({OUT_STATUS}, {running})
  wd = run watchdog()
  last_seq = read_input_integer_register({IN_SEQ})
  while not quit:
    seq = read_input_integer_register({IN_SEQ})
    cmd = read_input_integer_register({IN_CMD})
    q = [{q}]
    t = read_input_integer_register({IN_TIME_US}) / 1000000.0
    if cmd == {servoj} and seq != last_seq:
      write_output_integer_register({OUT_ACK}, seq)
      servoj(q, 0, 0, t, 0.1, 300)
    elif cmd == {movej} and seq != last_seq:
      write_output_integer_register({OUT_ACK}, seq)
      write_output_integer_register({OUT_STATUS}, {moving})
      q0 = get_actual_joint_positions()
      n = ceil(t / get_steptime())
      i = 1
      while i <= n and not quit and read_input_integer_register({IN_SEQ}) == seq:
        servoj(lerp6(q0, q, i / n), 0, 0, get_steptime(), 0.1, 300)
        i = i + 1
      end
      write_output_integer_register({OUT_DONE}, seq)
      write_output_integer_register({OUT_STATUS}, {running})
    elif cmd == {stopj} and seq != last_seq:
      write_output_integer_register({OUT_ACK}, seq)
      stopj({decel})
    elif cmd == {exit}:
      write_output_integer_register({OUT_ACK}, seq)
      reason = {exited}
      quit = True
    else:
      sync()
    end
    last_seq = seq
  end
  stopj({decel})
  {set_do}
  write_output_integer_register({OUT_STATUS}, reason)
  kill wd
end
carina_control()
",
        params = p.param_line(),
        decel = STOP_DECEL_RAD_PER_S2,
        wd = ProgramStatus::WatchdogStopped as i32,
        running = ProgramStatus::Running as i32,
        moving = ProgramStatus::Moving as i32,
        exited = ProgramStatus::Exited as i32,
        servoj = Command::Servoj as i32,
        movej = Command::Movej as i32,
        stopj = Command::Stopj as i32,
        exit = Command::Exit as i32,
    )
}

/// Sends a program over the script port (the controller runs it at once).
pub fn upload(addr: SocketAddr, program: &str, timeout: Duration) -> Result<()> {
    let what = format!("script port {addr}");
    let mut s = TcpStream::connect_timeout(&addr, timeout)
        .map_err(|e| UrError::io(format!("{what}: connect"), e))?;
    s.set_write_timeout(Some(timeout))
        .map_err(|e| UrError::io(format!("{what}: socket options"), e))?;
    s.write_all(program.as_bytes())
        .and_then(|()| s.flush())
        .map_err(|e| UrError::io(format!("{what}: send program"), e))?;
    let _ = s.shutdown(std::net::Shutdown::Write);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::digital_out::OutputKind;

    #[test]
    fn program_carries_its_parameters() {
        let p = ProgramParams {
            watchdog: Duration::from_millis(100),
            cautery: DigitalOutput {
                kind: OutputKind::Standard,
                index: 3,
            },
        };
        let text = control_program(&p);
        assert!(text.starts_with("# carina-ur control program v1\n"));
        assert!(text.contains("set_standard_digital_out(3, False)"));
        assert!(text.contains("WATCHDOG_S = 0.1"));
        assert_eq!(ProgramParams::parse(&text), Some((PROTOCOL, p)));
        assert_eq!(ProgramParams::parse("movej([0,0,0,0,0,0])\n"), None);
        assert_eq!(
            ProgramParams::parse(&text.replacen("carina-param", "x", 1)),
            None
        );
    }
}
