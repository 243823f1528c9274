//! `hw check` against two fake controllers: versions, modes and joints are reported, and
//! nothing is written or moved.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_ur::cell::{check, format_report};
use carina_ur::config::CellConfig;
use common::*;
use std::path::Path;
use std::time::Duration;

#[test]
fn hw_check_reports_both_robots_without_moving_them() {
    let (a, b) = (fake(), fake());
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cell.example.toml");
    let mut cfg = CellConfig::load(&p).unwrap();
    // Both fakes are UR10e controllers: the UR5 entry names the UR10e description.
    if let Some(proc) = &mut cfg.procedure {
        proc.ur5_urdf = proc.ur10e_urdf.clone();
    }
    for (r, f) in [(&mut cfg.robots.ur10e, &a), (&mut cfg.robots.ur5, &b)] {
        r.host = f.rtde_addr().ip();
        r.rtde_port = f.rtde_addr().port();
        r.dashboard_port = f.dashboard_addr().port();
        r.script_port = f.script_addr().port();
        r.primary_port = f.primary_addr().port();
    }
    let q_before = (a.q(), b.q());
    let reports = check(&cfg, Duration::from_secs(2));
    assert_eq!(reports.len(), 2);
    for (name, r) in &reports {
        let r = r.as_ref().unwrap();
        let text = format_report(name, r);
        assert!(text.contains("URSoftware 5.11.1"), "{text}");
        assert!(text.contains("controller 5.11.1.108318"), "{text}");
        assert!(text.contains("robot mode RUNNING, safety NORMAL"), "{text}");
        assert_eq!(r.state.actual_q, HOME);
    }
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!((a.q(), b.q()), q_before);
    for f in [&a, &b] {
        f.with_model(|s| {
            assert!(
                s.in_int.iter().all(|v| *v == 0),
                "an input register was written"
            );
            assert_eq!(s.runtime_state, 1, "a program was started");
            assert!(s.loaded.is_none());
        });
    }
    // A robot that is not there is an error naming it, within the timeout.
    cfg.robots.ur5.dashboard_port = 1;
    let t0 = std::time::Instant::now();
    let reports = check(&cfg, Duration::from_millis(500));
    assert!(reports[0].1.is_ok());
    let e = reports[1].1.as_ref().unwrap_err().to_string();
    assert!(e.contains("dashboard") && e.contains(":1"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(3));
}
