//! Short scenes: `extends = "parent.toml"` makes a scene start from another and state only
//! what differs.
//!
//! The parent is found relative to the file that names it; a parent may extend another
//! (a chain), and a chain that comes back to a file is an error. The child's fields win,
//! section by section and field by field (tables merge recursively, any other value, arrays
//! included, replaces the parent's), with three rules:
//! - `name` and `description` are the file's own, never inherited;
//! - a `[robot]` that names its own `urdf` replaces the parent's `[robot]` whole, and a
//!   `[gripper]` that names its own `urdf` or `drive_joint` replaces the parent's
//!   `[gripper]` whole: the joint names, TCP and home of the parent belong to its robot;
//! - `robot.home` and `robot.home_deg` are one setting: a child giving either drops both of
//!   the parent's;
//! - the parent's file paths (`robot.urdf`, `robot.srdf`, `robot.package_paths`,
//!   `gripper.urdf`) are made relative to the child's folder, so they name the same files.
//!
//! The result is one TOML text without `extends` ([`resolve`]): the loader parses it, and
//! `run.json` records it, so resume, replay and check never read the parents again.

use std::path::{Component, Path, PathBuf};

use crate::error::{ExtendsProblem, HarnessError, Result};

/// The key that names a scene's parent.
pub const EXTENDS: &str = "extends";

/// Most files in one chain (the scene included): a bound, not a design limit.
pub const MAX_CHAIN: usize = 16;

/// The scene text `text` of file `path` with its `extends` chain resolved: `None` when it
/// has no `extends` (the text is used as it is), else the merged scene as TOML text, headed
/// by a comment naming the chain. Syntax errors name the file (parent or child) and the
/// line and column.
pub fn resolve(path: &Path, text: &str) -> Result<Option<String>> {
    let table = parse(path, text)?;
    if !table.contains_key(EXTENDS) {
        return Ok(None);
    }
    let mut chain = vec![canonical(path)];
    let merged = resolve_table(path, table, &mut chain)?;
    let names: Vec<String> = chain
        .iter()
        .map(|p| {
            p.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into())
        })
        .collect();
    let body = toml::to_string(&merged).map_err(|e| {
        HarnessError::internal(format!("{}: writing the resolved scene", path.display()), e)
    })?;
    Ok(Some(format!(
        "# {} with its extends chain resolved ({})\n{body}",
        names[0],
        names.join(" -> ")
    )))
}

/// Parses `text` (the file `path`) as a TOML table; errors give the line and column.
fn parse(path: &Path, text: &str) -> Result<toml::Table> {
    text.parse().map_err(|e: toml::de::Error| {
        let at = e.span().map_or_else(String::new, |s| {
            let (l, c) = super::line_col(text, s.start);
            format!("line {l}, column {c}: ")
        });
        HarnessError::Scene {
            file: path.to_path_buf(),
            message: format!("{at}{}", crate::error::one_line(e.message())),
        }
    })
}

/// `table` (read from `path`) merged over its resolved parent, if it names one; `chain`
/// holds the canonical paths read so far, `path`'s last.
fn resolve_table(
    path: &Path,
    mut table: toml::Table,
    chain: &mut Vec<PathBuf>,
) -> Result<toml::Table> {
    let Some(value) = table.remove(EXTENDS) else {
        return Ok(table);
    };
    let err = |problem| HarnessError::Extends {
        file: path.to_path_buf(),
        problem,
    };
    let toml::Value::String(file) = value else {
        return Err(err(ExtendsProblem::NotAString(value.type_str())));
    };
    if !table.contains_key("name") && chain.len() == 1 {
        return Err(err(ExtendsProblem::NoName));
    }
    let dir = folder(path);
    let parent = path.parent().unwrap_or(Path::new("")).join(&file);
    let text = crate::read::text(&parent).map_err(|e| {
        err(ExtendsProblem::Unreadable {
            parent: parent.clone(),
            reason: e.to_string(),
        })
    })?;
    let canon = canonical(&parent);
    if chain.contains(&canon) {
        chain.push(canon);
        return Err(err(ExtendsProblem::Cycle(std::mem::take(chain))));
    }
    chain.push(canon);
    if chain.len() > MAX_CHAIN {
        return Err(err(ExtendsProblem::TooLong(MAX_CHAIN)));
    }
    let resolved = resolve_table(&parent, parse(&parent, &text)?, chain)?;
    let mut base = rebase(
        resolved,
        &relative(&canonical(dir), &canonical(folder(&parent))),
    );
    base.remove("name");
    base.remove("description");
    Ok(merge(base, table))
}

/// `over` merged into `base`: top-level sections by the rules of this module, then field by
/// field.
fn merge(mut base: toml::Table, over: toml::Table) -> toml::Table {
    for (key, value) in over {
        let whole = match (key.as_str(), &value) {
            ("robot", toml::Value::Table(t)) => t.contains_key("urdf"),
            ("gripper", toml::Value::Table(t)) => {
                t.contains_key("urdf") || t.contains_key("drive_joint")
            }
            _ => false,
        };
        if whole {
            base.insert(key, value);
        } else {
            // `home` and `home_deg` are one setting in two units: the child's replaces both.
            if let (Some(toml::Value::Table(b)), toml::Value::Table(o)) =
                (base.get_mut(&key), &value)
            {
                if key == "robot" && (o.contains_key("home") || o.contains_key("home_deg")) {
                    b.remove("home");
                    b.remove("home_deg");
                }
            }
            merge_value(&mut base, key, value);
        }
    }
    base
}

/// Sets `table[key]` to `value`, merging tables recursively.
fn merge_value(table: &mut toml::Table, key: String, value: toml::Value) {
    match (table.get_mut(&key), value) {
        (Some(toml::Value::Table(b)), toml::Value::Table(o)) => {
            for (k, v) in o {
                merge_value(b, k, v);
            }
        }
        (_, v) => {
            table.insert(key, v);
        }
    }
}

/// The parent's file paths with `prefix` (the parent's folder seen from the child's) put
/// in front of each relative one.
fn rebase(mut table: toml::Table, prefix: &Path) -> toml::Table {
    if prefix.as_os_str().is_empty() {
        return table;
    }
    let fix = |v: &mut toml::Value| {
        if let toml::Value::String(s) = v {
            if Path::new(s.as_str()).is_relative() && !s.contains("://") {
                *s = prefix.join(s.as_str()).to_string_lossy().into_owned();
            }
        }
    };
    for (section, key) in [
        ("robot", "urdf"),
        ("robot", "srdf"),
        ("robot", "package_paths"),
        ("gripper", "urdf"),
    ] {
        let Some(v) = table
            .get_mut(section)
            .and_then(|s| s.as_table_mut())
            .and_then(|s| s.get_mut(key))
        else {
            continue;
        };
        match v {
            toml::Value::Array(a) => a.iter_mut().for_each(fix),
            v => fix(v),
        }
    }
    table
}

/// The folder holding `path` (`.` for a bare file name).
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// `path` made canonical where it exists, else absolute.
fn canonical(path: &Path) -> PathBuf {
    crate::run::inputs::absolute(path)
}

/// The path from folder `from` to folder `to` (both absolute): empty when they are one.
fn relative(from: &Path, to: &Path) -> PathBuf {
    let f: Vec<Component> = from.components().collect();
    let t: Vec<Component> = to.components().collect();
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        s.parse().unwrap()
    }

    #[test]
    fn fields_merge_one_by_one_and_robot_sections_whole() {
        let base = table(
            "name = \"p\"\n[cylinder]\nfriction = 0.9\nradius = { min = 0.02, max = 0.035 }\n[robot]\nurdf = \"a.urdf\"\ntcp_offset = [0.0, 0.0, 0.1]\n[gripper]\ndrive_joint = \"j\"\nopen = 0.04\n",
        );
        let over = table(
            "[cylinder]\nradius = { max = 0.03 }\n[robot]\nurdf = \"b.urdf\"\n[gripper]\nopen = 0.03\n",
        );
        let m = merge(base, over);
        assert_eq!(m["cylinder"]["friction"].as_float(), Some(0.9));
        assert_eq!(m["cylinder"]["radius"]["min"].as_float(), Some(0.02));
        assert_eq!(m["cylinder"]["radius"]["max"].as_float(), Some(0.03));
        assert!(
            m["robot"].get("tcp_offset").is_none(),
            "a new urdf starts afresh"
        );
        assert_eq!(m["gripper"]["drive_joint"].as_str(), Some("j"));
        assert_eq!(m["gripper"]["open"].as_float(), Some(0.03));
    }

    #[test]
    fn relative_paths_between_folders() {
        assert_eq!(
            relative(Path::new("/a/b"), Path::new("/a/b")),
            PathBuf::new()
        );
        assert_eq!(
            relative(Path::new("/a/b"), Path::new("/a/c/d")),
            PathBuf::from("../c/d")
        );
        let t = rebase(
            table("[robot]\nurdf = \"r.urdf\"\npackage_paths = [\"m\", \"/abs\"]\n"),
            Path::new("../s"),
        );
        assert_eq!(t["robot"]["urdf"].as_str(), Some("../s/r.urdf"));
        assert_eq!(t["robot"]["package_paths"][0].as_str(), Some("../s/m"));
        assert_eq!(t["robot"]["package_paths"][1].as_str(), Some("/abs"));
    }
}
