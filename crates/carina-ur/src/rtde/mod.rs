//! The RTDE protocol (TCP 30004, big-endian): packet framing, typed values and recipes.
//!
//! Every packet starts with a header `uint16 size` (including the 3 header bytes) and
//! `uint8 type`. This module encodes and decodes packets from byte slices and never panics on
//! input: a short, oversized or malformed packet is a [`UrError::Protocol`] error, and a
//! reader never allocates more than one packet (at most 65 535 bytes).

pub mod client;
pub mod fields;

use crate::{Result, UrError};
use std::io::{Read, Write};

/// Protocol version Carina speaks.
pub const PROTOCOL_VERSION: u16 = 2;
/// Default RTDE port.
pub const PORT: u16 = 30004;
/// Size of the packet header.
pub const HEADER_LEN: usize = 3;

/// `V`: request protocol version.
pub const REQUEST_PROTOCOL_VERSION: u8 = b'V';
/// `v`: get controller version.
pub const GET_URCONTROL_VERSION: u8 = b'v';
/// `M`: text message.
pub const TEXT_MESSAGE: u8 = b'M';
/// `U`: data package.
pub const DATA_PACKAGE: u8 = b'U';
/// `O`: setup outputs.
pub const CONTROL_PACKAGE_SETUP_OUTPUTS: u8 = b'O';
/// `I`: setup inputs.
pub const CONTROL_PACKAGE_SETUP_INPUTS: u8 = b'I';
/// `S`: start.
pub const CONTROL_PACKAGE_START: u8 = b'S';
/// `P`: pause.
pub const CONTROL_PACKAGE_PAUSE: u8 = b'P';

/// The value types of RTDE fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldType {
    /// `BOOL`, 1 byte.
    Bool,
    /// `UINT8`.
    Uint8,
    /// `UINT32`.
    Uint32,
    /// `UINT64`.
    Uint64,
    /// `INT32`.
    Int32,
    /// `DOUBLE`.
    Double,
    /// `VECTOR3D`.
    Vector3d,
    /// `VECTOR6D`.
    Vector6d,
    /// `VECTOR6INT32`.
    Vector6Int32,
    /// `VECTOR6UINT32`.
    Vector6Uint32,
}

impl FieldType {
    /// The name the controller uses in setup replies.
    pub fn name(self) -> &'static str {
        match self {
            FieldType::Bool => "BOOL",
            FieldType::Uint8 => "UINT8",
            FieldType::Uint32 => "UINT32",
            FieldType::Uint64 => "UINT64",
            FieldType::Int32 => "INT32",
            FieldType::Double => "DOUBLE",
            FieldType::Vector3d => "VECTOR3D",
            FieldType::Vector6d => "VECTOR6D",
            FieldType::Vector6Int32 => "VECTOR6INT32",
            FieldType::Vector6Uint32 => "VECTOR6UINT32",
        }
    }

    /// Parses a type name from a setup reply.
    pub fn from_name(name: &str) -> Option<Self> {
        use FieldType::*;
        [
            Bool,
            Uint8,
            Uint32,
            Uint64,
            Int32,
            Double,
            Vector3d,
            Vector6d,
            Vector6Int32,
            Vector6Uint32,
        ]
        .into_iter()
        .find(|t| t.name() == name)
    }

    /// Encoded size in bytes.
    pub fn size(self) -> usize {
        match self {
            FieldType::Bool | FieldType::Uint8 => 1,
            FieldType::Uint32 | FieldType::Int32 => 4,
            FieldType::Uint64 | FieldType::Double => 8,
            FieldType::Vector3d => 24,
            FieldType::Vector6d => 48,
            FieldType::Vector6Int32 | FieldType::Vector6Uint32 => 24,
        }
    }

    /// The zero value of this type.
    pub fn zero(self) -> Value {
        match self {
            FieldType::Bool => Value::Bool(false),
            FieldType::Uint8 => Value::Uint8(0),
            FieldType::Uint32 => Value::Uint32(0),
            FieldType::Uint64 => Value::Uint64(0),
            FieldType::Int32 => Value::Int32(0),
            FieldType::Double => Value::Double(0.0),
            FieldType::Vector3d => Value::Vector3d([0.0; 3]),
            FieldType::Vector6d => Value::Vector6d([0.0; 6]),
            FieldType::Vector6Int32 => Value::Vector6Int32([0; 6]),
            FieldType::Vector6Uint32 => Value::Vector6Uint32([0; 6]),
        }
    }
}

/// A typed RTDE value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// `BOOL`.
    Bool(bool),
    /// `UINT8`.
    Uint8(u8),
    /// `UINT32`.
    Uint32(u32),
    /// `UINT64`.
    Uint64(u64),
    /// `INT32`.
    Int32(i32),
    /// `DOUBLE`.
    Double(f64),
    /// `VECTOR3D`.
    Vector3d([f64; 3]),
    /// `VECTOR6D`.
    Vector6d([f64; 6]),
    /// `VECTOR6INT32`.
    Vector6Int32([i32; 6]),
    /// `VECTOR6UINT32`.
    Vector6Uint32([u32; 6]),
}

impl Value {
    /// The type of this value.
    pub fn field_type(&self) -> FieldType {
        match self {
            Value::Bool(_) => FieldType::Bool,
            Value::Uint8(_) => FieldType::Uint8,
            Value::Uint32(_) => FieldType::Uint32,
            Value::Uint64(_) => FieldType::Uint64,
            Value::Int32(_) => FieldType::Int32,
            Value::Double(_) => FieldType::Double,
            Value::Vector3d(_) => FieldType::Vector3d,
            Value::Vector6d(_) => FieldType::Vector6d,
            Value::Vector6Int32(_) => FieldType::Vector6Int32,
            Value::Vector6Uint32(_) => FieldType::Vector6Uint32,
        }
    }

    /// Appends the big-endian encoding.
    pub fn encode(&self, out: &mut Vec<u8>) {
        match *self {
            Value::Bool(b) => out.push(u8::from(b)),
            Value::Uint8(v) => out.push(v),
            Value::Uint32(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Uint64(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Int32(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Double(v) => out.extend_from_slice(&v.to_be_bytes()),
            Value::Vector3d(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Vector6d(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Vector6Int32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Vector6Uint32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
        }
    }

    /// Decodes one value of type `t` from the front of `bytes`; returns it and the rest.
    pub fn decode(t: FieldType, bytes: &[u8]) -> Option<(Value, &[u8])> {
        if bytes.len() < t.size() {
            return None;
        }
        let (b, rest) = bytes.split_at(t.size());
        let f = |i: usize| f64::from_be_bytes(arr8(&b[8 * i..8 * i + 8]));
        let i32_at = |i: usize| i32::from_be_bytes(arr4(&b[4 * i..4 * i + 4]));
        let u32_at = |i: usize| u32::from_be_bytes(arr4(&b[4 * i..4 * i + 4]));
        let v = match t {
            FieldType::Bool => Value::Bool(b[0] != 0),
            FieldType::Uint8 => Value::Uint8(b[0]),
            FieldType::Uint32 => Value::Uint32(u32_at(0)),
            FieldType::Uint64 => Value::Uint64(u64::from_be_bytes(arr8(b))),
            FieldType::Int32 => Value::Int32(i32_at(0)),
            FieldType::Double => Value::Double(f(0)),
            FieldType::Vector3d => Value::Vector3d([f(0), f(1), f(2)]),
            FieldType::Vector6d => Value::Vector6d([f(0), f(1), f(2), f(3), f(4), f(5)]),
            FieldType::Vector6Int32 => Value::Vector6Int32(std::array::from_fn(i32_at)),
            FieldType::Vector6Uint32 => Value::Vector6Uint32(std::array::from_fn(u32_at)),
        };
        Some((v, rest))
    }

    /// As `f64` for scalar numeric values.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Double(v) => Some(v),
            Value::Int32(v) => Some(f64::from(v)),
            Value::Uint32(v) => Some(f64::from(v)),
            Value::Uint8(v) => Some(f64::from(v)),
            Value::Uint64(v) => Some(v as f64),
            Value::Bool(b) => Some(f64::from(u8::from(b))),
            _ => None,
        }
    }

    /// As `i64` for integer values.
    pub fn as_i64(&self) -> Option<i64> {
        match *self {
            Value::Int32(v) => Some(i64::from(v)),
            Value::Uint32(v) => Some(i64::from(v)),
            Value::Uint8(v) => Some(i64::from(v)),
            Value::Uint64(v) => i64::try_from(v).ok(),
            Value::Bool(b) => Some(i64::from(b)),
            _ => None,
        }
    }

    /// As a 6-vector of doubles.
    pub fn as_vector6(&self) -> Option<[f64; 6]> {
        match *self {
            Value::Vector6d(v) => Some(v),
            _ => None,
        }
    }
}

fn arr8(b: &[u8]) -> [u8; 8] {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    a
}

fn arr4(b: &[u8]) -> [u8; 4] {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[..4]);
    a
}

/// One framed packet: its type byte and payload (header stripped).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// The type byte (`b'U'`, `b'O'`, …).
    pub kind: u8,
    /// The payload after the 3-byte header.
    pub payload: Vec<u8>,
}

impl Packet {
    /// A packet of the given type.
    pub fn new(kind: u8, payload: Vec<u8>) -> Self {
        Self { kind, payload }
    }

    /// Encodes header + payload. Fails if the payload does not fit a `uint16` size.
    pub fn encode(&self) -> Result<Vec<u8>> {
        let size = self.payload.len() + HEADER_LEN;
        let size16 = u16::try_from(size).map_err(|_| {
            UrError::Protocol(format!(
                "packet of {size} bytes exceeds the 65535-byte limit"
            ))
        })?;
        let mut out = Vec::with_capacity(size);
        out.extend_from_slice(&size16.to_be_bytes());
        out.push(self.kind);
        out.extend_from_slice(&self.payload);
        Ok(out)
    }

    /// Writes the packet to a stream.
    pub fn write_to(&self, w: &mut impl Write, what: &str) -> Result<()> {
        let bytes = self.encode()?;
        w.write_all(&bytes)
            .and_then(|()| w.flush())
            .map_err(|e| UrError::io(format!("{what}: write packet"), e))
    }
}

/// Splits the first complete packet off `bytes`: `Ok(Some((packet, consumed)))`, `Ok(None)`
/// if more bytes are needed, or an error for a header whose size is below 3.
pub fn split_packet(bytes: &[u8]) -> Result<Option<(Packet, usize)>> {
    if bytes.len() < HEADER_LEN {
        return Ok(None);
    }
    let size = usize::from(u16::from_be_bytes([bytes[0], bytes[1]]));
    if size < HEADER_LEN {
        return Err(UrError::Protocol(format!(
            "packet header declares {size} bytes, less than the 3-byte header"
        )));
    }
    if bytes.len() < size {
        return Ok(None);
    }
    Ok(Some((
        Packet::new(bytes[2], bytes[HEADER_LEN..size].to_vec()),
        size,
    )))
}

/// Reads one packet from a blocking stream (its read timeout bounds the wait).
pub fn read_packet(r: &mut impl Read, what: &str) -> Result<Packet> {
    let mut header = [0u8; HEADER_LEN];
    r.read_exact(&mut header)
        .map_err(|e| UrError::io(format!("{what}: read packet header"), e))?;
    let size = usize::from(u16::from_be_bytes([header[0], header[1]]));
    if size < HEADER_LEN {
        return Err(UrError::Protocol(format!(
            "{what}: packet header declares {size} bytes, less than the 3-byte header"
        )));
    }
    let mut payload = vec![0u8; size - HEADER_LEN];
    r.read_exact(&mut payload)
        .map_err(|e| UrError::io(format!("{what}: read {size}-byte packet body"), e))?;
    Ok(Packet::new(header[2], payload))
}

/// A recipe: the ordered, typed fields of a data package.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recipe {
    /// Recipe id the controller assigned (1..=255).
    pub id: u8,
    /// Field names, in order.
    pub names: Vec<String>,
    /// Field types, in order.
    pub types: Vec<FieldType>,
}

impl Recipe {
    /// Index of a field.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Encodes a data package (`U`) for this recipe. Values must match the types.
    pub fn encode_data(&self, values: &[Value]) -> Result<Packet> {
        if values.len() != self.types.len() {
            return Err(UrError::Protocol(format!(
                "recipe {}: {} values for {} fields",
                self.id,
                values.len(),
                self.types.len()
            )));
        }
        let mut payload = vec![self.id];
        for ((v, t), n) in values.iter().zip(&self.types).zip(&self.names) {
            if v.field_type() != *t {
                return Err(UrError::Protocol(format!(
                    "recipe {}: field `{n}` is {} but the value is {}",
                    self.id,
                    t.name(),
                    v.field_type().name()
                )));
            }
            v.encode(&mut payload);
        }
        Packet::new(DATA_PACKAGE, payload).encode_check()
    }

    /// Decodes the values of a data package payload (recipe id byte included).
    pub fn decode_data(&self, payload: &[u8]) -> Result<Vec<Value>> {
        let Some((&id, mut rest)) = payload.split_first() else {
            return Err(UrError::Protocol("empty data package".into()));
        };
        if id != self.id {
            return Err(UrError::Protocol(format!(
                "data package for recipe {id}, expected {}",
                self.id
            )));
        }
        let mut out = Vec::with_capacity(self.types.len());
        for (t, n) in self.types.iter().zip(&self.names) {
            let (v, r) = Value::decode(*t, rest).ok_or_else(|| {
                UrError::Protocol(format!(
                    "recipe {}: data package too short at field `{n}` ({} bytes left, {} needed)",
                    self.id,
                    rest.len(),
                    t.size()
                ))
            })?;
            out.push(v);
            rest = r;
        }
        if !rest.is_empty() {
            return Err(UrError::Protocol(format!(
                "recipe {}: {} trailing bytes in data package",
                self.id,
                rest.len()
            )));
        }
        Ok(out)
    }
}

impl Packet {
    fn encode_check(self) -> Result<Packet> {
        if self.payload.len() + HEADER_LEN > usize::from(u16::MAX) {
            return Err(UrError::Protocol("data package exceeds 65535 bytes".into()));
        }
        Ok(self)
    }
}

/// Parses the comma-separated type list of a setup reply (`DOUBLE,VECTOR6D,NOT_FOUND`).
/// Returns the types, or the names whose type was `NOT_FOUND` / `IN_USE`.
pub fn parse_setup_types(
    names: &[String],
    text: &str,
) -> std::result::Result<Vec<FieldType>, String> {
    let toks: Vec<&str> = text.split(',').collect();
    if toks.len() != names.len() {
        return Err(format!(
            "{} types returned for {} requested fields: `{text}`",
            toks.len(),
            names.len()
        ));
    }
    let mut bad = Vec::new();
    let mut types = Vec::with_capacity(toks.len());
    for (tok, name) in toks.iter().zip(names) {
        match FieldType::from_name(tok) {
            Some(t) => types.push(t),
            None => bad.push(format!("{name} ({tok})")),
        }
    }
    if bad.is_empty() {
        Ok(types)
    } else {
        Err(bad.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip() {
        let recipe = Recipe {
            id: 3,
            names: vec!["a".into(), "b".into(), "c".into(), "d".into()],
            types: vec![
                FieldType::Vector6d,
                FieldType::Int32,
                FieldType::Bool,
                FieldType::Uint64,
            ],
        };
        let vals = vec![
            Value::Vector6d([1.0, -2.0, 3.5, 0.0, 1e-9, -7.25]),
            Value::Int32(-42),
            Value::Bool(true),
            Value::Uint64(u64::MAX - 3),
        ];
        let pkt = recipe.encode_data(&vals).unwrap();
        assert_eq!(pkt.payload.len(), 1 + 48 + 4 + 1 + 8);
        assert_eq!(recipe.decode_data(&pkt.payload).unwrap(), vals);
        let bytes = pkt.encode().unwrap();
        let (back, used) = split_packet(&bytes).unwrap().unwrap();
        assert_eq!(used, bytes.len());
        assert_eq!(back, pkt);
    }

    #[test]
    fn short_and_bad_packets_are_errors() {
        assert!(split_packet(&[0, 2, b'U']).is_err());
        assert_eq!(split_packet(&[0, 9, b'U', 1]).unwrap(), None);
        let recipe = Recipe {
            id: 1,
            names: vec!["q".into()],
            types: vec![FieldType::Vector6d],
        };
        let e = recipe.decode_data(&[1, 0, 0]).unwrap_err().to_string();
        assert!(e.contains("too short at field `q`"), "{e}");
        assert!(recipe.decode_data(&[2; 49]).is_err());
        assert!(recipe.decode_data(&[]).is_err());
        assert!(recipe.decode_data(&[1; 50]).is_err());
    }

    #[test]
    fn setup_types_report_missing_names() {
        let names = vec!["actual_q".to_string(), "bogus".to_string()];
        assert_eq!(
            parse_setup_types(&names[..1], "VECTOR6D").unwrap(),
            vec![FieldType::Vector6d]
        );
        let e = parse_setup_types(&names, "VECTOR6D,NOT_FOUND").unwrap_err();
        assert_eq!(e, "bogus (NOT_FOUND)");
        assert!(parse_setup_types(&names, "VECTOR6D").is_err());
    }
}

/// Incremental packet framing over a byte stream that may deliver partial packets. Memory is
/// bounded: bytes are read only while no complete packet is buffered, so the buffer never
/// exceeds one maximal packet (65 535 bytes) plus one read chunk.
#[derive(Debug, Default)]
pub struct PacketReader {
    buf: Vec<u8>,
}

/// Bytes asked from the socket per read.
pub const READ_CHUNK: usize = 4096;

impl PacketReader {
    /// An empty reader.
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes buffered (for the memory bound).
    pub fn buffered(&self) -> usize {
        self.buf.len()
    }

    /// Appends bytes (for tests and fuzzing; sockets use [`PacketReader::fill`]).
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete packet, if buffered. A header declaring fewer than 3 bytes is an
    /// error; the stream cannot be resynchronised after it.
    pub fn next_packet(&mut self) -> Result<Option<Packet>> {
        match split_packet(&self.buf)? {
            Some((p, n)) => {
                self.buf.drain(..n);
                Ok(Some(p))
            }
            None => Ok(None),
        }
    }

    /// Reads once from `r`: `Ok(true)` if bytes arrived, `Ok(false)` on a read timeout;
    /// end of stream and other I/O errors are errors.
    pub fn fill(&mut self, r: &mut impl Read, what: &str) -> Result<bool> {
        let mut chunk = [0u8; READ_CHUNK];
        match r.read(&mut chunk) {
            Ok(0) => Err(UrError::Io {
                what: format!("{what}: read"),
                source: std::io::Error::new(
                    std::io::ErrorKind::UnexpectedEof,
                    "connection closed by peer",
                ),
            }),
            Ok(n) => {
                self.buf.extend_from_slice(&chunk[..n]);
                Ok(true)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                Ok(false)
            }
            Err(e) => Err(UrError::io(format!("{what}: read"), e)),
        }
    }
}
