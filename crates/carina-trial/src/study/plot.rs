//! The study's SVG plots, written by hand (no plotting dependency): histograms and a scatter
//! plot with the identity line. Every number is printed with fixed decimals, so the same rows
//! give the same bytes.

use std::fmt::Write as _;

const W: f64 = 640.0;
const H: f64 = 400.0;
const LEFT: f64 = 60.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 50.0;
const COLORS: [&str; 3] = ["#3b6ea8", "#d0743c", "#5a9e4b"];

/// A named series of values.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// The values.
    pub values: Vec<f64>,
}

fn head(title: &str, xlabel: &str, ylabel: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        W / 2.0,
        esc(title)
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        LEFT + (W - LEFT - RIGHT) / 2.0,
        H - 12.0,
        esc(xlabel)
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
        TOP + (H - TOP - BOTTOM) / 2.0,
        TOP + (H - TOP - BOTTOM) / 2.0,
        esc(ylabel)
    );
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `[lo, hi]` of the values, widened when they are all equal.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

fn axes(s: &mut String, x: (f64, f64), y: (f64, f64)) {
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, H - BOTTOM, TOP);
    let _ = writeln!(
        s,
        r#"<path d="M{x0:.1},{y1:.1} V{y0:.1} H{x1:.1}" stroke="black" fill="none"/>"#
    );
    for i in 0..=4 {
        let t = f64::from(i) / 4.0;
        let px = x0 + t * (x1 - x0);
        let py = y0 + t * (y1 - y0);
        let _ = writeln!(
            s,
            r#"<text x="{px:.1}" y="{:.1}" text-anchor="middle">{:.1}</text>"#,
            y0 + 16.0,
            x.0 + t * (x.1 - x.0)
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{:.1}</text>"#,
            x0 - 6.0,
            py + 4.0,
            y.0 + t * (y.1 - y.0)
        );
    }
}

fn legend(s: &mut String, labels: &[&str]) {
    for (i, l) in labels.iter().enumerate() {
        let y = TOP + 8.0 + 16.0 * i as f64;
        let x = W - RIGHT - 220.0;
        let _ = writeln!(
            s,
            r#"<rect x="{x:.1}" y="{:.1}" width="10" height="10" fill="{}"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            y - 9.0,
            COLORS[i % COLORS.len()],
            x + 14.0,
            y,
            esc(l)
        );
    }
}

/// A histogram of each series over common bins (bars side by side within a bin).
pub fn histogram(title: &str, xlabel: &str, series: &[Series], bins: usize) -> String {
    let bins = bins.max(1);
    let (lo, hi) = range(series.iter().flat_map(|s| s.values.iter().copied()));
    let width = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = series
        .iter()
        .map(|s| {
            let mut c = vec![0; bins];
            for v in &s.values {
                let b = (((v - lo) / width).floor().max(0.0) as usize).min(bins - 1);
                c[b] += 1;
            }
            c
        })
        .collect();
    let top = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64;
    let mut s = head(title, xlabel, "runs");
    axes(&mut s, (lo, hi), (0.0, top));
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, H - BOTTOM, TOP);
    let bin_px = (x1 - x0) / bins as f64;
    let bar_px = bin_px * 0.9 / series.len().max(1) as f64;
    for (k, c) in counts.iter().enumerate() {
        for (b, n) in c.iter().enumerate() {
            if *n == 0 {
                continue;
            }
            let h = (*n as f64 / top) * (y0 - y1);
            let x = x0 + b as f64 * bin_px + bin_px * 0.05 + k as f64 * bar_px;
            let _ = writeln!(
                s,
                r#"<rect x="{x:.2}" y="{:.2}" width="{bar_px:.2}" height="{h:.2}" fill="{}"><title>{n}</title></rect>"#,
                y0 - h,
                COLORS[k % COLORS.len()]
            );
        }
    }
    legend(&mut s, &series.iter().map(|s| s.label).collect::<Vec<_>>());
    s.push_str("</svg>\n");
    s
}

/// A scatter plot of `(x, y)` points with the line y = x.
pub fn scatter(title: &str, xlabel: &str, ylabel: &str, points: &[(f64, f64)]) -> String {
    let (lo, hi) = range(points.iter().flat_map(|p| [p.0, p.1]));
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let mut s = head(title, xlabel, ylabel);
    axes(&mut s, (lo, hi), (lo, hi));
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, H - BOTTOM, TOP);
    let px = |v: f64| x0 + (v - lo) / (hi - lo) * (x1 - x0);
    let py = |v: f64| y0 - (v - lo) / (hi - lo) * (y0 - y1);
    let _ = writeln!(
        s,
        r##"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#999" stroke-dasharray="4 3"/>"##,
        px(lo),
        py(lo),
        px(hi),
        py(hi)
    );
    for (x, y) in points {
        let _ = writeln!(
            s,
            r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="{}" fill-opacity="0.7"/>"#,
            px(*x),
            py(*y),
            COLORS[0]
        );
    }
    legend(&mut s, &["runs (dashed: y = x)"]);
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_histogram_draws_one_bar_per_filled_bin() {
        let svg = histogram(
            "t",
            "x",
            &[Series {
                label: "a",
                values: vec![0.0, 0.1, 9.9, 10.0],
            }],
            10,
        );
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        // Bins 0 and 9 hold two values each; the rest are empty.
        assert_eq!(svg.matches("<title>2</title>").count(), 2, "{svg}");
        assert_eq!(svg.matches("<rect x=").count(), 2 + 1, "bars + legend");
    }

    #[test]
    fn a_scatter_draws_every_point() {
        let svg = scatter("t", "x", "y", &[(1.0, 1.0), (2.0, 3.0), (5.0, 4.0)]);
        assert_eq!(svg.matches("<circle").count(), 3);
        // Equal values do not divide by zero.
        let one = scatter("t", "x", "y", &[(1.0, 1.0)]);
        assert!(!one.contains("NaN"), "{one}");
    }
}
