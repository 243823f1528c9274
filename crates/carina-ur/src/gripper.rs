//! A gripper stage moved by an external program (a motorised stage's command-line tool, or
//! the rehearsal's twin): [`CommandGripper`].

use crate::command::{self, CommandFailure};
use carina_hal::checks::check_retraction;
use carina_hal::{Gripper, HalError, Result};
use std::sync::Mutex;
use std::time::Duration;

/// A gripper whose every retraction runs `command` with `{retraction_m}` replaced by the
/// stage's new position (m from the initial grip); the command exits 0 once the stage stands
/// there. A failure or a command running past `timeout` is a fault, and the position the
/// host believes is left where it was.
pub struct CommandGripper {
    command: Vec<String>,
    max_retraction_m: f64,
    timeout: Duration,
    retraction_m: Mutex<f64>,
}

impl CommandGripper {
    /// A stage with travel `[0, max_retraction_m]`, starting at 0.
    pub fn new(command: Vec<String>, max_retraction_m: f64, timeout: Duration) -> Self {
        Self {
            command,
            max_retraction_m,
            timeout,
            retraction_m: Mutex::new(0.0),
        }
    }
}

impl Gripper for CommandGripper {
    fn retract_m(&self, distance_m: f64) -> Result<()> {
        let mut r = self.retraction_m.lock().unwrap_or_else(|e| e.into_inner());
        let next = check_retraction(*r, distance_m, self.max_retraction_m)?;
        let prog = self.command.first().map_or("", String::as_str);
        command::run(
            &self.command,
            &[("retraction_m", &format!("{next:?}"))],
            self.timeout,
        )
        .map_err(|f| match f {
            CommandFailure::TimedOut => HalError::Timeout(format!(
                "gripper command `{prog}` moving the stage to {:.2} mm ran past {:?}",
                next * 1e3,
                self.timeout
            )),
            f => HalError::Fault(format!(
                "gripper command `{prog}` moving the stage to {:.2} mm {f}",
                next * 1e3
            )),
        })?;
        *r = next;
        Ok(())
    }

    fn retraction_m(&self) -> Result<f64> {
        Ok(*self.retraction_m.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage(script: &str) -> (CommandGripper, tempfile::TempDir) {
        let d = tempfile::tempdir().unwrap();
        let log = d.path().join("log");
        let argv = [
            "sh",
            "-c",
            &format!("{script}; echo \"$1\" >> '{}'", log.display()),
            "stage",
            "{retraction_m}",
        ];
        let g = CommandGripper::new(
            argv.iter().map(|s| s.to_string()).collect(),
            0.01,
            Duration::from_secs(5),
        );
        (g, d)
    }

    #[test]
    fn each_retraction_runs_the_command_with_the_new_position() {
        let (g, d) = stage("true");
        g.retract_m(0.003).unwrap();
        g.retract_m(0.003).unwrap();
        g.retract_m(-0.001).unwrap();
        assert!((g.retraction_m().unwrap() - 0.005).abs() < 1e-12);
        let log = std::fs::read_to_string(d.path().join("log")).unwrap();
        let v: Vec<f64> = log.lines().map(|l| l.parse().unwrap()).collect();
        assert_eq!(v.len(), 3);
        assert!(
            (v[0] - 0.003).abs() < 1e-12 && (v[2] - 0.005).abs() < 1e-12,
            "{v:?}"
        );
        // Past the travel: refused before anything runs.
        assert!(g.retract_m(0.01).is_err());
        assert_eq!(std::fs::read_to_string(d.path().join("log")).unwrap(), log);
    }

    #[test]
    fn a_failing_command_is_a_fault_and_the_position_stays() {
        let (g, _d) = stage("echo 'stage jammed' >&2; exit 2");
        match g.retract_m(0.003) {
            Err(HalError::Fault(m)) => assert!(m.contains("stage jammed"), "{m}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(g.retraction_m().unwrap(), 0.0);
        let slow = CommandGripper::new(
            vec!["sleep".into(), "5".into()],
            0.01,
            Duration::from_millis(100),
        );
        assert!(matches!(slow.retract_m(0.001), Err(HalError::Timeout(_))));
        assert_eq!(slow.retraction_m().unwrap(), 0.0);
    }
}
