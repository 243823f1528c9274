//! The dashboard server client (TCP 29999): one line per request, one line per reply.

use crate::{Result, UrError};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// The greeting a dashboard server sends on connect.
pub const GREETING: &str = "Connected: Universal Robots Dashboard Server";

/// A connected dashboard session.
pub struct DashboardClient {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
    what: String,
}

/// Longest reply line accepted.
const MAX_LINE: u64 = 4096;

impl DashboardClient {
    /// Connects and checks the greeting; `timeout` bounds every read and write.
    pub fn connect(addr: SocketAddr, timeout: Duration) -> Result<Self> {
        let what = format!("dashboard {addr}");
        let s = TcpStream::connect_timeout(&addr, timeout)
            .map_err(|e| UrError::io(format!("{what}: connect"), e))?;
        s.set_read_timeout(Some(timeout))
            .and_then(|()| s.set_write_timeout(Some(timeout)))
            .map_err(|e| UrError::io(format!("{what}: socket options"), e))?;
        let writer = s
            .try_clone()
            .map_err(|e| UrError::io(format!("{what}: clone socket"), e))?;
        let mut c = Self {
            reader: BufReader::new(s),
            writer,
            what,
        };
        let greeting = c.read_line()?;
        if !greeting.starts_with(GREETING) {
            return Err(UrError::Protocol(format!(
                "{}: unexpected greeting `{greeting}`",
                c.what
            )));
        }
        Ok(c)
    }

    fn read_line(&mut self) -> Result<String> {
        let mut line = String::new();
        let n = (&mut self.reader)
            .take(MAX_LINE)
            .read_line(&mut line)
            .map_err(|e| UrError::io(format!("{}: read reply", self.what), e))?;
        if n == 0 {
            return Err(UrError::Protocol(format!(
                "{}: connection closed",
                self.what
            )));
        }
        if !line.ends_with('\n') {
            return Err(UrError::Protocol(format!(
                "{}: reply line longer than {MAX_LINE} bytes or cut off",
                self.what
            )));
        }
        Ok(line.trim_end().to_string())
    }

    /// Sends one command line and returns the reply line.
    pub fn command(&mut self, cmd: &str) -> Result<String> {
        if cmd.contains('\n') {
            return Err(UrError::Protocol(
                "dashboard command contains a newline".into(),
            ));
        }
        self.writer
            .write_all(format!("{cmd}\n").as_bytes())
            .and_then(|()| self.writer.flush())
            .map_err(|e| UrError::io(format!("{}: send `{cmd}`", self.what), e))?;
        self.read_line()
    }

    fn expect(&mut self, cmd: &str, ok_prefix: &str) -> Result<String> {
        let r = self.command(cmd)?;
        if r.starts_with(ok_prefix) {
            Ok(r)
        } else {
            Err(UrError::Refused(format!(
                "{}: `{cmd}` answered `{r}`",
                self.what
            )))
        }
    }

    /// `play`: starts the loaded program.
    pub fn play(&mut self) -> Result<()> {
        self.expect("play", "Starting program").map(|_| ())
    }

    /// `stop`: stops the running program.
    pub fn stop(&mut self) -> Result<()> {
        self.expect("stop", "Stopped").map(|_| ())
    }

    /// `robotmode`, e.g. `RUNNING`.
    pub fn robot_mode(&mut self) -> Result<String> {
        let r = self.expect("robotmode", "Robotmode: ")?;
        Ok(r["Robotmode: ".len()..].to_string())
    }

    /// `safetystatus`, e.g. `NORMAL`, `PROTECTIVE_STOP`.
    pub fn safety_status(&mut self) -> Result<String> {
        let r = self.expect("safetystatus", "Safetystatus: ")?;
        Ok(r["Safetystatus: ".len()..].to_string())
    }

    /// `unlock protective stop`.
    pub fn unlock_protective_stop(&mut self) -> Result<()> {
        self.expect("unlock protective stop", "Protective stop releasing")
            .map(|_| ())
    }

    /// `PolyscopeVersion`, e.g. `URSoftware 5.11.1.108318 (Mar 22 2021)`.
    pub fn polyscope_version(&mut self) -> Result<String> {
        self.expect("PolyscopeVersion", "URSoftware")
    }

    /// `running`: whether a program runs.
    pub fn running(&mut self) -> Result<bool> {
        let r = self.expect("running", "Program running: ")?;
        Ok(r.to_ascii_lowercase().contains("true"))
    }
}
