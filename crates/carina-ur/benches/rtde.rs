//! RTDE state-package framing + decoding cost (the 500 Hz reader's per-packet work), against
//! a baseline of copying the same bytes.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_ur::robot::state::{OUTPUT_FIELDS, RobotState};
use carina_ur::rtde::fields::lookup;
use carina_ur::rtde::{PacketReader, Recipe};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn recipe() -> Recipe {
    Recipe {
        id: 1,
        names: OUTPUT_FIELDS.iter().map(|s| s.to_string()).collect(),
        types: OUTPUT_FIELDS.iter().map(|n| lookup(n).unwrap().0).collect(),
    }
}

fn bench(c: &mut Criterion) {
    let r = recipe();
    let values: Vec<_> = r.types.iter().map(|t| t.zero()).collect();
    let packet = r.encode_data(&values).unwrap().encode().unwrap();
    let stream: Vec<u8> = packet
        .iter()
        .copied()
        .cycle()
        .take(packet.len() * 100)
        .collect();
    c.bench_function("baseline_copy_100_packets", |b| {
        b.iter(|| black_box(stream.clone()))
    });
    c.bench_function("frame_and_decode_100_state_packets", |b| {
        b.iter(|| {
            let mut pr = PacketReader::new();
            pr.push(&stream);
            let mut n = 0;
            while let Some(p) = pr.next_packet().unwrap() {
                let v = r.decode_data(&p.payload).unwrap();
                black_box(RobotState::from_values(&r, &v).unwrap());
                n += 1;
            }
            assert_eq!(n, 100);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
