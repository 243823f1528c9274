//! The little CSV the study writes and reads back: comma-separated, a field with a comma, a
//! quote or a line break is quoted (`"` doubled inside), one record per line.

use super::{Result, StudyError};
use std::path::Path;

/// One field, quoted when it must be.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One record as a line (without the line break); line breaks inside fields become spaces.
pub fn line(cells: &[String]) -> String {
    cells
        .iter()
        .map(|c| field(&c.replace(['\n', '\r'], " ")))
        .collect::<Vec<_>>()
        .join(",")
}

/// Splits one line into fields; `None` for an unterminated quote.
pub fn split(line: &str) -> Option<Vec<String>> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => cur.push(c),
            (false, '"') if cur.is_empty() => quoted = true,
            (false, ',') => out.push(std::mem::take(&mut cur)),
            (false, c) => cur.push(c),
        }
    }
    if quoted {
        return None;
    }
    out.push(cur);
    Some(out)
}

/// Reads a CSV file whose header must be `header`: its records, each as long as the header.
pub fn read(path: &Path, header: &[&str]) -> Result<Vec<Vec<String>>> {
    let text = std::fs::read_to_string(path).map_err(|e| StudyError::io(path, e))?;
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default();
    if head != header.join(",") {
        return Err(StudyError::format(
            path,
            "the header is not the study's (written by another version of carina?)",
        ));
    }
    let mut rows = Vec::new();
    for (n, l) in lines.enumerate() {
        if l.is_empty() {
            continue;
        }
        let cells = split(l)
            .filter(|c| c.len() == header.len())
            .ok_or_else(|| {
                StudyError::format(path, format!("line {}: not {} fields", n + 2, header.len()))
            })?;
        rows.push(cells);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_round_trip() {
        let cells: Vec<String> = ["a", "b,c", "say \"hi\"", "", "x\ny"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let l = line(&cells);
        assert!(!l.contains('\n'));
        let back = split(&l).unwrap();
        assert_eq!(back[..4], cells[..4]);
        assert_eq!(back[4], "x y");
        assert_eq!(split("\"open,").as_deref(), None);
    }
}
