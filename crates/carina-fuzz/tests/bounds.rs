//! The bounds of issue #20, measured: each hostile input is a clear error naming the file and
//! the field or limit, within the stated CPU time and heap (counting allocator), without
//! recursion on the input's depth (the URDF cases run on a 256 KiB stack). Plus the replay of
//! every committed regression input in `fuzz/regressions/`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::io::{ReadOptions, read_point_cloud_bytes};
use carina_fuzz::alloc;
use carina_fuzz::engine::{exec_one, thread_cpu_time};
use carina_fuzz::hostile::{deep_urdf, entity_bomb_urdf};
use std::path::Path;
use std::time::Duration;

#[global_allocator]
static ALLOC: carina_fuzz::alloc::Counting = carina_fuzz::alloc::Counting;

/// Runs `f` on a thread with `stack` bytes of stack; returns its result, CPU time and heap peak.
fn measured<T: Send + 'static>(
    stack: usize,
    f: impl FnOnce() -> T + Send + 'static,
) -> (T, Duration, usize) {
    std::thread::Builder::new()
        .stack_size(stack)
        .spawn(move || {
            let m = alloc::mark();
            let c0 = thread_cpu_time();
            let r = f();
            (r, thread_cpu_time() - c0, alloc::peak_since(m))
        })
        .unwrap()
        .join()
        .unwrap()
}

fn urdf_file(dir: &tempfile::TempDir, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_urdf_of_100000_nested_elements_is_a_clear_error_in_under_1_s_and_50_mb() {
    assert!(alloc::installed());
    let dir = tempfile::tempdir().unwrap();
    let p = urdf_file(&dir, "deep.urdf", &deep_urdf(100_000));
    let q = p.clone();
    let (r, cpu, peak) = measured(256 << 10, move || carina_kinematics::read_robot(&q));
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("deep.urdf") && e.contains("MAX_URDF_DEPTH") && e.contains("line 3"),
        "{e}"
    );
    assert!(cpu < Duration::from_secs(1), "{cpu:?}");
    // The file itself is 1.7 MB and is read into memory once.
    assert!(peak < 50 << 20, "{peak} bytes");
}

#[test]
fn an_entity_bomb_urdf_is_a_clear_error_in_under_1_s_and_50_mb() {
    let dir = tempfile::tempdir().unwrap();
    let p = urdf_file(&dir, "bomb.urdf", &entity_bomb_urdf());
    let (r, cpu, peak) = measured(256 << 10, move || carina_kinematics::read_robot(&p));
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("bomb.urdf") && e.contains("<!ENTITY") && e.contains("line 2"),
        "{e}"
    );
    assert!(cpu < Duration::from_secs(1), "{cpu:?}");
    assert!(peak < 50 << 20, "{peak} bytes");
}

#[test]
fn nesting_at_the_limit_parses_on_a_test_thread_stack_and_one_more_level_is_refused() {
    let depth_ok = carina_kinematics::MAX_URDF_DEPTH - 2; // + <robot> + <link>
    let dir = tempfile::tempdir().unwrap();
    let ok = urdf_file(&dir, "ok.urdf", &deep_urdf(depth_ok));
    let over = urdf_file(&dir, "over.urdf", &deep_urdf(depth_ok + 1));
    // 2 MiB: the default stack of a Rust thread (the binary's main thread has 8 MiB).
    let (r, _, _) = measured(2 << 20, move || {
        carina_kinematics::read_robot(&ok).map(|_| ())
    });
    if let Err(e) = r {
        assert!(!e.to_string().contains("MAX_URDF_DEPTH"), "{e}");
    }
    let (r, _, _) = measured(2 << 20, move || {
        carina_kinematics::read_robot(&over).map(|_| ())
    });
    assert!(r.unwrap_err().to_string().contains("MAX_URDF_DEPTH"));
}

#[test]
fn urdf_size_and_device_files_are_bounded() {
    let (r, cpu, peak) = measured(1 << 20, || {
        carina_kinematics::read_robot(Path::new("/dev/zero"))
    });
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("/dev/zero") && e.contains("MAX_URDF_BYTES"),
        "{e}"
    );
    assert!(cpu < Duration::from_secs(1), "{cpu:?}");
    assert!(
        peak < 3 * carina_kinematics::MAX_URDF_BYTES as usize,
        "{peak}"
    );
}

/// A point-cloud header that lies: clear error naming the file and `field`, < 10 ms, < 5 MB.
fn absurd(name: &str, bytes: &[u8], field: &str) {
    let (name2, bytes2) = (name.to_string(), bytes.to_vec());
    let (r, cpu, peak) = measured(1 << 20, move || {
        read_point_cloud_bytes(Path::new(&name2), &bytes2, &ReadOptions::default()).map(|_| ())
    });
    let e = r.unwrap_err().to_string();
    assert!(e.contains(name) && e.contains(field), "{name}: {e}");
    assert!(cpu < Duration::from_millis(10), "{name}: {cpu:?}");
    assert!(peak < 5 << 20, "{name}: {peak} bytes");
}

const PCD_HEAD: &str = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

#[test]
fn absurd_point_cloud_headers_are_errors_in_under_10_ms_and_5_mb() {
    for data in ["ascii", "binary", "binary_compressed"] {
        let text = format!(
            "{PCD_HEAD}WIDTH 16000000000000000000\nHEIGHT 1\nPOINTS 16000000000000000000\nDATA {data}\n\x01\x00\x00\x00\x00\x00\x10\x00\x00\x00\x00"
        );
        absurd(&format!("huge_{data}.pcd"), text.as_bytes(), "field `");
    }
    // binary_compressed whose size words lie: 1 compressed byte claiming to expand to 1.2 MB.
    let mut lying =
        format!("{PCD_HEAD}WIDTH 100000\nHEIGHT 1\nPOINTS 100000\nDATA binary_compressed\n")
            .into_bytes();
    lying.extend_from_slice(&1u32.to_le_bytes());
    lying.extend_from_slice(&1_200_000u32.to_le_bytes());
    lying.push(0);
    absurd("lying.pcd", &lying, "DATA");
    // Sizes that agree with the header but not with the bytes present.
    let mut short =
        format!("{PCD_HEAD}WIDTH 100000\nHEIGHT 1\nPOINTS 100000\nDATA binary_compressed\n")
            .into_bytes();
    short.extend_from_slice(&4_000_000u32.to_le_bytes());
    short.extend_from_slice(&1_200_000u32.to_le_bytes());
    absurd("short.pcd", &short, "DATA");
    for enc in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let text = format!(
            "ply\nformat {enc} 1.0\nelement vertex 4000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n"
        );
        absurd(&format!("huge_{enc}.ply"), text.as_bytes(), "field `");
    }
    absurd("garbage.pcd", &[0xff; 4096], "field `");
    absurd("garbage.ply", b"ply\n\xff\xfe\n", "field `");
    absurd("truncated.pcd", PCD_HEAD.as_bytes(), "field `");
}

/// A PNG of `w × h` pixels (RGB8): its IHDR chunk, then an empty IDAT (no pixel data).
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc(&ihdr).to_be_bytes());
    png.extend_from_slice(&0u32.to_be_bytes());
    png.extend_from_slice(b"IDAT");
    png.extend_from_slice(&crc(b"IDAT").to_be_bytes());
    png
}

#[test]
fn a_png_claiming_100000_by_100000_pixels_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.png");
    std::fs::write(&p, png_header(100_000, 100_000)).unwrap();
    let q = p.clone();
    let (r, cpu, peak) = measured(1 << 20, move || {
        carina_core::io::capture::read_png(&q, 4, 3).map(|_| ())
    });
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("huge.png") && e.contains("100000 x 100000"),
        "{e}"
    );
    assert!(cpu < Duration::from_millis(10), "{cpu:?}");
    assert!(peak < 5 << 20, "{peak} bytes");
    // An expected size beyond the image limit is refused too (intrinsics are outside data).
    let e = carina_core::io::capture::read_png(&p, 100_000, 100_000)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exceeds the limit"), "{e}");
}

#[test]
fn every_committed_regression_input_passes_its_target() {
    let mut replayed = 0;
    for name in carina_fuzz::targets::NAMES {
        let inputs =
            carina_fuzz::read_inputs(&carina_fuzz::fuzz_dir().join("regressions").join(name));
        if inputs.is_empty() {
            continue;
        }
        let mut t = carina_fuzz::targets::by_name(name).unwrap();
        for (path, bytes) in inputs {
            let e = exec_one(&mut t, &bytes);
            if let Err(f) = e.result {
                panic!("{}: [{}] {}", path.display(), f.kind, f.message);
            }
            replayed += 1;
        }
    }
    eprintln!("replayed {replayed} regression inputs");
}
