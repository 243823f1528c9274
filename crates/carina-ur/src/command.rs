//! External programs the cell runs: a camera's capture trigger, a gripper stage's mover.
//! Each is an argv whose arguments may hold `{name}` placeholders, run to completion within
//! a timeout; its standard error is kept for the message when it fails.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Why a command did not succeed.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandFailure {
    /// It could not be started (not found, not executable).
    Spawn(String),
    /// It exited unsuccessfully: the status and what it wrote to standard error.
    Failed(String),
    /// It ran past the timeout and was killed.
    TimedOut,
}

impl std::fmt::Display for CommandFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Spawn(e) => write!(f, "cannot run: {e}"),
            Self::Failed(e) => write!(f, "failed: {e}"),
            Self::TimedOut => write!(f, "ran past its timeout"),
        }
    }
}

/// Runs `argv` (program first) with each `{key}` in its arguments replaced by `value`, and
/// waits up to `timeout` for it to exit. An empty `argv` is a success that runs nothing.
pub fn run(
    argv: &[String],
    substitutions: &[(&str, &str)],
    timeout: Duration,
) -> Result<(), CommandFailure> {
    let Some((prog, args)) = argv.split_first() else {
        return Ok(());
    };
    let args = args.iter().map(|a| {
        substitutions
            .iter()
            .fold(a.clone(), |a, (k, v)| a.replace(&format!("{{{k}}}"), v))
    });
    let mut child = Command::new(prog)
        .args(args)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| CommandFailure::Spawn(e.to_string()))?;
    let deadline = Instant::now() + timeout;
    loop {
        match child.try_wait() {
            Ok(Some(st)) if st.success() => return Ok(()),
            Ok(Some(st)) => {
                let mut err = String::new();
                if let Some(mut s) = child.stderr.take() {
                    let _ = s.read_to_string(&mut err);
                }
                let err = err.trim();
                return Err(CommandFailure::Failed(if err.is_empty() {
                    st.to_string()
                } else {
                    format!("{st}: {err}")
                }));
            }
            Ok(None) if Instant::now() > deadline => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(CommandFailure::TimedOut);
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => return Err(CommandFailure::Failed(e.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &str) -> Vec<String> {
        ["sh", "-c", script, "sh", "{x}"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    #[test]
    fn placeholders_are_replaced_and_failures_say_why() {
        let t = Duration::from_secs(5);
        assert_eq!(
            run(&sh("test \"$1\" = 0.003"), &[("x", "0.003")], t),
            Ok(())
        );
        match run(&sh("echo stuck >&2; exit 3"), &[("x", "1")], t) {
            Err(CommandFailure::Failed(m)) => {
                assert!(m.contains("stuck") && m.contains('3'), "{m}")
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            run(&sh("sleep 5"), &[], Duration::from_millis(100)),
            Err(CommandFailure::TimedOut)
        );
        assert!(matches!(
            run(&["/no/such/program".to_string()], &[], t),
            Err(CommandFailure::Spawn(_))
        ));
        assert_eq!(run(&[], &[], t), Ok(()));
    }
}
