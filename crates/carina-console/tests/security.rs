//! Who may act on the console: the run's token, this console's origin and host; malformed
//! answers are refused with a clear error and change nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_console::testing::{first_event, request};
use carina_console::{Console, ConsoleOptions, ReviewKind};
use carina_core::{Box2, CameraIntrinsics, DetectionClass, LabeledBox, Pose, RgbdFrame};
use carina_hal::{Decision, Interrupt, SegmentationReview, Supervisor};
use std::time::{Duration, Instant};

fn frame() -> RgbdFrame {
    let k = CameraIntrinsics {
        width_px: 100,
        height_px: 80,
        fx_px: 120.0,
        fy_px: 120.0,
        cx_px: 50.0,
        cy_px: 40.0,
    };
    RgbdFrame::new(
        vec![[90, 60, 60]; 8000],
        vec![0.5; 8000],
        k,
        Pose::identity(),
        0.0,
    )
    .unwrap()
}

fn detection() -> LabeledBox {
    LabeledBox {
        class: DetectionClass::Tumor,
        bbox: Box2 {
            min_x_px: 10.0,
            min_y_px: 10.0,
            max_x_px: 40.0,
            max_y_px: 30.0,
        },
        score: 0.42,
    }
}

/// Asks a segmentation review on a thread; returns its answer.
fn ask(console: &Console) -> std::thread::JoinHandle<Decision> {
    let sup = console.supervisor();
    std::thread::spawn(move || {
        let f = frame();
        let d = [detection()];
        sup.review_segmentation(&SegmentationReview {
            cycle: 0,
            frame: &f,
            detections: &d,
            score_threshold: 0.7,
            flags: &[],
        })
    })
}

fn wait_pending(console: &Console) -> u64 {
    let t0 = Instant::now();
    loop {
        if let Some((ReviewKind::Segmentation, id)) = console.pending() {
            return id;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "no review came up");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn every_request_without_the_token_or_from_elsewhere_is_refused_and_logged() {
    let interrupt = Interrupt::new();
    let console = Console::start(ConsoleOptions::default(), interrupt.clone()).unwrap();
    let addr = console.addr();
    let token = console.token().to_string();
    let _review = ask(&console);
    let id = wait_pending(&console);
    let approve = format!(r#"{{"review":{id},"action":"approve"}}"#);
    let reads = [
        "/",
        "/api/state",
        "/api/events",
        "/capture.png",
        "/overlay.png",
    ];
    let actions = [("/api/decision", approve.as_str()), ("/api/stop", "")];
    let own_origin = format!("http://{addr}");
    let mut refused = 0;
    // No token, a wrong token.
    for bad in [None, Some("0123456789abcdef0123456789abcdef")] {
        for path in reads {
            let p = match bad {
                Some(t) => format!("{path}?token={t}"),
                None => path.to_string(),
            };
            let r = request(addr, "GET", &p, &[], "");
            assert_eq!(r.status, 403, "GET {p}: {r:?}");
            refused += 1;
        }
        for (path, body) in actions {
            let mut h = vec![("Origin", own_origin.as_str())];
            if let Some(t) = bad {
                h.push(("X-Carina-Token", t));
            }
            let r = request(addr, "POST", path, &h, body);
            assert_eq!(r.status, 403, "POST {path}: {r:?}");
            assert!(r.body.contains("token"), "{r:?}");
            refused += 1;
        }
    }
    // The right token from another origin, for another host, or sent cross-site.
    let forged: [&[(&str, &str)]; 3] = [
        &[("Origin", "http://evil.example")],
        &[("Host", "evil.example:80")],
        &[("Sec-Fetch-Site", "cross-site")],
    ];
    for extra in forged {
        for (path, body) in actions {
            let mut h = vec![("X-Carina-Token", token.as_str())];
            h.extend_from_slice(extra);
            let r = request(addr, "POST", path, &h, body);
            assert_eq!(r.status, 403, "POST {path} with {extra:?}: {r:?}");
            refused += 1;
        }
    }
    // A page of another site reading the state with the token in its URL.
    let r = request(
        addr,
        "GET",
        &format!("/api/state?token={token}"),
        &[("Origin", "http://evil.example")],
        "",
    );
    assert_eq!(r.status, 403, "{r:?}");
    refused += 1;
    // Nothing was applied: the review still waits, the run was not stopped.
    assert_eq!(console.pending(), Some((ReviewKind::Segmentation, id)));
    assert!(!interrupt.is_raised());
    let log: Vec<_> = console
        .record()
        .into_iter()
        .filter(|e| e.what == "refused")
        .collect();
    assert_eq!(log.len(), refused, "{log:?}");
    assert!(log.iter().all(|e| e.reason.is_some()));

    // With the token every read works.
    for path in ["/", "/api/state", "/capture.png"] {
        let r = request(addr, "GET", &format!("{path}?token={token}"), &[], "");
        assert_eq!(r.status, 200, "GET {path}: {r:?}");
    }
    let ev = first_event(addr, &format!("/api/events?token={token}"));
    let state: serde_json::Value = serde_json::from_str(&ev).unwrap();
    assert_eq!(state["pending"]["kind"], "segmentation", "{state}");
    assert_eq!(state["boxes"][0]["score"], 0.42, "{state}");
    let flags = state["pending"]["flags"].as_array().unwrap();
    for want in ["no trachea box", "tumor score 0.42 below 0.70"] {
        assert!(
            flags.iter().any(|f| f.as_str().unwrap().contains(want)),
            "{state}"
        );
    }
}

#[test]
fn malformed_boxes_are_a_clear_error_and_a_good_answer_is_recorded() {
    let console = Console::start(ConsoleOptions::default(), Interrupt::new()).unwrap();
    let addr = console.addr();
    let token = console.token().to_string();
    let review = ask(&console);
    let id = wait_pending(&console);
    let origin = format!("http://{addr}");
    let h = [
        ("X-Carina-Token", token.as_str()),
        ("Origin", origin.as_str()),
    ];
    let boxes = |b: &str| format!(r#"{{"review":{id},"action":"boxes","boxes":[{b}]}}"#);
    for (b, want) in [
        (
            r#"{"class":"tumor","min_x_px":NaN,"min_y_px":1,"max_x_px":9,"max_y_px":9}"#,
            "malformed",
        ),
        (
            r#"{"class":"tumor","min_x_px":20,"min_y_px":1,"max_x_px":9,"max_y_px":9}"#,
            "negative size",
        ),
        (
            r#"{"class":"tumor","min_x_px":20,"min_y_px":1,"max_x_px":190,"max_y_px":9}"#,
            "outside the 100 × 80 px image",
        ),
    ] {
        let r = request(addr, "POST", "/api/decision", &h, &boxes(b));
        assert_eq!(r.status, 400, "{b}: {r:?}");
        assert!(r.body.contains(want), "{b}: {r:?}");
    }
    // An answer to a review that is not the one waiting.
    let r = request(
        addr,
        "POST",
        "/api/decision",
        &h,
        &format!(r#"{{"review":{},"action":"approve"}}"#, id + 7),
    );
    assert_eq!(r.status, 400, "{r:?}");
    assert_eq!(console.pending(), Some((ReviewKind::Segmentation, id)));
    assert!(
        !review.is_finished(),
        "a refused answer reached the workflow"
    );

    let good =
        boxes(r#"{"class":"trachea","min_x_px":2,"min_y_px":3,"max_x_px":98,"max_y_px":77}"#);
    let r = request(addr, "POST", "/api/decision", &h, &good);
    assert_eq!(r.status, 200, "{r:?}");
    let Decision::ReplaceBoxes(b) = review.join().unwrap() else {
        panic!("not the drawn boxes")
    };
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].class, DetectionClass::Trachea);
    assert_eq!(b[0].bbox.max_y_px, 77.0);
    // A second answer to the same review changes nothing.
    let r = request(addr, "POST", "/api/decision", &h, &good);
    assert_eq!(r.status, 400, "{r:?}");
    let rec: Vec<_> = console
        .record()
        .into_iter()
        .filter(|e| e.what == "decision")
        .collect();
    assert_eq!(rec.len(), 1, "{rec:?}");
    assert_eq!(rec[0].detail, "boxes");
    assert_eq!(rec[0].boxes.as_ref().unwrap()[0].bbox.min_x_px, 2.0);
}

#[test]
fn the_stop_button_raises_the_interrupt_and_answers_the_waiting_review() {
    let dir = tempfile::tempdir().unwrap();
    let interrupt = Interrupt::new();
    let console = Console::start(ConsoleOptions::default(), interrupt.clone()).unwrap();
    console
        .record_to(&dir.path().join("console.jsonl"))
        .unwrap();
    let addr = console.addr();
    let token = console.token().to_string();
    let review = ask(&console);
    wait_pending(&console);
    let origin = format!("http://{addr}");
    let r = request(
        addr,
        "POST",
        "/api/stop",
        &[
            ("X-Carina-Token", token.as_str()),
            ("Origin", origin.as_str()),
        ],
        "",
    );
    assert_eq!(r.status, 200, "{r:?}");
    assert!(interrupt.is_raised());
    let d = review.join().unwrap();
    assert!(matches!(d, Decision::Reject { .. }), "{d:?}");
    let file = std::fs::read_to_string(dir.path().join("console.jsonl")).unwrap();
    assert!(
        file.lines().any(|l| l.contains("\"what\":\"stop\"")),
        "{file}"
    );
}

#[test]
fn a_non_loopback_address_needs_the_explicit_permission() {
    let opts = ConsoleOptions {
        bind: "0.0.0.0:0".parse().unwrap(),
        allow_remote: false,
    };
    let e = Console::start(opts, Interrupt::new()).unwrap_err();
    assert!(e.to_string().contains("not a loopback address"), "{e}");
}
