//! The settings that changed between a baseline and a run: both scene texts with their
//! overrides applied, compared leaf by leaf, and the URDF compared whole.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::analysis::gate::error::{invalid, GateError};

/// The settings that differ between two runs, as `"cylinder.friction: 0.9 → 0.2"`.
///
/// Both scene texts are parsed as TOML and their `section.field=value` overrides applied
/// (the value parsed as a TOML value, a bare word as a string, an integer given for a float
/// field taken as that float, as the scene loader does; a path the scene lacks is added).
/// Every leaf that differs is listed by dotted path with old → new (arrays compared whole, a
/// missing leaf shown as `(absent)`; an integer and a float of equal value are equal),
/// sorted by path; then `"URDF: changed"` last if the URDF texts differ.
/// Identical settings give an empty list. Unparseable text or a malformed override is an
/// error naming the side (`baseline` / `run`).
pub fn settings_diff(
    old_scene_text: &str,
    new_scene_text: &str,
    old_overrides: &[String],
    new_overrides: &[String],
    old_urdf: &str,
    new_urdf: &str,
) -> Result<Vec<String>, GateError> {
    let old = effective_scene("baseline", old_scene_text, old_overrides)?;
    let new = effective_scene("run", new_scene_text, new_overrides)?;
    let mut old_leaves = BTreeMap::new();
    let mut new_leaves = BTreeMap::new();
    flatten("", &old, &mut old_leaves);
    flatten("", &new, &mut new_leaves);
    let paths: BTreeSet<&String> = old_leaves.keys().chain(new_leaves.keys()).collect();
    let mut out = Vec::new();
    for path in paths {
        let (a, b) = (old_leaves.get(path), new_leaves.get(path));
        let differs = match (a, b) {
            (Some(a), Some(b)) => !same(a, b),
            _ => true,
        };
        if differs {
            out.push(format!("{path}: {} → {}", show(a), show(b)));
        }
    }
    if old_urdf != new_urdf {
        out.push("URDF: changed".to_string());
    }
    Ok(out)
}

fn effective_scene(side: &str, text: &str, overrides: &[String]) -> Result<toml::Table, GateError> {
    crate::scene::overridden_table(Path::new(side), text, overrides)
        .map_err(|e| invalid(format!("{side} scene"), e.to_string()))
}

/// Leaves of a TOML tree by dotted path; tables recurse (an empty one is a leaf), all else
/// (arrays included) is a leaf.
fn flatten(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) if !sub.is_empty() => flatten(&path, sub, out),
            _ => {
                out.insert(path, v.clone());
            }
        }
    }
}

/// Value equality as the scene loader sees it: NaN equals NaN, 1 equals 1.0.
fn same(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value as V;
    match (a, b) {
        (V::Float(x), V::Float(y)) => x == y || (x.is_nan() && y.is_nan()),
        (V::Float(x), V::Integer(i)) | (V::Integer(i), V::Float(x)) => *x == *i as f64,
        (V::Array(x), V::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        (V::Table(x), V::Table(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

fn show(v: Option<&toml::Value>) -> String {
    match v {
        None => "(absent)".to_string(),
        Some(v) => v.to_string(),
    }
}

/// Shared test inputs: a small scene text and override lists.
#[cfg(test)]
pub(crate) mod fixtures {
    pub(crate) const SCENE: &str = r#"
name = "default"
[robot]
urdf = "panda.urdf"
home = [0.0, 0.5]
finger_open = 0.04
[cylinder]
radius = { min = 0.020, max = 0.035 }
friction = 0.9
[sweep]
angle_count = 11
"#;

    pub(crate) fn ovs(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{ovs, SCENE};
    use super::*;

    #[test]
    fn diff_identical_is_empty() {
        let d = settings_diff(SCENE, SCENE, &[], &[], "<robot/>", "<robot/>").unwrap();
        assert!(d.is_empty(), "{d:?}");
        // The same value written in the text or as an override (int for a float) is no change.
        let text2 = SCENE.replace("friction = 0.9", "friction = 1.0");
        let d = settings_diff(&text2, SCENE, &[], &ovs(&["cylinder.friction=1"]), "", "").unwrap();
        assert!(d.is_empty(), "{d:?}");
    }

    #[test]
    fn diff_lists_friction_change() {
        let new = SCENE.replace("friction = 0.9", "friction = 0.2");
        let d = settings_diff(SCENE, &new, &[], &[], "", "").unwrap();
        assert_eq!(d, vec!["cylinder.friction: 0.9 → 0.2"]);
    }

    #[test]
    fn diff_lists_added_override_sorted_and_arrays_whole() {
        let d = settings_diff(
            SCENE,
            SCENE,
            &[],
            &ovs(&[
                "sweep.angle_count=7",
                "cylinder.radius.max=0.03",
                "robot.home=[0.0, 0.6]",
                "cylinder.friction=0.2",
            ]),
            "",
            "",
        )
        .unwrap();
        assert_eq!(
            d,
            vec![
                "cylinder.friction: 0.9 → 0.2",
                "cylinder.radius.max: 0.035 → 0.03",
                "robot.home: [0.0, 0.5] → [0.0, 0.6]",
                "sweep.angle_count: 11 → 7",
            ]
        );
        // An override present on both sides with the same value is no change.
        let same = ovs(&["cylinder.friction=0.2"]);
        assert!(settings_diff(SCENE, SCENE, &same, &same, "", "")
            .unwrap()
            .is_empty());
        // An override of a field the scene lacks is refused, as the loader refuses it.
        let e = settings_diff(SCENE, SCENE, &[], &ovs(&["cylinder.spin=1"]), "", "").unwrap_err();
        assert!(e.to_string().contains("no field `cylinder.spin`"), "{e}");
    }

    #[test]
    fn diff_urdf_change_and_errors() {
        let d = settings_diff(SCENE, SCENE, &[], &[], "<robot a/>", "<robot b/>").unwrap();
        assert_eq!(d, vec!["URDF: changed"]);
        let new = SCENE.replace("friction = 0.9", "friction = 0.5");
        let d = settings_diff(SCENE, &new, &[], &[], "a", "b").unwrap();
        assert_eq!(d, vec!["cylinder.friction: 0.9 → 0.5", "URDF: changed"]);
        let e = settings_diff("x = [", SCENE, &[], &[], "", "").unwrap_err();
        assert!(e.to_string().starts_with("baseline scene: "), "{e}");
        let e = settings_diff(SCENE, SCENE, &[], &ovs(&["nonsense"]), "", "").unwrap_err();
        assert!(
            e.to_string().contains("expected section.field=value"),
            "{e}"
        );
        let e =
            settings_diff(SCENE, SCENE, &[], &ovs(&["cylinder.friction.x=1"]), "", "").unwrap_err();
        assert!(e.to_string().contains("is a value, not a section"), "{e}");
    }
}
