//! Field paths in JSON documents: joining a member and a field, and naming the field serde
//! reports at its parent.
//!
//! Why it exists: every bad-input answer names the field's full path (`robot.chains[1].l2`),
//! whether the body was refused while it was parsed (the HTTP extractors, the CLI's file loader)
//! or while it was validated (the domain); one definition serves all three.

/// `member` + `field` as one path: `robot` + `chains[1].l2` → `robot.chains[1].l2`.
pub fn join_path(member: &str, field: &str) -> String {
    match (member.is_empty(), field.is_empty()) {
        (true, _) => field.to_string(),
        (false, true) => member.to_string(),
        (false, false) if field.starts_with('[') => format!("{member}{field}"),
        (false, false) => format!("{member}.{field}"),
    }
}

/// serde reports an unknown or missing field at its parent's path; name the field itself.
pub fn unknown_field_path(parent: &str, msg: &str) -> Option<String> {
    let rest = msg
        .strip_prefix("unknown field `")
        .or_else(|| msg.strip_prefix("missing field `"))?;
    let name = &rest[..rest.find('`')?];
    // serde_path_to_error already ends the path with an unknown field's name
    if parent == name || parent.ends_with(&format!(".{name}")) {
        return Some(parent.to_string());
    }
    Some(join_path(parent, name))
}

/// A serde_json message without its trailing ` at line L column C`. For a request body the
/// field path says where the problem is, and a line and column would point into the bytes as
/// received, which are not always the text the client sees: `curl --data @file` strips the
/// file's newlines, so a pretty-printed file arrives as one line.
pub fn without_position(msg: &str) -> &str {
    let Some(at) = msg.rfind(" at line ") else {
        return msg;
    };
    let rest = &msg[at + " at line ".len()..];
    let mut parts = rest.splitn(3, ' ');
    let ok = matches!(
        (parts.next(), parts.next(), parts.next()),
        (Some(l), Some("column"), Some(c))
            if !l.is_empty() && l.bytes().all(|b| b.is_ascii_digit())
                && !c.is_empty() && c.bytes().all(|b| b.is_ascii_digit())
    );
    if ok {
        &msg[..at]
    } else {
        msg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_dropped() {
        assert_eq!(
            without_position("invalid type: string \"x\", expected f64 at line 1 column 364"),
            "invalid type: string \"x\", expected f64"
        );
        assert_eq!(
            without_position("missing field `task`"),
            "missing field `task`"
        );
        assert_eq!(
            without_position("expected value at line 2"),
            "expected value at line 2"
        );
    }

    #[test]
    fn paths_join() {
        assert_eq!(join_path("robot", "chains[1].l2"), "robot.chains[1].l2");
        assert_eq!(join_path("robot", ""), "robot");
        assert_eq!(join_path("", "x"), "x");
        assert_eq!(join_path("a", "[0]"), "a[0]");
    }
}
