//! A small tag-nesting scanner that locates XML errors (line, column, element) — the URDF
//! parser reports improper nesting without a position.

/// Describes the first nesting problem in `text` (`line L, column C: …`), or `None` if the
/// tags balance.
pub(crate) fn locate_nesting_error(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut stack: Vec<(String, usize)> = Vec::new();
    let mut i = 0;
    let pos = |at: usize| {
        let before = &text[..at];
        let line = before.matches('\n').count() + 1;
        let col = before.rfind('\n').map_or(at, |n| at - n - 1) + 1;
        (line, col)
    };
    while let Some(off) = text[i..].find('<') {
        let start = i + off;
        let rest = &text[start..];
        let skip_to = |end: &str| rest.find(end).map(|e| start + e + end.len());
        let next = if rest.starts_with("<!--") {
            skip_to("-->")
        } else if rest.starts_with("<![CDATA[") {
            skip_to("]]>")
        } else if rest.starts_with("<?") || rest.starts_with("<!") {
            skip_to(">")
        } else {
            let Some(end) = rest.find('>') else {
                let (l, c) = pos(start);
                return Some(format!(
                    "line {l}, column {c}: tag is never closed with `>`"
                ));
            };
            let inner = &rest[1..end];
            let closing = inner.starts_with('/');
            let self_closing = inner.ends_with('/');
            let name: String = inner
                .trim_start_matches('/')
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/' && *c != '>')
                .collect();
            if closing {
                match stack.pop() {
                    Some((open, _)) if open == name => {}
                    Some((open, at)) => {
                        let (l, c) = pos(start);
                        let (ol, oc) = pos(at);
                        return Some(format!(
                            "line {l}, column {c}: closing tag </{name}> does not match <{open}> opened at line {ol}, column {oc}"
                        ));
                    }
                    None => {
                        let (l, c) = pos(start);
                        return Some(format!(
                            "line {l}, column {c}: closing tag </{name}> without an opening tag"
                        ));
                    }
                }
            } else if !self_closing {
                stack.push((name, start));
            }
            Some(start + end + 1)
        };
        let Some(n) = next else {
            let (l, c) = pos(start);
            return Some(format!(
                "line {l}, column {c}: unterminated comment, CDATA or declaration"
            ));
        };
        i = n;
        if i >= bytes.len() {
            break;
        }
    }
    stack.pop().map(|(open, at)| {
        let (l, c) = pos(at);
        format!("line {l}, column {c}: element <{open}> is never closed")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_mismatched_and_unclosed_tags() {
        assert_eq!(locate_nesting_error("<a><!-- <x> --><b/></a>"), None);
        let m =
            locate_nesting_error("<robot>\n  <joint name=\"j\">\n  </jointt>\n</robot>").unwrap();
        assert!(
            m.contains("line 3, column 3") && m.contains("</jointt>") && m.contains("<joint>"),
            "{m}"
        );
        let m = locate_nesting_error("<robot><link name=\"a\">").unwrap();
        assert!(m.contains("<link>") && m.contains("never closed"), "{m}");
    }
}
