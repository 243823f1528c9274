//! End-to-end over HTTP: a two-cut sim trial supervised from the web console. Reject the first
//! segmentation (re-image), draw the boxes on the second, approve the cut, and press stop
//! during the next cycle's cut: the run ends with the cautery off and the arm still, and the
//! record holds each decision. (tests/e2e/console.py does the same in a real browser.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_console::testing::request;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// The parts of the state a failure message needs (not the path and profile arrays).
fn brief(s: &Value) -> String {
    format!(
        "stage {} cycle {} pending {} image {} status {} finished {}",
        s["stage"], s["cycle"], s["pending"], s["image"], s["status"], s["finished"]
    )
}

/// The trial under test, killed if the test ends before it does (it would wait on the
/// console for ever).
struct Trial(std::process::Child);

impl Drop for Trial {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

struct Page {
    addr: SocketAddr,
    token: String,
}

impl Page {
    fn from_url(url: &str) -> Page {
        let rest = url.strip_prefix("http://").unwrap();
        let (addr, q) = rest.split_once("/?token=").unwrap();
        Page {
            addr: addr.parse().unwrap(),
            token: q.to_string(),
        }
    }

    fn state(&self) -> Value {
        let r = request(
            self.addr,
            "GET",
            &format!("/api/state?token={}", self.token),
            &[],
            "",
        );
        assert_eq!(r.status, 200, "{r:?}");
        serde_json::from_str(&r.body).unwrap()
    }

    /// Waits until `ok(state)`; the state then.
    fn wait(&self, what: &str, ok: impl Fn(&Value) -> bool) -> Value {
        let t0 = Instant::now();
        loop {
            let s = self.state();
            if ok(&s) {
                return s;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(300),
                "waited 300 s for {what}; state: {}",
                brief(&s)
            );
            std::thread::sleep(Duration::from_millis(25));
        }
    }

    fn post(&self, path: &str, body: &str) -> u16 {
        let origin = format!("http://{}", self.addr);
        let h = [
            ("X-Carina-Token", self.token.as_str()),
            ("Origin", origin.as_str()),
        ];
        let r = request(self.addr, "POST", path, &h, body);
        assert_eq!(r.status, 200, "POST {path} {body}: {r:?}");
        r.status
    }

    /// Waits for a review of `kind` other than `after`; its id.
    fn review(&self, kind: &str, after: u64) -> (u64, Value) {
        let s = self.wait(kind, |s| {
            s["pending"]["kind"] == kind && s["pending"]["id"].as_u64().unwrap() > after
        });
        (s["pending"]["id"].as_u64().unwrap(), s)
    }

    /// Answers review `id`.
    fn answer(&self, id: u64, action: &str, extra: &str) {
        self.post(
            "/api/decision",
            &format!(r#"{{"review":{id},"action":"{action}"{extra}}}"#),
        );
    }

    /// Approves any tool-check review that comes before the cut review; the cut review's id.
    fn cut_review(&self, after: u64) -> u64 {
        let mut last = after;
        loop {
            let s = self.wait("a cut or tool-check review", |s| {
                let k = &s["pending"]["kind"];
                (k == "cut" || k == "tool_check") && s["pending"]["id"].as_u64().unwrap() > last
            });
            let id = s["pending"]["id"].as_u64().unwrap();
            if s["pending"]["kind"] == "cut" {
                return id;
            }
            self.answer(id, "approve", "");
            last = id;
        }
    }
}

#[test]
fn a_sim_trial_supervised_from_the_console_ends_safely_at_its_stop_button() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut trial = Trial(common::spawn_truth_trial(
        &["--supervisor", "web", "--cuts", "2", "--no-record"],
        &out,
    ));
    let child = &mut trial.0;
    let stdout = BufReader::new(child.stdout.take().unwrap());
    let mut lines = stdout.lines();
    let url = loop {
        let l = lines.next().expect("a console line").unwrap();
        if let Some(u) = l.strip_prefix("console: ") {
            break u.to_string();
        }
    };
    let page = Page::from_url(&url);

    // Cycle 0: re-image once, then segment with boxes drawn around the detector's.
    let (first, s) = page.review("segmentation", 0);
    assert!(s["image"]["capture"].as_bool().unwrap(), "{}", brief(&s));
    page.answer(first, "reject", r#","reason":"test: re-image""#);
    let (second, s) = page.review("segmentation", first);
    let drawn: Vec<String> = s["boxes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let bb = &b["bbox"];
            let f = |k: &str| bb[k].as_f64().unwrap();
            format!(
                r#"{{"class":{},"min_x_px":{},"min_y_px":{},"max_x_px":{},"max_y_px":{}}}"#,
                b["class"],
                f("min_x_px"),
                f("min_y_px"),
                f("max_x_px"),
                f("max_y_px")
            )
        })
        .collect();
    assert_eq!(drawn.len(), 2, "a trachea and a tumor box: {}", s["boxes"]);
    page.answer(
        second,
        "boxes",
        &format!(r#","boxes":[{}]"#, drawn.join(",")),
    );
    let cut = page.cut_review(second);
    let s = page.state();
    assert!(s["path_px"].as_array().unwrap().len() > 10, "{}", brief(&s));
    assert!(s["profile"].as_array().unwrap().len() > 10, "{}", brief(&s));
    assert!(s["image"]["overlay"].as_bool().unwrap(), "{}", brief(&s));
    page.answer(cut, "approve", "");

    // Cycle 1: accept, approve, and stop once the cut runs with the cautery on.
    let (seg1, _) = page.review("segmentation", cut);
    page.answer(seg1, "approve", "");
    let cut1 = page.cut_review(seg1);
    page.answer(cut1, "approve", "");
    page.wait("cycle 1's cut with the cautery on", |s| {
        s["cycle"] == 1
            && s["stage"] == "resect"
            && s["status"]["cautery_power_w"].as_f64().unwrap_or(0.0) > 0.0
    });
    page.post("/api/stop", "");
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(!status.success(), "a stopped run is not a success: {err}");

    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["supervisor"], "web console");
    assert_eq!(
        summary["workflow"]["ended"]["kind"], "interrupted",
        "{summary}"
    );
    assert_eq!(summary["workflow"]["cuts"], 1, "{summary}");
    let fin = &summary["final_state"];
    assert_eq!(fin["cautery_power_w"].as_f64(), Some(0.0), "{fin}");
    assert!(
        fin["ur10e_joint_speed_rad_per_s"].as_f64().unwrap() < 1e-4,
        "{fin}"
    );
    // The record: each decision, the boxes drawn, the stop.
    let rec: Vec<Value> = std::fs::read_to_string(out.join("console.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let decisions: Vec<(&str, u64)> = rec
        .iter()
        .filter(|e| e["what"] == "decision")
        .map(|e| (e["detail"].as_str().unwrap(), e["review"].as_u64().unwrap()))
        .collect();
    assert!(
        decisions.starts_with(&[("reject", first), ("boxes", second)]),
        "{rec:?}"
    );
    assert!(decisions.contains(&("approve", cut)), "{rec:?}");
    assert!(decisions.contains(&("approve", cut1)), "{rec:?}");
    let boxes = rec.iter().find(|e| e["detail"] == "boxes").unwrap();
    assert_eq!(boxes["boxes"].as_array().unwrap().len(), 2, "{boxes}");
    assert!(rec.iter().any(|e| e["what"] == "stop"), "{rec:?}");
    assert_eq!(rec.iter().filter(|e| e["what"] == "refused").count(), 0);
    // The workflow's own record agrees: cycle 0 took two snapshots, one rejection, and
    // segmented with the boxes drawn.
    let csv = std::fs::read_to_string(out.join("cycles.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row0: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| row0[head.iter().position(|h| *h == name).unwrap()];
    assert_eq!(col("images"), "2", "{csv}");
    assert_eq!(col("rejections"), "1", "{csv}");
    assert_eq!(col("boxes_from_supervisor"), "true", "{csv}");
}
