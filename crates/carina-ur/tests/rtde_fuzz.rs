//! Property tests: random bytes into the RTDE parser never panic and use bounded memory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_ur::rtde::client::{RtdeClient, decode_text_message};
use carina_ur::rtde::{
    FieldType, PacketReader, READ_CHUNK, Recipe, parse_setup_types, split_packet,
};
use proptest::prelude::*;
use std::io::Write;
use std::net::TcpListener;
use std::time::{Duration, Instant};

const BOUND: usize = 65_535 + READ_CHUNK;

fn recipe() -> Recipe {
    Recipe {
        id: 1,
        names: ["q", "mode", "bits", "flag", "pose3", "j"]
            .map(String::from)
            .to_vec(),
        types: vec![
            FieldType::Vector6d,
            FieldType::Int32,
            FieldType::Uint64,
            FieldType::Bool,
            FieldType::Vector3d,
            FieldType::Vector6Int32,
        ],
    }
}

/// Feeds `bytes` in chunks of at most `READ_CHUNK`, draining after each; returns packets.
fn feed(bytes: &[u8], chunk: usize) -> (usize, usize) {
    let mut r = PacketReader::new();
    let mut packets = 0;
    let mut max_buf = 0;
    for c in bytes.chunks(chunk.clamp(1, READ_CHUNK)) {
        r.push(c);
        max_buf = max_buf.max(r.buffered());
        loop {
            match r.next_packet() {
                Ok(Some(p)) => {
                    packets += 1;
                    // Decoding arbitrary payloads with a recipe fails cleanly or succeeds.
                    let _ = recipe().decode_data(&p.payload);
                    let _ = decode_text_message(&p.payload);
                }
                Ok(None) => break,
                Err(_) => return (packets, max_buf),
            }
        }
    }
    (packets, max_buf)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..3000), chunk in 1usize..5000) {
        let (_, max_buf) = feed(&bytes, chunk);
        prop_assert!(max_buf <= BOUND);
        let _ = split_packet(&bytes);
    }

    #[test]
    fn random_payloads_decode_or_fail(payload in proptest::collection::vec(any::<u8>(), 0..200)) {
        let r = recipe();
        match r.decode_data(&payload) {
            Ok(v) => {
                prop_assert_eq!(v.len(), r.types.len());
                prop_assert_eq!(payload.len(), 1 + 48 + 4 + 8 + 1 + 24 + 24);
            }
            Err(e) => prop_assert!(e.to_string().contains("recipe") || e.to_string().contains("empty")),
        }
    }

    #[test]
    fn random_setup_replies_parse_or_name_the_fields(text in "[A-Z_0-9,]{0,80}") {
        let names: Vec<String> = (0..3).map(|i| format!("f{i}")).collect();
        if let Ok(t) = parse_setup_types(&names, &text) {
            prop_assert_eq!(t.len(), 3);
        }
    }

    #[test]
    fn valid_packets_survive_any_chunking(sizes in proptest::collection::vec(0usize..300, 1..20), chunk in 1usize..700) {
        let mut stream = Vec::new();
        for (i, s) in sizes.iter().enumerate() {
            stream.extend_from_slice(&((s + 3) as u16).to_be_bytes());
            stream.push(b'M');
            stream.extend(std::iter::repeat_n(i as u8, *s));
        }
        let (packets, max_buf) = feed(&stream, chunk);
        prop_assert_eq!(packets, sizes.len());
        prop_assert!(max_buf <= BOUND);
    }
}

#[test]
fn a_long_adversarial_stream_stays_bounded() {
    // Headers declaring the maximum size, never completed, interleaved with junk.
    let mut bytes = Vec::new();
    let mut x: u32 = 12345;
    while bytes.len() < 400_000 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        bytes.extend_from_slice(&[0xff, 0xff, b'U']);
        bytes.extend((0..((x >> 16) % 5000)).map(|i| (i ^ x) as u8));
    }
    let (_, max_buf) = feed(&bytes, READ_CHUNK);
    assert!(max_buf <= BOUND, "{max_buf}");
}

#[test]
fn a_server_sending_garbage_gives_errors_within_the_timeout() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let server = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        let mut x: u64 = 99;
        for _ in 0..200 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            if s.write_all(&x.to_be_bytes()).is_err() {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(600));
    });
    let t0 = Instant::now();
    let mut c = RtdeClient::connect(addr, Duration::from_millis(300)).unwrap();
    let r1 = c.negotiate_protocol_version();
    let r2 = c.controller_version();
    assert!(r1.is_err() || r2.is_err());
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    server.join().unwrap();
}
