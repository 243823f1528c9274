//! The interactive supervisor: a person at a terminal approves segmentations and cuts.
//!
//! Required on real hardware. Every question has a default of *no*: end of input, a read
//! error, or three unreadable answers in a row reject, so a closed terminal can never approve a
//! cut.

use crate::supervisor::{CutReview, Decision, SegmentationReview, Supervisor, ToolCheckReview};
use carina_core::{Box2, DetectionClass, LabeledBox};
use std::io::{BufRead, Write};
use std::sync::Mutex;

/// How many unreadable answers in a row end in a rejection.
const ATTEMPTS: usize = 3;

/// Where answers come from, a line at a time.
pub trait LineSource: Send {
    /// Appends the next line (with its newline) to `buf`; 0 at end of input.
    fn read_line(&mut self, buf: &mut String) -> std::io::Result<usize>;
}

impl<R: BufRead + Send> LineSource for R {
    fn read_line(&mut self, buf: &mut String) -> std::io::Result<usize> {
        BufRead::read_line(self, buf)
    }
}

/// Standard input, read a line at a time through its one global buffer, so that several
/// prompts (the supervisor, a manual gripper) can share it without one swallowing the other's
/// answers, as two `BufReader`s would.
#[derive(Debug, Default, Clone, Copy)]
pub struct StdinLines;

impl LineSource for StdinLines {
    fn read_line(&mut self, buf: &mut String) -> std::io::Result<usize> {
        std::io::stdin().read_line(buf)
    }
}

/// A supervisor that asks on `output` and reads answers from `input`.
pub struct TerminalSupervisor<R, W> {
    io: Mutex<(R, W)>,
}

impl TerminalSupervisor<StdinLines, std::io::Stderr> {
    /// Questions on standard error, answers from standard input.
    pub fn stdio() -> Self {
        Self::new(StdinLines, std::io::stderr())
    }
}

fn reject(reason: impl Into<String>) -> Decision {
    Decision::Reject {
        reason: reason.into(),
    }
}

fn class_name(c: DetectionClass) -> &'static str {
    match c {
        DetectionClass::Trachea => "trachea",
        DetectionClass::Tumor => "tumor",
    }
}

/// Parses `x0 y0 x1 y1` (pixels) into a box inside a `width × height` image.
fn parse_box(line: &str, width: u32, height: u32) -> Result<Box2, String> {
    let v: Vec<f64> = line
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map_err(|_| format!("`{s}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let [x0, y0, x1, y1] = v[..] else {
        return Err(format!("expected 4 numbers, got {}", v.len()));
    };
    let b = Box2 {
        min_x_px: x0.min(x1),
        min_y_px: y0.min(y1),
        max_x_px: x0.max(x1),
        max_y_px: y0.max(y1),
    };
    if !(b.min_x_px >= 0.0
        && b.min_y_px >= 0.0
        && b.max_x_px <= f64::from(width)
        && b.max_y_px <= f64::from(height))
    {
        return Err(format!("box must lie inside the {width} × {height} image"));
    }
    if b.area_px2() < 4.0 {
        return Err("box is empty".into());
    }
    Ok(b)
}

impl<R: LineSource, W: Write + Send> TerminalSupervisor<R, W> {
    /// A supervisor on the given streams.
    pub fn new(input: R, output: W) -> Self {
        Self {
            io: Mutex::new((input, output)),
        }
    }

    /// Asks `prompt` until `parse` accepts an answer; `None` on end of input, a read error or
    /// after [`ATTEMPTS`] refusals.
    fn ask<T>(&self, prompt: &str, parse: impl Fn(&str) -> Result<T, String>) -> Option<T> {
        let mut io = self.io.lock().unwrap_or_else(|p| p.into_inner());
        let (input, output) = &mut *io;
        for _ in 0..ATTEMPTS {
            let _ = write!(output, "{prompt}");
            let _ = output.flush();
            let mut line = String::new();
            match input.read_line(&mut line) {
                Ok(0) | Err(_) => {
                    let _ = writeln!(output, "\n(no answer: input closed)");
                    return None;
                }
                Ok(_) => {}
            }
            match parse(line.trim()) {
                Ok(v) => return Some(v),
                Err(e) => {
                    let _ = writeln!(output, "  {e}");
                }
            }
        }
        None
    }

    /// A y/n question (`None`: no answer).
    fn ask_yes(&self, prompt: &str) -> Option<bool> {
        self.ask(prompt, |s| match s.to_ascii_lowercase().as_str() {
            "y" | "yes" => Ok(true),
            "n" | "no" => Ok(false),
            _ => Err("answer y or n".into()),
        })
    }

    fn say(&self, text: &str) {
        let mut io = self.io.lock().unwrap_or_else(|p| p.into_inner());
        let _ = writeln!(io.1, "{text}");
    }

    fn draw_boxes(&self, width: u32, height: u32) -> Decision {
        let mut boxes = Vec::new();
        for class in [DetectionClass::Trachea, DetectionClass::Tumor] {
            let prompt = format!(
                "  {} box as x0 y0 x1 y1 in pixels (empty: none): ",
                class_name(class)
            );
            let answer = self.ask(&prompt, |s| {
                if s.is_empty() {
                    Ok(None)
                } else {
                    parse_box(s, width, height).map(Some)
                }
            });
            match answer {
                Some(Some(bbox)) => boxes.push(LabeledBox {
                    class,
                    bbox,
                    score: 1.0,
                }),
                Some(None) => {}
                None => return reject("no boxes drawn"),
            }
        }
        Decision::ReplaceBoxes(boxes)
    }
}

impl<R: LineSource, W: Write + Send> Supervisor for TerminalSupervisor<R, W> {
    fn review_segmentation(&self, review: &SegmentationReview<'_>) -> Decision {
        let i = &review.frame.intrinsics;
        let mut text = format!(
            "cycle {}: detections (score threshold {:.2}):",
            review.cycle, review.score_threshold
        );
        if review.detections.is_empty() {
            text.push_str("\n  none");
        }
        for d in review.detections {
            let b = &d.bbox;
            text.push_str(&format!(
                "\n  {:<8} score {:.2}{}  box {:.0} {:.0} {:.0} {:.0} px",
                class_name(d.class),
                d.score,
                if d.score < review.score_threshold {
                    " (LOW)"
                } else {
                    ""
                },
                b.min_x_px,
                b.min_y_px,
                b.max_x_px,
                b.max_y_px
            ));
        }
        for f in review.flags {
            text.push_str(&format!("\n  FLAG: {}", f.describe()));
        }
        self.say(&text);
        let answer = self.ask("accept [a], draw boxes [d], reject [r]: ", |s| {
            match s.to_ascii_lowercase().as_str() {
                "a" | "accept" => Ok('a'),
                "d" | "draw" => Ok('d'),
                "r" | "reject" => Ok('r'),
                _ => Err("answer a, d or r".into()),
            }
        });
        match answer {
            Some('a') => Decision::Approve,
            Some('d') => self.draw_boxes(i.width_px, i.height_px),
            Some(_) => reject("rejected by the supervisor"),
            None => reject("no answer from the supervisor"),
        }
    }

    fn review_cut(&self, review: &CutReview<'_>) -> Decision {
        let rmse = against(
            review.self_supervision_rmse_m,
            review.threshold_m,
            "n/a (first cut)",
        );
        let executed = against(
            review.executed_cut_rmse_m,
            review.executed_cut_threshold_m,
            "n/a (first cut, or too little of the last kerf in view)",
        );
        let p = review.path;
        self.say(&format!(
            "cycle {}: cut of {:.1} mm at {:.1} mm/s, {:.0} W, {} tool poses; self-supervision RMSE {rmse}; last cut as re-imaged vs planned: RMSE {executed}",
            review.cycle,
            p.length_m() * 1e3,
            p.speed_m_per_s * 1e3,
            p.power_w,
            p.frame_from_tip.len()
        ));
        let answer = self.ask_yes("approve the cut [y], reject and re-image [n]: ");
        match answer {
            Some(true) => Decision::Approve,
            Some(false) => reject("cut rejected by the supervisor"),
            None => reject("no answer from the supervisor"),
        }
    }

    fn review_tool_check(&self, review: &ToolCheckReview) -> Decision {
        self.say(&review.describe());
        if !review.over_limit() {
            return Decision::Approve;
        }
        let answer = self
            .ask_yes("the offset is over the limit: go on anyway [y], stop the procedure [n]: ");
        match answer {
            Some(true) => Decision::Approve,
            Some(false) => reject("stopped by the supervisor after the tool check"),
            None => reject("no answer from the supervisor"),
        }
    }
}

/// `0.42 mm (below the 0.50 mm threshold)`, or `none` when there is no value.
fn against(value_m: Option<f64>, threshold_m: f64, none: &str) -> String {
    value_m.map_or_else(
        || none.to_string(),
        |r| {
            format!(
                "{:.2} mm ({} the {:.2} mm threshold)",
                r * 1e3,
                if r < threshold_m { "below" } else { "ABOVE" },
                threshold_m * 1e3
            )
        },
    )
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use carina_core::{CameraIntrinsics, CutPath, Frame, Pose, RgbdFrame};

    fn frame() -> RgbdFrame {
        let i = CameraIntrinsics {
            width_px: 40,
            height_px: 30,
            fx_px: 50.0,
            fy_px: 50.0,
            cx_px: 20.0,
            cy_px: 15.0,
        };
        RgbdFrame::new(
            vec![[0; 3]; 1200],
            vec![f32::NAN; 1200],
            i,
            Pose::identity(),
            0.0,
        )
        .unwrap()
    }

    fn seg(answers: &str) -> (Decision, String) {
        let f = frame();
        let s = TerminalSupervisor::new(answers.as_bytes(), Vec::new());
        let d = s.review_segmentation(&SegmentationReview {
            cycle: 0,
            frame: &f,
            detections: &[],
            score_threshold: 0.7,
            flags: &[carina_core::PerceptionFlag::NoTrachea],
        });
        let out = String::from_utf8(s.io.into_inner().unwrap().1).unwrap();
        (d, out)
    }

    #[test]
    fn accept_and_reject() {
        let (d, out) = seg("a\n");
        assert_eq!(d, Decision::Approve);
        assert!(out.contains("FLAG: no trachea detected"), "{out}");
        assert!(matches!(seg("r\n").0, Decision::Reject { .. }));
    }

    #[test]
    fn closed_input_and_nonsense_reject() {
        assert!(matches!(seg("").0, Decision::Reject { .. }));
        let (d, out) = seg("yes\nok\nsure\na\n");
        assert!(matches!(d, Decision::Reject { .. }), "three bad answers");
        assert!(out.contains("answer a, d or r"), "{out}");
    }

    #[test]
    fn drawn_boxes_are_checked_against_the_image() {
        let (d, _) = seg("d\n1 2 30 20\n5,5,10,10\n");
        let Decision::ReplaceBoxes(b) = d else {
            panic!("{d:?}")
        };
        assert_eq!(b.len(), 2);
        assert_eq!(b[0].class, DetectionClass::Trachea);
        assert_eq!(b[1].bbox.max_x_px, 10.0);
        assert_eq!(b[1].score, 1.0);
        // Outside the 40 × 30 image three times: no boxes.
        let (d, out) = seg("d\n0 0 50 10\n0 0 10 31\n-1 0 5 5\n");
        assert!(matches!(d, Decision::Reject { .. }), "{d:?}");
        assert!(out.contains("inside the 40 × 30 image"), "{out}");
    }

    #[test]
    fn cut_review_shows_the_rmse_and_needs_a_yes() {
        let path = CutPath {
            frame: Frame::World,
            frame_from_tip: vec![Pose::identity(); 3],
            speed_m_per_s: 0.002,
            power_w: 24.0,
        };
        let ask = |answers: &str, rmse: Option<f64>| {
            let s = TerminalSupervisor::new(answers.as_bytes(), Vec::new());
            let d = s.review_cut(&CutReview {
                cycle: 2,
                path: &path,
                self_supervision_rmse_m: rmse,
                threshold_m: 0.002,
                executed_cut_rmse_m: rmse.map(|r| r / 4.0),
                executed_cut_threshold_m: 0.0005,
            });
            (d, String::from_utf8(s.io.into_inner().unwrap().1).unwrap())
        };
        let (d, out) = ask("y\n", Some(0.003));
        assert_eq!(d, Decision::Approve);
        assert!(
            out.contains("3.00 mm (ABOVE the 2.00 mm threshold)"),
            "{out}"
        );
        assert!(
            out.contains("re-imaged vs planned: RMSE 0.75 mm (ABOVE the 0.50 mm threshold)"),
            "{out}"
        );
        assert!(matches!(ask("n\n", None).0, Decision::Reject { .. }));
        assert!(matches!(ask("", None).0, Decision::Reject { .. }));
    }

    #[test]
    fn a_tool_offset_over_the_limit_needs_a_person() {
        let review = |mm: f64| ToolCheckReview {
            cycle: 0,
            offset_world_m: [mm * 1e-3, 0.0, 0.0],
            sigma_world_m: [2e-5; 3],
            points: 500,
            limit_m: 0.002,
            correcting: true,
        };
        let ask = |answers: &str, mm: f64| {
            let s = TerminalSupervisor::new(answers.as_bytes(), Vec::new());
            let d = s.review_tool_check(&review(mm));
            (d, String::from_utf8(s.io.into_inner().unwrap().1).unwrap())
        };
        // Within the limit: shown, not asked.
        let (d, out) = ask("", 0.8);
        assert_eq!(d, Decision::Approve);
        assert!(
            out.contains("|d| = 0.80 mm") && !out.contains("go on"),
            "{out}"
        );
        // Over it: a person says.
        assert_eq!(ask("y\n", 5.0).0, Decision::Approve);
        assert!(matches!(ask("n\n", 5.0).0, Decision::Reject { .. }));
        assert!(matches!(ask("", 5.0).0, Decision::Reject { .. }));
        // The default (simulated expert, dummies) stops over the limit.
        let auto = crate::dummy::ApproveAll;
        assert!(matches!(
            auto.review_tool_check(&review(5.0)),
            Decision::Reject { .. }
        ));
        assert_eq!(auto.review_tool_check(&review(1.0)), Decision::Approve);
    }
}
