//! A small SVG writer for the study figure: mean fit time (ms, log scale) against mean RMSE
//! (mm, log scale), every model a grey dot, the Pareto front in red joined by a line and
//! labelled, the chosen model ringed.

use crate::study::StudyResult;
use std::fmt::Write as _;

const W: f64 = 860.0;
const H: f64 = 560.0;
const L: f64 = 80.0;
const R: f64 = 30.0;
const T: f64 = 50.0;
const B: f64 = 70.0;

fn log_range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let (a, b) = (lo.log10(), hi.log10());
    let pad = ((b - a) * 0.06).max(0.05);
    (a - pad, b + pad)
}

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut e = lo.floor() as i32;
    while f64::from(e) <= hi.ceil() {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(e);
            if (lo..=hi).contains(&v.log10()) {
                out.push(v);
            }
        }
        e += 1;
    }
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The study figure as an SVG document.
pub fn study_svg(r: &StudyResult) -> String {
    let t_ms: Vec<f64> = r.models.iter().map(|m| m.mean_fit_time_s * 1e3).collect();
    let e_mm: Vec<f64> = r.models.iter().map(|m| m.mean_rmse_m * 1e3).collect();
    let (x0, x1) = log_range(t_ms.iter().copied());
    let (y0, y1) = log_range(e_mm.iter().copied());
    let px = |v: f64| L + (v.log10() - x0) / (x1 - x0) * (W - L - R);
    let py = |v: f64| H - B - (v.log10() - y0) / (y1 - y0) * (H - T - B);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="28" text-anchor="middle" font-size="16">Surface models: fit time vs RMSE ({} clouds, mean)</text>"#,
        W / 2.0,
        r.rows.len() / r.models.len().max(1)
    );
    let _ = writeln!(
        s,
        r#"<rect x="{L}" y="{T}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        W - L - R,
        H - T - B
    );
    for v in ticks(x0, x1) {
        let x = px(v);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{T}" x2="{x:.1}" y2="{}" stroke="#ddd"/><text x="{x:.1}" y="{}" text-anchor="middle">{v}</text>"##,
            H - B,
            H - B + 18.0
        );
    }
    for v in ticks(y0, y1) {
        let y = py(v);
        let _ = writeln!(
            s,
            r##"<line x1="{L}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{v}</text>"##,
            W - R,
            L - 6.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">median fit time per cloud (ms, log)</text>"#,
        (L + W - R) / 2.0,
        H - 25.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(22,{}) rotate(-90)" text-anchor="middle">mean RMSE (mm, log)</text>"#,
        (T + H - B) / 2.0
    );
    for (k, m) in r.models.iter().enumerate() {
        if t_ms[k].is_finite() && e_mm[k].is_finite() && !m.on_front {
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="3" fill="#999"><title>{} {:.4} mm {:.3} ms</title></circle>"##,
                px(t_ms[k]),
                py(e_mm[k]),
                m.model,
                e_mm[k],
                t_ms[k]
            );
        }
    }
    let pts: Vec<String> = r
        .front
        .iter()
        .map(|&k| format!("{:.1},{:.1}", px(t_ms[k]), py(e_mm[k])))
        .collect();
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#c00" stroke-width="1.5"/>"##,
        pts.join(" ")
    );
    for &k in &r.front {
        let (x, y) = (px(t_ms[k]), py(e_mm[k]));
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="4.5" fill="#c00"><title>{} {:.4} mm {:.3} ms</title></circle><text x="{:.1}" y="{:.1}" fill="#c00">{}</text>"##,
            r.models[k].model,
            e_mm[k],
            t_ms[k],
            x + 6.0,
            y - 6.0,
            esc(&r.models[k].model.name())
        );
    }
    if let Some(c) = &r.choice {
        let (x, y) = (px(t_ms[c.index]), py(e_mm[c.index]));
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="9" fill="none" stroke="#06c" stroke-width="2"/><text x="{:.1}" y="{:.1}" fill="#06c" font-weight="bold">chosen: {}</text>"##,
            x + 10.0,
            y + 18.0,
            esc(&c.model.name())
        );
    }
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" fill="#c00">red: Pareto front</text><text x="{}" y="{}" fill="#999">grey: dominated</text>"##,
        W - R - 170.0,
        T + 18.0,
        W - R - 170.0,
        T + 34.0
    );
    s.push_str("</svg>\n");
    s
}
