//! SRDF files (`robot.srdf`), as MoveIt setups ship them beside a URDF: the harness reads
//! the two parts that decide a grasp test, the `<disable_collisions link1= link2=>` pairs
//! (skipped by the self-collision check, and listed by `robot`) and the `<group_state>`
//! poses (named as `robot.home = "ready"`). Every other element (groups, end effectors,
//! virtual joints, passive joints) is read past.

use std::path::{Path, PathBuf};

use crate::error::{one_line, HarnessError, Result};
use crate::robot::names;
use crate::robot::urdf::xacro_message;

/// One `<group_state>`: a named pose of a planning group.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupState {
    /// Its `name` (e.g. `ready`, `home`).
    pub name: String,
    /// Its `group` (e.g. `panda_arm`).
    pub group: String,
    /// The joint values it gives, (joint name, value in the joint's unit), in file order.
    pub joints: Vec<(String, f64)>,
}

/// What the harness reads from an SRDF.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Srdf {
    /// The file.
    pub path: PathBuf,
    /// The `disable_collisions` pairs (link1, link2), in file order.
    pub disabled: Vec<(String, String)>,
    /// The `group_state` poses, in file order.
    pub states: Vec<GroupState>,
}

/// An SRDF error naming the file.
fn srdf_err(path: &Path, message: impl Into<String>) -> HarnessError {
    HarnessError::Scene {
        file: path.to_path_buf(),
        message: format!("robot.srdf: {}", message.into()),
    }
}

impl Srdf {
    /// Reads and parses `path`; a `.xacro` file is the one-line message with the `xacro`
    /// command to run.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::read::text(path)
            .map_err(|e| HarnessError::io(path, "reading the SRDF (robot.srdf)", e))?;
        if let Some(m) = xacro_message(path, &text, "srdf") {
            return Err(srdf_err(path, m));
        }
        Self::parse(&text, path)
    }

    /// Parses SRDF text as read from `path` (for messages).
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| srdf_err(path, format!("malformed XML: {}", one_line(&e.to_string()))))?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(srdf_err(
                path,
                format!(
                    "the root element is <{}>, an SRDF's is <robot>",
                    root.tag_name().name()
                ),
            ));
        }
        let attr = |n: roxmltree::Node, a: &str| -> Result<String> {
            n.attribute(a).map(str::to_string).ok_or_else(|| {
                srdf_err(
                    path,
                    format!(
                        "line {}: <{}> has no `{a}` attribute",
                        doc.text_pos_at(n.range().start).row,
                        n.tag_name().name()
                    ),
                )
            })
        };
        let mut out = Srdf {
            path: path.to_path_buf(),
            ..Srdf::default()
        };
        for n in root.children().filter(roxmltree::Node::is_element) {
            match n.tag_name().name() {
                "disable_collisions" => out.disabled.push((attr(n, "link1")?, attr(n, "link2")?)),
                "group_state" => {
                    let mut joints = Vec::new();
                    for j in n.children().filter(|c| c.has_tag_name("joint")) {
                        let name = attr(j, "name")?;
                        let text = attr(j, "value")?;
                        // A multi-DOF joint's value is several numbers; the harness's joints
                        // take one.
                        let value: f64 = text.trim().parse().map_err(|_| {
                            srdf_err(
                                path,
                                format!(
                                    "group_state `{}`: joint `{name}` value `{text}` is not one number",
                                    n.attribute("name").unwrap_or("")
                                ),
                            )
                        })?;
                        if !value.is_finite() {
                            return Err(srdf_err(
                                path,
                                format!("group_state: joint `{name}` value `{text}` is not finite"),
                            ));
                        }
                        joints.push((name, value));
                    }
                    out.states.push(GroupState {
                        name: attr(n, "name")?,
                        group: attr(n, "group")?,
                        joints,
                    });
                }
                _ => {}
            }
        }
        Ok(out)
    }

    /// The values of `arm_joints` in the `group_state` named `name`: of the states of that
    /// name, the first that gives a value for every arm joint. Errors name the state, the
    /// nearest state names, or the arm joints it lacks.
    pub fn home(&self, name: &str, arm_joints: &[String]) -> Result<Vec<f64>> {
        let named: Vec<&GroupState> = self.states.iter().filter(|s| s.name == name).collect();
        if named.is_empty() {
            let all: Vec<&str> = self.states.iter().map(|s| s.name.as_str()).collect();
            return Err(srdf_err(
                &self.path,
                format!(
                    "robot.home = \"{name}\": no group_state `{name}`; {}",
                    names::hint(name, &all, "group_states")
                ),
            ));
        }
        let values = |s: &GroupState| -> std::result::Result<Vec<f64>, Vec<&str>> {
            let mut missing = Vec::new();
            let mut v = Vec::with_capacity(arm_joints.len());
            for j in arm_joints {
                match s.joints.iter().find(|(n, _)| n == j) {
                    Some((_, x)) => v.push(*x),
                    None => missing.push(j.as_str()),
                }
            }
            if missing.is_empty() {
                Ok(v)
            } else {
                Err(missing)
            }
        };
        let mut first_missing = None;
        for s in &named {
            match values(s) {
                Ok(v) => return Ok(v),
                Err(m) => {
                    first_missing.get_or_insert((s, m));
                }
            }
        }
        let (s, missing) = first_missing.expect("a state of that name");
        let given: Vec<&str> = s.joints.iter().map(|(n, _)| n.as_str()).collect();
        Err(srdf_err(
            &self.path,
            format!(
                "robot.home = \"{name}\": group_state `{name}` (group `{}`) gives no value for arm joint{} {}; {}",
                s.group,
                if missing.len() == 1 { "" } else { "s" },
                missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", "),
                names::listed(&given, "joints")
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PANDA: &str = r#"<?xml version="1.0"?>
<robot name="panda">
  <group name="panda_arm"><chain base_link="panda_link0" tip_link="panda_link8"/></group>
  <group_state name="ready" group="panda_arm">
    <joint name="panda_joint1" value="0"/><joint name="panda_joint2" value="-0.785"/>
  </group_state>
  <group_state name="open" group="hand"><joint name="panda_finger_joint1" value="0.035"/></group_state>
  <virtual_joint name="virtual_joint" type="floating" parent_frame="world" child_link="panda_link0"/>
  <disable_collisions link1="panda_link0" link2="panda_link1" reason="Adjacent"/>
  <disable_collisions link1="panda_hand" link2="panda_link5" reason="Never"/>
</robot>"#;

    #[test]
    fn pairs_and_states_are_read() {
        let s = Srdf::parse(PANDA, Path::new("p.srdf")).unwrap();
        assert_eq!(s.disabled.len(), 2);
        assert_eq!(s.disabled[1], ("panda_hand".into(), "panda_link5".into()));
        assert_eq!(s.states.len(), 2);
        let arm = ["panda_joint1".to_string(), "panda_joint2".to_string()];
        assert_eq!(s.home("ready", &arm).unwrap(), [0.0, -0.785]);
        let e = s.home("redy", &arm).unwrap_err().to_string();
        assert!(e.contains("did you mean `ready`?"), "{e}");
        let e = s.home("open", &arm).unwrap_err().to_string();
        assert!(
            e.contains("gives no value for arm joints `panda_joint1`, `panda_joint2`"),
            "{e}"
        );
        let e = Srdf::parse(
            "<robot><disable_collisions link1=\"a\"/></robot>",
            Path::new("p.srdf"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("line 1: <disable_collisions> has no `link2` attribute"),
            "{e}"
        );
    }
}
