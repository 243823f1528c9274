//! A blocking RTDE client: every read has a timeout, unrequested packets are skipped.

use super::{
    CONTROL_PACKAGE_PAUSE, CONTROL_PACKAGE_SETUP_INPUTS, CONTROL_PACKAGE_SETUP_OUTPUTS,
    CONTROL_PACKAGE_START, DATA_PACKAGE, GET_URCONTROL_VERSION, PROTOCOL_VERSION, Packet,
    REQUEST_PROTOCOL_VERSION, Recipe, TEXT_MESSAGE, Value, parse_setup_types, read_packet,
};
use crate::{Result, UrError};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// Controller software version (`major.minor.bugfix.build`, e.g. 5.11.1.108318).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerVersion {
    /// Major (3 = CB3, 5 = e-Series).
    pub major: u32,
    /// Minor.
    pub minor: u32,
    /// Bugfix.
    pub bugfix: u32,
    /// Build.
    pub build: u32,
}

impl std::fmt::Display for ControllerVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}.{}.{}.{}",
            self.major, self.minor, self.bugfix, self.build
        )
    }
}

/// Most packets skipped while waiting for one reply (text messages, stale data).
const MAX_SKIPPED: usize = 10_000;

/// A connected RTDE session.
pub struct RtdeClient {
    stream: TcpStream,
    what: String,
    timeout: Duration,
    /// Text messages (`M`) the controller sent, oldest first (at most 64 kept).
    pub messages: Vec<String>,
}

impl RtdeClient {
    /// Connects with `timeout` for the connection and every later read and write.
    pub fn connect(addr: SocketAddr, timeout: Duration) -> Result<Self> {
        let what = format!("rtde {addr}");
        let stream = TcpStream::connect_timeout(&addr, timeout)
            .map_err(|e| UrError::io(format!("{what}: connect"), e))?;
        stream
            .set_read_timeout(Some(timeout))
            .and_then(|()| stream.set_write_timeout(Some(timeout)))
            .and_then(|()| stream.set_nodelay(true))
            .map_err(|e| UrError::io(format!("{what}: socket options"), e))?;
        Ok(Self {
            stream,
            what,
            timeout,
            messages: Vec::new(),
        })
    }

    /// A second handle on the same connection (for a writer thread).
    pub fn try_clone_stream(&self) -> Result<TcpStream> {
        self.stream
            .try_clone()
            .map_err(|e| UrError::io(format!("{}: clone socket", self.what), e))
    }

    /// Changes the read timeout (e.g. a short one for a streaming loop).
    pub fn set_read_timeout(&mut self, timeout: Duration) -> Result<()> {
        self.timeout = timeout;
        self.stream
            .set_read_timeout(Some(timeout))
            .map_err(|e| UrError::io(format!("{}: socket options", self.what), e))
    }

    /// Closes both directions (unblocks a reader in another thread).
    pub fn shutdown(&self) {
        let _ = self.stream.shutdown(std::net::Shutdown::Both);
    }

    fn send(&mut self, kind: u8, payload: Vec<u8>) -> Result<()> {
        Packet::new(kind, payload).write_to(&mut self.stream, &self.what)
    }

    /// Reads until a packet of type `kind` arrives, skipping data packages and recording text
    /// messages; fails after the timeout.
    fn expect(&mut self, kind: u8) -> Result<Packet> {
        let deadline = Instant::now() + self.timeout;
        for _ in 0..MAX_SKIPPED {
            let p = read_packet(&mut self.stream, &self.what)?;
            if p.kind == kind {
                return Ok(p);
            }
            if p.kind == TEXT_MESSAGE {
                self.record_message(&p.payload);
            }
            if Instant::now() > deadline {
                break;
            }
        }
        Err(UrError::Timeout(format!(
            "{}: no `{}` reply within {:?}",
            self.what, kind as char, self.timeout
        )))
    }

    fn record_message(&mut self, payload: &[u8]) {
        if self.messages.len() >= 64 {
            self.messages.remove(0);
        }
        self.messages.push(decode_text_message(payload));
    }

    /// Negotiates protocol version 2.
    pub fn negotiate_protocol_version(&mut self) -> Result<()> {
        self.send(
            REQUEST_PROTOCOL_VERSION,
            PROTOCOL_VERSION.to_be_bytes().to_vec(),
        )?;
        let p = self.expect(REQUEST_PROTOCOL_VERSION)?;
        match p.payload.first() {
            Some(1) => Ok(()),
            Some(_) => Err(UrError::Refused(format!(
                "{}: protocol version {PROTOCOL_VERSION} not accepted",
                self.what
            ))),
            None => Err(UrError::Protocol(format!(
                "{}: empty protocol version reply",
                self.what
            ))),
        }
    }

    /// Asks the controller version.
    pub fn controller_version(&mut self) -> Result<ControllerVersion> {
        self.send(GET_URCONTROL_VERSION, Vec::new())?;
        let p = self.expect(GET_URCONTROL_VERSION)?;
        if p.payload.len() != 16 {
            return Err(UrError::Protocol(format!(
                "{}: controller version reply has {} bytes, expected 16",
                self.what,
                p.payload.len()
            )));
        }
        let u = |i: usize| {
            u32::from_be_bytes([
                p.payload[4 * i],
                p.payload[4 * i + 1],
                p.payload[4 * i + 2],
                p.payload[4 * i + 3],
            ])
        };
        Ok(ControllerVersion {
            major: u(0),
            minor: u(1),
            bugfix: u(2),
            build: u(3),
        })
    }

    /// Sets up an output recipe at `frequency_hz`. A `NOT_FOUND` field is an error naming it.
    pub fn setup_outputs(&mut self, names: &[&str], frequency_hz: f64) -> Result<Recipe> {
        let mut payload = frequency_hz.to_be_bytes().to_vec();
        payload.extend_from_slice(names.join(",").as_bytes());
        self.send(CONTROL_PACKAGE_SETUP_OUTPUTS, payload)?;
        let p = self.expect(CONTROL_PACKAGE_SETUP_OUTPUTS)?;
        self.recipe_from_reply("output", names, &p.payload)
    }

    /// Sets up an input recipe. `NOT_FOUND`/`IN_USE` fields are an error naming them.
    pub fn setup_inputs(&mut self, names: &[&str]) -> Result<Recipe> {
        self.send(CONTROL_PACKAGE_SETUP_INPUTS, names.join(",").into_bytes())?;
        let p = self.expect(CONTROL_PACKAGE_SETUP_INPUTS)?;
        self.recipe_from_reply("input", names, &p.payload)
    }

    fn recipe_from_reply(&self, which: &str, names: &[&str], payload: &[u8]) -> Result<Recipe> {
        let Some((&id, types)) = payload.split_first() else {
            return Err(UrError::Protocol(format!(
                "{}: empty {which} setup reply",
                self.what
            )));
        };
        let text = String::from_utf8_lossy(types);
        let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        let types = parse_setup_types(&names, &text).map_err(|bad| {
            UrError::Refused(format!(
                "{}: {which} recipe refused, fields: {bad}",
                self.what
            ))
        })?;
        if id == 0 {
            return Err(UrError::Refused(format!(
                "{}: {which} recipe refused (id 0): `{text}`",
                self.what
            )));
        }
        Ok(Recipe { id, names, types })
    }

    /// Starts synchronization (data packages begin to flow).
    pub fn start(&mut self) -> Result<()> {
        self.send(CONTROL_PACKAGE_START, Vec::new())?;
        self.ack(CONTROL_PACKAGE_START, "start")
    }

    /// Pauses synchronization.
    pub fn pause(&mut self) -> Result<()> {
        self.send(CONTROL_PACKAGE_PAUSE, Vec::new())?;
        self.ack(CONTROL_PACKAGE_PAUSE, "pause")
    }

    fn ack(&mut self, kind: u8, what: &str) -> Result<()> {
        let p = self.expect(kind)?;
        match p.payload.first() {
            Some(1) => Ok(()),
            _ => Err(UrError::Refused(format!("{}: {what} refused", self.what))),
        }
    }

    /// Sends one data package for an input recipe.
    pub fn send_inputs(&mut self, recipe: &Recipe, values: &[Value]) -> Result<()> {
        recipe
            .encode_data(values)?
            .write_to(&mut self.stream, &self.what)
    }

    /// Receives the next data package of `recipe`, skipping any other packet.
    pub fn receive(&mut self, recipe: &Recipe) -> Result<Vec<Value>> {
        let deadline = Instant::now() + self.timeout;
        for _ in 0..MAX_SKIPPED {
            let p = read_packet(&mut self.stream, &self.what)?;
            match p.kind {
                DATA_PACKAGE if p.payload.first() == Some(&recipe.id) => {
                    return recipe
                        .decode_data(&p.payload)
                        .map_err(|e| UrError::Protocol(format!("{}: {e}", self.what)));
                }
                TEXT_MESSAGE => self.record_message(&p.payload),
                _ => {}
            }
            if Instant::now() > deadline {
                break;
            }
        }
        Err(UrError::Timeout(format!(
            "{}: no data package of recipe {} within {:?}",
            self.what, recipe.id, self.timeout
        )))
    }
}

/// Writes an input data package on a cloned stream (the writer half).
pub fn send_on(
    stream: &mut TcpStream,
    recipe: &Recipe,
    values: &[Value],
    what: &str,
) -> Result<()> {
    recipe.encode_data(values)?.write_to(stream, what)
}

/// Decodes a protocol-2 text message (`uint8 len, message, uint8 len, source, uint8 level`),
/// falling back to the raw bytes for anything else.
pub fn decode_text_message(payload: &[u8]) -> String {
    let take = |b: &[u8]| -> Option<(String, usize)> {
        let n = usize::from(*b.first()?);
        let s = b.get(1..1 + n)?;
        Some((String::from_utf8_lossy(s).into_owned(), 1 + n))
    };
    if let Some((msg, used)) = take(payload)
        && let Some((src, _)) = take(&payload[used..])
    {
        return format!("{src}: {msg}");
    }
    String::from_utf8_lossy(payload).into_owned()
}
