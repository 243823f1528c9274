//! Small iterative XML scanners: one enforces the URDF bounds before the (recursive) URDF
//! parser sees the text, one locates nesting errors (line, column, element) — the URDF parser
//! reports improper nesting without a position. Neither recurses, whatever the input.

use crate::urdf_load::{MAX_URDF_DEPTH, MAX_URDF_ELEMENTS, MAX_URDF_PI_BYTES};

/// Line and column (1-based, columns in bytes) of byte offset `at`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..at.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(at, |n| at - n - 1)
        + 1;
    (line, col)
}

/// End (exclusive) of the tag starting at `start` (`<…>`), skipping `>` inside quoted
/// attribute values; `None` if the text ends first or a `<` comes first (XML allows no `<`
/// in a tag, quoted or not), so that no scan runs past the next tag and a scan of every tag
/// stays linear in the text, whatever its quotes.
fn tag_end(bytes: &[u8], start: usize) -> Option<usize> {
    let mut quote = None;
    for (i, &b) in bytes.iter().enumerate().skip(start + 1) {
        match (quote, b) {
            (_, b'<') => return None,
            (None, b'"' | b'\'') => quote = Some(b),
            (Some(q), _) if b == q => quote = None,
            (None, b'>') => return Some(i + 1),
            _ => {}
        }
    }
    None
}

/// Why [`check_bounds`] refused a text before the URDF parser saw it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Refusal {
    /// A URDF bound is broken (the message names the limit and the line/column).
    Limit(String),
    /// The text is not XML at a point the scan must understand to count what follows: a
    /// comment, CDATA section or processing instruction that never ends, or a tag without a
    /// name. Left to the parser, either hid the rest of the text from the bounds (and the
    /// parser spent seconds on what it hid).
    Malformed(String),
}

/// Can `b` start an XML element name (ASCII letter, `_`, `:`, or any non-ASCII byte)?
fn starts_name(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_' || b == b':' || b >= 0x80
}

/// Does the tag at `start` (`<` or `</`) have an element name right after it?
fn starts_element_name(bytes: &[u8], start: usize) -> bool {
    let name_at = start + 1 + usize::from(bytes.get(start + 1) == Some(&b'/'));
    bytes.get(name_at).copied().is_some_and(starts_name)
}

/// Which URDF bound `text` breaks, if any: a DTD (`<!DOCTYPE` with an internal subset, or any
/// `<!ENTITY` declaration — the way to an entity-expansion bomb), element nesting deeper than
/// [`MAX_URDF_DEPTH`], or more than [`MAX_URDF_ELEMENTS`] elements; or the text is malformed
/// where the scan must read it ([`Refusal::Malformed`]). The message names the limit or the
/// fault and the line/column. One pass, no recursion, memory independent of the depth.
pub(crate) fn check_bounds(text: &str) -> Option<Refusal> {
    let bytes = text.as_bytes();
    let (mut depth, mut elements, mut i) = (0usize, 0usize, 0usize);
    while let Some(off) = bytes[i..].iter().position(|&b| b == b'<') {
        let start = i + off;
        let rest = &bytes[start..];
        let find = |pat: &[u8]| {
            rest.windows(pat.len())
                .position(|w| w == pat)
                .map(|e| start + e + pat.len())
        };
        let unterminated = |what: &str| {
            let (l, c) = line_col(text, start);
            Some(Refusal::Malformed(format!(
                "line {l}, column {c}: {what} that never ends"
            )))
        };
        let next = if rest.starts_with(b"<!--") {
            match find(b"-->") {
                Some(n) => n,
                None => return unterminated("comment `<!--`"),
            }
        } else if rest.starts_with(b"<![CDATA[") {
            match find(b"]]>") {
                Some(n) => n,
                None => return unterminated("CDATA section `<![CDATA[`"),
            }
        } else if rest.starts_with(b"<?") {
            match find(b"?>") {
                Some(n) if n - start > MAX_URDF_PI_BYTES => {
                    let (l, c) = line_col(text, start);
                    return Some(Refusal::Limit(format!(
                        "line {l}, column {c}: a processing instruction of {} bytes (limit MAX_URDF_PI_BYTES, {MAX_URDF_PI_BYTES})",
                        n - start
                    )));
                }
                Some(n) => n,
                None => return unterminated("processing instruction `<?`"),
            }
        } else if rest.starts_with(b"<!") {
            let decl: String = text[start..]
                .chars()
                .take(9)
                .collect::<String>()
                .to_ascii_uppercase();
            let end = tag_end(bytes, start).unwrap_or(bytes.len());
            if decl.starts_with("<!ENTITY") || bytes[start..end].contains(&b'[') {
                // Located only here: a line count from the start for every declaration
                // would make a text of many `<!` quadratic.
                let (l, c) = line_col(text, start);
                return Some(Refusal::Limit(format!(
                    "line {l}, column {c}: document type definitions and entity declarations are not accepted in URDF (limit: no DTD, no `<!ENTITY`)"
                )));
            }
            end
        } else {
            // A malformed tag (a quote that never closes, a `<` inside; the parser will refuse
            // it) must not end the scan: the elements after it still count toward the
            // bounds, or a deep nest behind one stray `"` reaches the parser unchecked. Such
            // a tag ends where the next one begins.
            if !starts_element_name(bytes, start) {
                let (l, c) = line_col(text, start);
                return Some(Refusal::Malformed(format!(
                    "line {l}, column {c}: tag without an element name right after `<`"
                )));
            }
            let Some(end) = tag_end(bytes, start).or_else(|| {
                bytes[start + 1..]
                    .iter()
                    .position(|&b| b == b'<')
                    .map(|e| start + 1 + e)
            }) else {
                // The last tag never closes: the parser refuses it, and nothing follows.
                return None;
            };
            let inner = &bytes[start + 1..(end - 1).max(start + 1)];
            if inner.first() == Some(&b'/') {
                depth = depth.saturating_sub(1);
            } else {
                elements += 1;
                if elements > MAX_URDF_ELEMENTS {
                    let (l, c) = line_col(text, start);
                    return Some(Refusal::Limit(format!(
                        "line {l}, column {c}: more than {MAX_URDF_ELEMENTS} elements (limit MAX_URDF_ELEMENTS)"
                    )));
                }
                if inner.last() != Some(&b'/') {
                    depth += 1;
                    if depth > MAX_URDF_DEPTH {
                        let (l, c) = line_col(text, start);
                        return Some(Refusal::Limit(format!(
                            "line {l}, column {c}: elements nested deeper than {MAX_URDF_DEPTH} levels (limit MAX_URDF_DEPTH)"
                        )));
                    }
                }
            }
            end
        };
        i = next;
        if i >= bytes.len() {
            break;
        }
    }
    None
}

/// Describes the first nesting problem in `text` (`line L, column C: …`), or `None` if the
/// tags balance.
pub(crate) fn locate_nesting_error(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut stack: Vec<(String, usize)> = Vec::new();
    let mut i = 0;
    let pos = |at: usize| line_col(text, at);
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
            if !starts_element_name(bytes, start) {
                // `<>`, `</ name>` or `<<name`: XML wants a name right after `<` or `</`.
                let (l, c) = pos(start);
                return Some(format!(
                    "line {l}, column {c}: tag without an element name right after `<`"
                ));
            }
            // Where the tag's `>` is, skipping any inside quoted values, as the parser does.
            let Some(end) = tag_end(bytes, start).map(|e| e - 1 - start) else {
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

/// Locates a value the URDF deserializer quotes without a position (`invalid type: string
/// "camera_body", expected a sequence`): `line L, column C: the value "camera_body"`, at its
/// first occurrence in `text`, or `None` when the message quotes no value found there.
pub(crate) fn locate_quoted_value(text: &str, message: &str) -> Option<String> {
    if let Some(at) = locate_characters(text, message) {
        return Some(at);
    }
    let (_, after) = message.split_once(" \"")?;
    let value = unescape_debug(after)?;
    if value.is_empty() {
        return locate_empty_attribute(text);
    }
    let at = text
        .find(&value)
        .or_else(|| find_decoded_attribute(text, &value))?;
    let (l, c) = line_col(text, at);
    Some(format!("line {l}, column {c}: the value {value:?}"))
}

/// Where an attribute value that reads `value` once its character references are decoded
/// (`cam&#x41;era` for `camAera`) starts in `text`.
fn find_decoded_attribute(text: &str, value: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut i = 0;
    while let Some(off) = bytes[i..].iter().position(|&b| b == b'=') {
        let at = i + off + 1;
        i = at;
        let Some(&q @ (b'"' | b'\'')) = bytes.get(at) else {
            continue;
        };
        let len = bytes[at + 1..].iter().position(|&b| b == q)?;
        let raw = &text[at + 1..at + 1 + len];
        if raw.contains('&') && decode_references(raw).as_deref() == Some(value) {
            return Some(at + 1);
        }
        i = at + 1 + len;
    }
    None
}

/// `raw` with XML's predefined entities and character references decoded; `None` for an
/// unknown or unterminated one.
fn decode_references(raw: &str) -> Option<String> {
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let semi = rest[amp..].find(';')? + amp;
        let name = &rest[amp + 1..semi];
        out.push(match name {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = match name.strip_prefix("#x").or_else(|| name.strip_prefix("#X")) {
                    Some(hex) => u32::from_str_radix(hex, 16).ok()?,
                    None => name.strip_prefix('#')?.parse().ok()?,
                };
                char::from_u32(code)?
            }
        });
        rest = &rest[semi + 1..];
    }
    out.push_str(rest);
    Some(out)
}

/// Locates stray text the XML reader names as `found Characters(…)` where it expected a tag
/// (`line L, column C: text `…` where an element or its end was expected`).
fn locate_characters(text: &str, message: &str) -> Option<String> {
    let (_, after) = message.split_once("Characters(")?;
    let content = after[..after.rfind(')')?].trim();
    // The reader may have folded white space: look for the content's first line.
    let first = content.lines().next()?.trim();
    if first.is_empty() {
        return None;
    }
    let at = text.find(first)?;
    let (l, c) = line_col(text, at);
    Some(format!(
        "line {l}, column {c}: text {first:?} where an element or its end was expected"
    ))
}

/// The string a Rust `{:?}` wrote, read up to its closing quote (serde quotes a value that
/// way: `string "/>\net"`); `None` when it does not close or an escape is not one `{:?}`
/// writes.
fn unescape_debug(quoted: &str) -> Option<String> {
    let mut out = String::new();
    let mut chars = quoted.chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(out),
            '\\' => out.push(match chars.next()? {
                'n' => '\n',
                'r' => '\r',
                't' => '\t',
                '0' => '\0',
                c @ ('\\' | '"' | '\'') => c,
                'u' => {
                    let rest: String = chars.by_ref().take_while(|c| *c != '}').collect();
                    char::from_u32(u32::from_str_radix(rest.strip_prefix('{')?, 16).ok()?)?
                }
                _ => return None,
            }),
            c => out.push(c),
        }
    }
    None
}

/// The first attribute with an empty value (`line L, column C: attribute `link` is empty`):
/// where the deserializer quotes an empty string, that is the value it means.
fn locate_empty_attribute(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let at = ["=\"\"", "=''"]
        .iter()
        .filter_map(|pat| text.find(pat))
        .min()?;
    let start = bytes[..at]
        .iter()
        .rposition(|b| b.is_ascii_whitespace() || *b == b'<')
        .map_or(0, |k| k + 1);
    let name = &text[start..at];
    let (l, c) = line_col(text, start);
    Some(format!("line {l}, column {c}: attribute `{name}` is empty"))
}

/// URDF attributes whose value is numbers, with how many: a vector of three, or one.
const NUMERIC_ATTRIBUTES: [(&str, usize); 19] = [
    ("xyz", 3),
    ("rpy", 3),
    ("size", 3),
    ("scale", 3),
    ("lower", 1),
    ("upper", 1),
    ("effort", 1),
    ("velocity", 1),
    ("value", 1),
    ("radius", 1),
    ("length", 1),
    ("ixx", 1),
    ("ixy", 1),
    ("ixz", 1),
    ("iyy", 1),
    ("iyz", 1),
    ("izz", 1),
    ("damping", 1),
    ("friction", 1),
];

/// Describes the first numeric attribute of `text` that is not the numbers it must hold
/// (`line L, column C: attribute `xyz` = "1 x 0" is not 3 numbers`), or `None`. The XML parser
/// reports such a value without its position. A line break inside a value reads as a space
/// (XML's attribute normalisation), so `"0.\n025"` is two numbers where one is wanted.
pub(crate) fn locate_bad_number(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    for (name, count) in NUMERIC_ATTRIBUTES {
        let key = format!("{name}=");
        let mut from = 0;
        while let Some(off) = text[from..].find(&key) {
            let start = from + off;
            let at = start + key.len();
            from = at;
            if start == 0 || !bytes[start - 1].is_ascii_whitespace() {
                continue;
            }
            let rest = &text[at..];
            let Some(quote) = rest.chars().next().filter(|c| *c == '"' || *c == '\'') else {
                continue;
            };
            let Some(end) = rest[1..].find(quote) else {
                continue;
            };
            let value = &rest[1..1 + end];
            let tokens: Vec<&str> = value.split_whitespace().collect();
            if tokens.len() != count || tokens.iter().any(|t| t.parse::<f64>().is_err()) {
                let (l, c) = line_col(text, at);
                let what = if count == 1 {
                    "a number".to_string()
                } else {
                    format!("{count} numbers")
                };
                return Some(format!(
                    "line {l}, column {c}: attribute `{name}` = {value:?} is not {what}"
                ));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quoted_value_is_located_and_an_absent_one_is_not() {
        let text = "<robot>\n  <joint name=\"j\">\n    <parent link=\"camera_body\"/>";
        let m = "custom: invalid type: string \"camera_body\", expected a sequence";
        assert_eq!(
            locate_quoted_value(text, m).as_deref(),
            Some("line 3, column 19: the value \"camera_body\"")
        );
        assert_eq!(
            locate_quoted_value(text, "invalid type: string \"nope\""),
            None
        );
        assert_eq!(locate_quoted_value(text, "no quotes here"), None);
        // Quoted as `{:?}` writes it: escapes are read back before the value is looked for.
        let text = "<robot>\n  <link name=\"a\"/>\net\u{7f}";
        let m = "custom: invalid type: string \"/>\\net\\u{7f}\", expected a sequence";
        assert_eq!(
            locate_quoted_value(text, m).as_deref(),
            Some("line 2, column 17: the value \"/>\\net\\u{7f}\"")
        );
        // Stray text where a tag was expected.
        let text = "<robot>\n <link name=\"a\">x=\"1\"/></link>";
        let m = "Expected token XmlEvent::EndElement { name, .. }, found Characters(x=\"1\"/>)";
        assert_eq!(
            locate_quoted_value(text, m).as_deref(),
            Some(
                "line 2, column 17: text \"x=\\\"1\\\"/>\" where an element or its end was expected"
            )
        );
        // An empty string quoted: the first empty attribute is the one meant.
        let text = "<robot>\n  <joint name=\"j\">\n    <parent link=\"\"/>";
        assert_eq!(
            locate_quoted_value(text, "invalid type: string \"\", expected a sequence").as_deref(),
            Some("line 3, column 13: attribute `link` is empty")
        );
        assert_eq!(
            locate_quoted_value("<robot/>", "invalid type: string \"\""),
            None
        );
    }

    #[test]
    fn a_number_attribute_must_hold_its_count_of_numbers() {
        let ok = "<robot>\n<origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>\n<cylinder radius=\"0.02\"/>";
        assert_eq!(locate_bad_number(ok), None);
        let split = "<robot>\n<cylinder length=\"1\"\n  radius=\"0.\n025\"/>";
        assert_eq!(
            locate_bad_number(split).as_deref(),
            Some("line 3, column 10: attribute `radius` = \"0.\\n025\" is not a number")
        );
        assert_eq!(
            locate_bad_number("<origin\txyz='1 x 0'/>").as_deref(),
            Some("line 1, column 13: attribute `xyz` = \"1 x 0\" is not 3 numbers")
        );
    }

    #[test]
    fn a_stray_quote_does_not_hide_a_deep_nest_from_the_bounds() {
        let deep = format!("<robot q=\"x>{}", "<visual>".repeat(MAX_URDF_DEPTH + 10));
        let limit = |r: Option<Refusal>| matches!(r, Some(Refusal::Limit(m)) if m.contains("MAX_URDF_DEPTH"));
        assert!(limit(check_bounds(&deep)));
        // Tags with a `<` inside are scanned once each.
        assert_eq!(check_bounds("<robot q=\"<a\" b=\"c>"), None);
        let deep = format!("<robot \"{}", "<visual>".repeat(MAX_URDF_DEPTH + 10));
        assert!(limit(check_bounds(&deep)));
    }

    #[test]
    fn a_value_written_with_character_references_is_located() {
        let text = "<robot>\n  <parent link=\"cam&#x41;era&#95;b&amp;ody\"/>";
        assert_eq!(
            locate_quoted_value(
                text,
                "invalid type: string \"camAera_b&ody\", expected a sequence"
            )
            .as_deref(),
            Some("line 2, column 17: the value \"camAera_b&ody\"")
        );
        assert_eq!(decode_references("a&bogus;"), None);
        assert_eq!(decode_references("&#65;&#x42;&lt;").as_deref(), Some("AB<"));
    }

    #[test]
    fn what_would_hide_the_rest_from_the_scan_is_refused_where_it_is() {
        let deep = "<visual>".repeat(MAX_URDF_DEPTH + 10);
        let malformed = |t: &str| match check_bounds(t) {
            Some(Refusal::Malformed(m)) => m,
            other => panic!("{t:?}: {other:?}"),
        };
        // An unterminated comment, CDATA section or processing instruction in front of a
        // deep nest (the nest reached the parser: 0.9 s for 256 KiB).
        for (open, what) in [
            ("<!--", "comment"),
            ("<![CDATA[", "CDATA"),
            ("<?xml", "processing instruction"),
        ] {
            let m = malformed(&format!("<robot>\n  {open} {deep}"));
            assert!(
                m.starts_with("line 2, column 3: ") && m.contains(what),
                "{m}"
            );
        }
        // A long processing instruction (the XML reader is quadratic in its length).
        let pi = format!(
            "<?xml {}?><robot name=\"x\"/>",
            "a".repeat(MAX_URDF_PI_BYTES)
        );
        assert!(
            matches!(check_bounds(&pi), Some(Refusal::Limit(m)) if m.contains("MAX_URDF_PI_BYTES"))
        );
        assert_eq!(
            check_bounds("<?xml version=\"1.0\"?>\n<robot name=\"x\"/>"),
            None
        );
        // Tags without a name: `<->`, `<\0`, `</ robot>`, `<<robot`.
        for t in ["<->", "<\0x>", "<robot></ robot>", "<<robot>"] {
            assert!(malformed(t).contains("without an element name"), "{t:?}");
        }
        // Names may start with a letter, `_`, `:` or any non-ASCII character.
        assert_eq!(check_bounds("<_a><:b/><é/></_a>"), None);
    }

    #[test]
    fn a_quoted_greater_than_does_not_end_a_tag_for_the_nesting_scan() {
        // `<joint name="a>b"/>` is self-closing, so the `</joint>` after it closes nothing.
        assert_eq!(
            locate_nesting_error("<robot>\n<joint name=\"a>b\"/>\n</joint></robot>").as_deref(),
            Some(
                "line 3, column 1: closing tag </joint> does not match <robot> opened at line 1, column 1"
            )
        );
    }

    #[test]
    fn a_tag_without_a_name_is_a_nesting_error() {
        assert_eq!(
            locate_nesting_error("<robot>\n<>x</ robot>").as_deref(),
            Some("line 2, column 1: tag without an element name right after `<`")
        );
        assert_eq!(
            locate_nesting_error("<robot></ robot>").as_deref(),
            Some("line 1, column 8: tag without an element name right after `<`")
        );
        assert_eq!(
            locate_nesting_error("<robot>\n  <<origin/></robot>").as_deref(),
            Some("line 2, column 3: tag without an element name right after `<`")
        );
    }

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
