//! An answer as the page sends it, checked before anything is applied.

use crate::state::ReviewKind;
use carina_core::{Box2, DetectionClass};
use carina_hal::{Decision, LabeledBox};
use serde::Deserialize;

/// A box as drawn on the page (capture pixels).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxBody {
    class: String,
    min_x_px: f64,
    min_y_px: f64,
    max_x_px: f64,
    max_y_px: f64,
}

/// The request body of `POST /api/decision`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Body {
    review: u64,
    action: String,
    #[serde(default)]
    reason: Option<String>,
    #[serde(default)]
    boxes: Option<Vec<BoxBody>>,
}

/// A checked answer.
#[derive(Debug, Clone)]
pub(crate) struct DecisionBody {
    pub review: u64,
    pub action: String,
    pub reason: Option<String>,
    pub boxes: Option<Vec<LabeledBox>>,
    pub decision: Decision,
}

/// Parses and checks an answer to the pending review (`id`, kind) on an image of `size`
/// pixels; the error says what is wrong, for the page to show.
pub(crate) fn parse_decision(
    body: &[u8],
    pending: Option<(u64, ReviewKind)>,
    (width, height): (u32, u32),
) -> Result<DecisionBody, String> {
    let b: Body = serde_json::from_slice(body).map_err(|e| format!("malformed answer: {e}"))?;
    let Some((id, kind)) = pending else {
        return Err("no review is waiting for an answer".into());
    };
    if b.review != id {
        return Err(format!(
            "review {} is not the one waiting (review {id} is)",
            b.review
        ));
    }
    let reason = b.reason.filter(|r| !r.trim().is_empty());
    if b.action != "boxes" && b.boxes.is_some() {
        return Err(format!(
            "boxes go with action \"boxes\", not {:?}",
            b.action
        ));
    }
    let (decision, boxes) = match b.action.as_str() {
        "approve" => (Decision::Approve, None),
        "reject" => (
            Decision::Reject {
                reason: reason
                    .clone()
                    .unwrap_or_else(|| "rejected at the console".into()),
            },
            None,
        ),
        "boxes" => {
            if kind != ReviewKind::Segmentation {
                return Err("boxes answer only a segmentation review".into());
            }
            let drawn = b.boxes.unwrap_or_default();
            if drawn.is_empty() {
                return Err("`boxes` needs at least one box".into());
            }
            let boxes = drawn
                .iter()
                .enumerate()
                .map(|(n, d)| check_box(n, d, width, height))
                .collect::<Result<Vec<_>, _>>()?;
            (Decision::ReplaceBoxes(boxes.clone()), Some(boxes))
        }
        other => {
            return Err(format!(
                "unknown action {other:?} (approve, reject or boxes)"
            ));
        }
    };
    Ok(DecisionBody {
        review: b.review,
        action: b.action,
        reason,
        boxes,
        decision,
    })
}

fn check_box(n: usize, d: &BoxBody, width: u32, height: u32) -> Result<LabeledBox, String> {
    let class = match d.class.as_str() {
        "trachea" => DetectionClass::Trachea,
        "tumor" => DetectionClass::Tumor,
        other => {
            return Err(format!(
                "box {n}: unknown class {other:?} (trachea or tumor)"
            ));
        }
    };
    let v = [d.min_x_px, d.min_y_px, d.max_x_px, d.max_y_px];
    if v.iter().any(|x| !x.is_finite()) {
        return Err(format!("box {n}: every edge must be a finite number"));
    }
    if d.max_x_px <= d.min_x_px || d.max_y_px <= d.min_y_px {
        return Err(format!(
            "box {n}: empty or negative size ({:.1} × {:.1} px)",
            d.max_x_px - d.min_x_px,
            d.max_y_px - d.min_y_px
        ));
    }
    let (w, h) = (f64::from(width), f64::from(height));
    if d.min_x_px < 0.0 || d.min_y_px < 0.0 || d.max_x_px > w || d.max_y_px > h {
        return Err(format!("box {n}: outside the {width} × {height} px image"));
    }
    Ok(LabeledBox {
        class,
        bbox: Box2 {
            min_x_px: d.min_x_px,
            min_y_px: d.min_y_px,
            max_x_px: d.max_x_px,
            max_y_px: d.max_y_px,
        },
        score: 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEG: Option<(u64, ReviewKind)> = Some((3, ReviewKind::Segmentation));

    fn parse(s: &str) -> Result<DecisionBody, String> {
        parse_decision(s.as_bytes(), SEG, (100, 80))
    }

    #[test]
    fn good_answers_parse() {
        assert_eq!(
            parse(r#"{"review":3,"action":"approve"}"#)
                .unwrap()
                .decision,
            Decision::Approve
        );
        let r = parse(r#"{"review":3,"action":"reject","reason":"blurred"}"#).unwrap();
        assert_eq!(
            r.decision,
            Decision::Reject {
                reason: "blurred".into()
            }
        );
        let b = parse(
            r#"{"review":3,"action":"boxes","boxes":[{"class":"tumor","min_x_px":1,"min_y_px":2,"max_x_px":30,"max_y_px":40}]}"#,
        )
        .unwrap();
        let Decision::ReplaceBoxes(v) = b.decision else {
            panic!("{b:?}")
        };
        assert_eq!(v[0].class, DetectionClass::Tumor);
        assert_eq!(v[0].score, 1.0);
    }

    #[test]
    fn bad_answers_say_what_is_wrong() {
        let cases = [
            (
                r#"{"review":3,"action":"boxes","boxes":[{"class":"tumor","min_x_px":NaN,"min_y_px":2,"max_x_px":30,"max_y_px":40}]}"#,
                "malformed",
            ),
            (
                r#"{"review":3,"action":"boxes","boxes":[{"class":"tumor","min_x_px":1e999,"min_y_px":2,"max_x_px":30,"max_y_px":40}]}"#,
                "malformed",
            ),
            (
                r#"{"review":3,"action":"boxes","boxes":[{"class":"tumor","min_x_px":30,"min_y_px":2,"max_x_px":10,"max_y_px":40}]}"#,
                "negative size",
            ),
            (
                r#"{"review":3,"action":"boxes","boxes":[{"class":"tumor","min_x_px":10,"min_y_px":2,"max_x_px":130,"max_y_px":40}]}"#,
                "outside the 100 × 80",
            ),
            (
                r#"{"review":3,"action":"boxes","boxes":[{"class":"gripper","min_x_px":1,"min_y_px":2,"max_x_px":30,"max_y_px":40}]}"#,
                "unknown class",
            ),
            (
                r#"{"review":3,"action":"boxes","boxes":[]}"#,
                "at least one box",
            ),
            (r#"{"review":4,"action":"approve"}"#, "not the one waiting"),
            (r#"{"review":3,"action":"launch"}"#, "unknown action"),
            (
                r#"{"review":3,"action":"approve","boxes":[]}"#,
                "go with action",
            ),
            (r#"{"review":3}"#, "malformed"),
        ];
        for (body, want) in cases {
            let e = parse(body).unwrap_err();
            assert!(e.contains(want), "{body}: {e}");
        }
        let cut = parse_decision(
            br#"{"review":3,"action":"boxes","boxes":[{"class":"tumor","min_x_px":1,"min_y_px":2,"max_x_px":30,"max_y_px":40}]}"#,
            Some((3, ReviewKind::Cut)),
            (100, 80),
        )
        .unwrap_err();
        assert!(cut.contains("only a segmentation review"), "{cut}");
        let none = parse_decision(br#"{"review":3,"action":"approve"}"#, None, (100, 80));
        assert!(none.unwrap_err().contains("no review is waiting"));
    }
}
