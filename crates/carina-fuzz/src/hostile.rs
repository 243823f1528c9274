//! Hand-made hostile inputs of the issue (#20): used as seeds and by the regression tests.

/// A URDF whose `<link>` holds `depth` nested `<visual>` elements.
pub fn deep_urdf(depth: usize) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"deep\">\n<link name=\"base_link\">{}{}</link>\n</robot>\n",
        "<visual>".repeat(depth),
        "</visual>".repeat(depth)
    )
}

/// A "billion laughs" URDF: nine levels of entities, each expanding ten of the previous.
pub fn entity_bomb_urdf() -> String {
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n  <!ENTITY e0 \"lol\">\n");
    for i in 1..10 {
        s.push_str(&format!(
            "  <!ENTITY e{i} \"{}\">\n",
            format!("&e{};", i - 1).repeat(10)
        ));
    }
    s.push_str("]>\n<robot name=\"&e9;\"><link name=\"base_link\"/></robot>\n");
    s
}
