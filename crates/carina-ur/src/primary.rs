//! The primary client interface (TCP 30001), read for one thing: the arm's kinematics
//! calibration.
//!
//! The controller streams robot-state messages (10 Hz); each is a sequence of sub-packages,
//! one of which, kinematics info, carries the calibrated DH table the controller computes its
//! poses with. Framing (all big-endian): a message is `i32 length` (whole message, header
//! included), `u8 type` (16 = robot state) and its body; a robot-state body is a sequence of
//! `i32 length` (header included), `u8 type` (5 = kinematics info) and the payload. The
//! kinematics-info payload is 6 × `u32` checksums, then `θ`, `a`, `d`, `α` as 6 × `f64`
//! each, then a `u32` calibration status.

use crate::{Result, UrError};
use carina_kinematics::DhTable;
use std::io::Read;
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// Message type of a robot-state message.
pub const MESSAGE_ROBOT_STATE: u8 = 16;
/// Message type of a version message (sent once on connect).
pub const MESSAGE_VERSION: u8 = 20;
/// Sub-package type of kinematics info.
pub const PACKAGE_KINEMATICS_INFO: u8 = 5;
/// Payload bytes of a kinematics-info sub-package.
pub const KINEMATICS_INFO_PAYLOAD: usize = 6 * 4 + 4 * 6 * 8 + 4;
/// Largest message accepted (bytes); a robot-state message is a few kilobytes.
pub const MAX_MESSAGE_BYTES: usize = 1 << 16;

/// The controller's calibration as it sends it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicsInfo {
    /// Per-joint checksums of the calibration.
    pub checksum: [u32; 6],
    /// The calibrated DH table.
    pub dh: DhTable,
    /// Calibration status (as the controller reports it).
    pub calibration_status: u32,
}

impl KinematicsInfo {
    /// Encodes it as a sub-package (header included).
    pub fn encode_package(&self) -> Vec<u8> {
        let mut p = Vec::with_capacity(5 + KINEMATICS_INFO_PAYLOAD);
        p.extend_from_slice(&((5 + KINEMATICS_INFO_PAYLOAD) as i32).to_be_bytes());
        p.push(PACKAGE_KINEMATICS_INFO);
        for c in self.checksum {
            p.extend_from_slice(&c.to_be_bytes());
        }
        let d = &self.dh;
        for v in d
            .theta_rad
            .iter()
            .chain(&d.a_m)
            .chain(&d.d_m)
            .chain(&d.alpha_rad)
        {
            p.extend_from_slice(&v.to_be_bytes());
        }
        p.extend_from_slice(&self.calibration_status.to_be_bytes());
        p
    }

    /// Decodes a sub-package payload (header excluded).
    pub fn decode_payload(payload: &[u8]) -> Result<Self> {
        if payload.len() < KINEMATICS_INFO_PAYLOAD {
            return Err(UrError::Protocol(format!(
                "primary interface: kinematics info has {} bytes, needs {KINEMATICS_INFO_PAYLOAD}",
                payload.len()
            )));
        }
        let u32_at = |i: usize| u32::from_be_bytes(payload[i..i + 4].try_into().unwrap_or([0; 4]));
        let f64_at = |i: usize| f64::from_be_bytes(payload[i..i + 8].try_into().unwrap_or([0; 8]));
        let checksum = std::array::from_fn(|j| u32_at(4 * j));
        let row = |r: usize| -> [f64; 6] { std::array::from_fn(|j| f64_at(24 + 48 * r + 8 * j)) };
        Ok(Self {
            checksum,
            dh: DhTable {
                theta_rad: row(0),
                a_m: row(1),
                d_m: row(2),
                alpha_rad: row(3),
            },
            calibration_status: u32_at(24 + 192),
        })
    }
}

/// A robot-state message whose only sub-package is `info` (what the fake controller sends).
pub fn robot_state_message(info: &KinematicsInfo) -> Vec<u8> {
    message(MESSAGE_ROBOT_STATE, &info.encode_package())
}

/// A message of `kind` with `body` (header added).
pub fn message(kind: u8, body: &[u8]) -> Vec<u8> {
    let mut m = Vec::with_capacity(5 + body.len());
    m.extend_from_slice(&((5 + body.len()) as i32).to_be_bytes());
    m.push(kind);
    m.extend_from_slice(body);
    m
}

/// The kinematics info in a robot-state message body, if it has one.
pub fn find_kinematics_info(body: &[u8]) -> Result<Option<KinematicsInfo>> {
    let mut at = 0;
    while at + 5 <= body.len() {
        let len = i32::from_be_bytes(body[at..at + 4].try_into().unwrap_or([0; 4]));
        let len = usize::try_from(len)
            .ok()
            .filter(|l| *l >= 5 && at + l <= body.len());
        let Some(len) = len else {
            return Err(UrError::Protocol(format!(
                "primary interface: robot-state sub-package at byte {at} has a bad length"
            )));
        };
        if body[at + 4] == PACKAGE_KINEMATICS_INFO {
            return KinematicsInfo::decode_payload(&body[at + 5..at + len]).map(Some);
        }
        at += len;
    }
    Ok(None)
}

/// Connects to a controller's primary interface and reads its kinematics info (the first
/// robot-state message that carries one), within `timeout`.
pub fn read_kinematics_info(addr: SocketAddr, timeout: Duration) -> Result<KinematicsInfo> {
    let what = format!("primary interface {addr}");
    let mut s = TcpStream::connect_timeout(&addr, timeout)
        .map_err(|e| UrError::io(format!("{what}: connect"), e))?;
    s.set_read_timeout(Some(timeout))
        .map_err(|e| UrError::io(format!("{what}: read timeout"), e))?;
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        let mut head = [0u8; 5];
        s.read_exact(&mut head)
            .map_err(|e| UrError::io(format!("{what}: message header"), e))?;
        let len = i32::from_be_bytes([head[0], head[1], head[2], head[3]]);
        let len = usize::try_from(len)
            .ok()
            .filter(|l| (5..=MAX_MESSAGE_BYTES).contains(l))
            .ok_or_else(|| {
                UrError::Protocol(format!("{what}: message length {len} out of range"))
            })?;
        let mut body = vec![0u8; len - 5];
        s.read_exact(&mut body)
            .map_err(|e| UrError::io(format!("{what}: message body"), e))?;
        if head[4] == MESSAGE_ROBOT_STATE
            && let Some(info) = find_kinematics_info(&body)?
        {
            return Ok(info);
        }
    }
    Err(UrError::Timeout(format!(
        "{what}: no kinematics info within {:.1} s",
        timeout.as_secs_f64()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinematics_info_round_trips_and_bad_lengths_are_errors() {
        let info = KinematicsInfo {
            checksum: [1, 2, 3, 4, 5, 0xdead_beef],
            dh: DhTable::nominal(&carina_kinematics::UrDh::UR10E),
            calibration_status: 2,
        };
        let m = robot_state_message(&info);
        assert_eq!(m.len(), 5 + 5 + KINEMATICS_INFO_PAYLOAD);
        assert_eq!(find_kinematics_info(&m[5..]).unwrap(), Some(info));
        // Another sub-package before it is skipped.
        let mut body = vec![0, 0, 0, 7, 1, 9, 9];
        body.extend_from_slice(&m[5..]);
        assert_eq!(find_kinematics_info(&body).unwrap(), Some(info));
        // A length running past the body is refused, not read.
        let mut bad = m[5..].to_vec();
        bad[3] = 255;
        assert!(find_kinematics_info(&bad).is_err());
        assert!(KinematicsInfo::decode_payload(&m[10..50]).is_err());
    }
}
