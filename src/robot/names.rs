//! Errors that help with a wrong name: the nearest names a URDF (or SRDF) has ("did you mean
//! `lbr_iiwa_link_7`?") and the names it has, capped, so that a typo, a missing prefix or a
//! vendor's naming scheme is fixed from the message alone.

/// Most names listed after "it has".
pub const MAX_LISTED: usize = 12;

/// Most suggestions after "did you mean".
pub const MAX_SUGGESTED: usize = 3;

/// The tail of an unknown-name message: "did you mean `b`? (it has 9 joints: a, b, c)", or
/// without a near name only the list. `kind` is the plural noun ("joints", "links").
pub fn hint(wanted: &str, names: &[&str], kind: &str) -> String {
    let near = nearest(wanted, names);
    let list = listed(names, kind);
    match near.as_slice() {
        [] => list,
        [one] => format!("did you mean `{one}`? ({list})"),
        many => {
            let quoted: Vec<String> = many.iter().map(|n| format!("`{n}`")).collect();
            format!("did you mean one of {}? ({list})", quoted.join(", "))
        }
    }
}

/// "it has 9 joints: a, b, c", the first [`MAX_LISTED`] in the file's order, then "… and N
/// more".
pub fn listed(names: &[&str], kind: &str) -> String {
    if names.is_empty() {
        return format!("it has no {kind}");
    }
    let shown: Vec<&str> = names.iter().take(MAX_LISTED).copied().collect();
    let more = names.len() - shown.len();
    let tail = if more > 0 {
        format!(", … and {more} more")
    } else {
        String::new()
    };
    let noun = match names.len() {
        1 => kind.strip_suffix('s').unwrap_or(kind),
        _ => kind,
    };
    format!("it has {} {noun}: {}{tail}", names.len(), shown.join(", "))
}

/// The names near `wanted`, best first (at most [`MAX_SUGGESTED`]), compared in lower case
/// without separators (`-`, `_`, `.`, spaces): equal so, or the same words in another order
/// (`base_link_gripper` for `gripper_base_link`); then names that end with it or that it
/// ends with (a missing or extra prefix: `link_7` for `lbr_iiwa_link_7`); then names that
/// contain it or that it contains; then names within an edit distance of a third of its
/// length (at least 2: a typo).
pub fn nearest<'a>(wanted: &str, names: &[&'a str]) -> Vec<&'a str> {
    let w = folded(wanted);
    if w.is_empty() {
        return Vec::new();
    }
    let words = |s: &str| {
        let mut v: Vec<String> = s
            .split(['-', '_', '.', ' '])
            .filter(|t| !t.is_empty())
            .map(str::to_ascii_lowercase)
            .collect();
        v.sort();
        v
    };
    let ww = words(wanted);
    let limit = (w.chars().count() / 3).max(2);
    let long = |s: &str| s.chars().count() >= 3;
    let mut scored: Vec<(usize, usize, &'a str)> = names
        .iter()
        .filter(|n| **n != wanted)
        .filter_map(|&n| {
            let f = folded(n);
            let d = strsim::levenshtein(&w, &f);
            let rank = if f == w || words(n) == ww {
                0
            } else if long(&w) && long(&f) && (f.ends_with(&w) || w.ends_with(&f)) {
                1
            } else if long(&w) && long(&f) && (f.contains(&w) || w.contains(&f)) {
                2
            } else if d <= limit {
                3
            } else {
                return None;
            };
            Some((rank, d, n))
        })
        .collect();
    scored.sort_by_key(|&(rank, d, _)| (rank, d));
    let best = scored.first().map(|s| s.0);
    scored
        .into_iter()
        .filter(|s| Some(s.0) == best || s.0 > 0 && best != Some(0))
        .take(MAX_SUGGESTED)
        .map(|(_, _, n)| n)
        .collect()
}

/// Lower case without separators.
fn folded(s: &str) -> String {
    s.chars()
        .filter(|c| !matches!(c, '-' | '_' | '.' | ' '))
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_names_are_suggested_and_lists_are_capped() {
        let kuka = [
            "lbr_iiwa_link_0",
            "lbr_iiwa_link_1",
            "lbr_iiwa_link_6",
            "lbr_iiwa_link_7",
        ];
        assert_eq!(nearest("link_7", &kuka), ["lbr_iiwa_link_7"]);
        assert_eq!(nearest("lbr_iwa_link_7", &kuka)[0], "lbr_iiwa_link_7");
        assert_eq!(
            nearest("Panda-Hand", &["panda_hand", "panda_link8"]),
            ["panda_hand"]
        );
        assert!(nearest("tool0", &kuka).is_empty());
        assert_eq!(
            hint("link_7", &kuka, "links"),
            "did you mean `lbr_iiwa_link_7`? (it has 4 links: lbr_iiwa_link_0, lbr_iiwa_link_1, lbr_iiwa_link_6, lbr_iiwa_link_7)"
        );
        let many: Vec<String> = (0..20).map(|i| format!("j{i}")).collect();
        let many: Vec<&str> = many.iter().map(String::as_str).collect();
        let l = listed(&many, "joints");
        assert!(l.starts_with("it has 20 joints: j0, j1,"), "{l}");
        assert!(l.ends_with("j11, … and 8 more"), "{l}");
        assert_eq!(hint("zzzzzzzz", &["a"], "links"), "it has 1 link: a");
        assert_eq!(
            nearest("base_link_gripper", &["base_link", "gripper_base_link"]),
            ["gripper_base_link"]
        );
        assert_eq!(
            nearest("left_finger", &["panda_leftfinger", "panda_rightfinger"])[0],
            "panda_leftfinger"
        );
        assert_eq!(
            nearest("wrist3_joint", &["wrist_1_joint", "wrist_3_joint"]),
            ["wrist_3_joint"]
        );
    }
}
