//! The gripper as the scene describes it: one drive joint with its open and closed values,
//! the two pad links that touch the object, and, where the gripper is its own URDF (as ROS
//! users have ur_description + robotiq_description), where it is mounted on the arm.
//!
//! Also the two URDF steps that make a gripper one mechanism: [`attach`] joins a separate
//! gripper URDF to the arm's (every gripper name prefixed, so two `base_link`s never clash),
//! and [`mimic_relations`] resolves `<mimic>` followers of the drive (multiplier and offset,
//! transitively), which rapier3d-urdf ignores.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::robot::urdf::{urdf_err, UrdfIndex};
use crate::validate::finite;

/// The scene's `[gripper]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    /// A separate gripper URDF, relative to the scene file's folder (optional: without it
    /// the gripper is part of `robot.urdf`, as the Panda's hand is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<PathBuf>,
    /// The arm link the separate gripper is mounted on (e.g. `tool0`); required with `urdf`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount_link: Option<String>,
    /// The gripper's root in the mount link's frame: translation, metres.
    #[serde(default)]
    pub mount_xyz: [f64; 3],
    /// ... and rotation, URDF roll-pitch-yaw, radians.
    #[serde(default)]
    pub mount_rpy: [f64; 3],
    /// Prefix given to every link and joint name of the separate gripper URDF inside the
    /// combined robot (so its `base_link` does not clash with the arm's). Names in this
    /// section are the gripper file's own; `robot.tcp_link` names a combined link, e.g.
    /// `gripper_base_link`.
    #[serde(default = "default_prefix")]
    pub prefix: String,
    /// The one actuated joint (revolute or prismatic); `<mimic>` joints follow it.
    pub drive_joint: String,
    /// Drive value with the gripper open (m or rad).
    pub open: f64,
    /// Drive value with the gripper closed on nothing (m or rad).
    pub closed: f64,
    /// The two links whose colliders touch the object (contact checks, the opening width).
    pub pad_links: Vec<String>,
}

fn default_prefix() -> String {
    "gripper_".into()
}

impl GripperConfig {
    /// Checks the section on its own; names are checked against the URDF at load.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.pad_links.len() != 2 {
            return Err(format!(
                "gripper.pad_links: expected 2 link names, got {}",
                self.pad_links.len()
            ));
        }
        if self.pad_links[0] == self.pad_links[1] {
            return Err(format!(
                "gripper.pad_links: both pads name link `{}`; name the two pad links",
                self.pad_links[0]
            ));
        }
        finite("gripper.open", self.open)?;
        finite("gripper.closed", self.closed)?;
        if self.open == self.closed {
            return Err(format!(
                "gripper.closed: equals gripper.open ({}); the drive must move to close",
                self.open
            ));
        }
        for (i, v) in self.mount_xyz.iter().chain(&self.mount_rpy).enumerate() {
            let field = if i < 3 { "mount_xyz" } else { "mount_rpy" };
            finite(&format!("gripper.{field}[{}]", i % 3), *v)?;
        }
        match (&self.urdf, &self.mount_link) {
            (Some(_), None) => {
                Err("gripper.mount_link: a separate gripper.urdf needs the arm link it is mounted on".into())
            }
            (None, Some(_)) => Err(
                "gripper.mount_link: only used with a separate gripper.urdf (set gripper.urdf or remove mount_link)".into(),
            ),
            _ => Ok(()),
        }
    }

    /// The name of gripper element `name` inside the combined robot.
    pub fn combined_name(&self, name: &str) -> String {
        match self.urdf {
            Some(_) => format!("{}{name}", self.prefix),
            None => name.to_string(),
        }
    }
}

/// Joins `gripper` (read from `gripper_path`) to `arm`: every gripper link and joint gets
/// `cfg.prefix`, and a fixed joint `<prefix>mount` attaches the gripper's root link to the
/// arm's `cfg.mount_link` at `mount_xyz`/`mount_rpy`. Mesh paths are already absolute.
pub fn attach(
    mut arm: urdf_rs::Robot,
    gripper: urdf_rs::Robot,
    arm_path: &Path,
    gripper_path: &Path,
    cfg: &GripperConfig,
) -> Result<urdf_rs::Robot> {
    let mount = cfg.mount_link.as_deref().unwrap_or_default();
    if !arm.links.iter().any(|l| l.name == mount) {
        let all: Vec<&str> = arm.links.iter().map(|l| l.name.as_str()).collect();
        return Err(urdf_err(
            arm_path,
            format!(
                "gripper.mount_link: no link `{mount}` in the arm URDF; {}",
                crate::robot::names::hint(mount, &all, "links")
            ),
        ));
    }
    let index = UrdfIndex::new(&gripper, gripper_path)?;
    let order = index.topological_order(&gripper, gripper_path)?;
    let root = gripper.links[order[0]].name.clone();
    let p = &cfg.prefix;
    check_prefix(&arm, &gripper, gripper_path, p)?;
    let mount_joint = urdf_rs::Joint {
        name: format!("{p}mount"),
        joint_type: urdf_rs::JointType::Fixed,
        origin: urdf_rs::Pose {
            xyz: urdf_rs::Vec3(cfg.mount_xyz),
            rpy: urdf_rs::Vec3(cfg.mount_rpy),
        },
        parent: urdf_rs::LinkName {
            link: mount.to_string(),
        },
        child: urdf_rs::LinkName {
            link: format!("{p}{root}"),
        },
        axis: Default::default(),
        limit: Default::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    };
    for mut l in gripper.links {
        l.name = format!("{p}{}", l.name);
        arm.links.push(l);
    }
    arm.joints.push(mount_joint);
    for mut j in gripper.joints {
        j.name = format!("{p}{}", j.name);
        j.parent.link = format!("{p}{}", j.parent.link);
        j.child.link = format!("{p}{}", j.child.link);
        if let Some(m) = &mut j.mimic {
            m.joint = format!("{p}{}", m.joint);
        }
        arm.joints.push(j);
    }
    Ok(arm)
}

/// No prefixed gripper name (nor the mount joint's) is also a name in the arm.
fn check_prefix(
    arm: &urdf_rs::Robot,
    gripper: &urdf_rs::Robot,
    gripper_path: &Path,
    p: &str,
) -> Result<()> {
    let arm_names: HashSet<&str> = arm
        .links
        .iter()
        .map(|l| l.name.as_str())
        .chain(arm.joints.iter().map(|j| j.name.as_str()))
        .collect();
    let clash = gripper
        .links
        .iter()
        .map(|l| &l.name)
        .chain(gripper.joints.iter().map(|j| &j.name))
        .map(|n| format!("{p}{n}"))
        .chain(std::iter::once(format!("{p}mount")))
        .find(|n| arm_names.contains(n.as_str()));
    match clash {
        Some(n) => Err(urdf_err(
            gripper_path,
            format!("gripper.prefix: `{n}` is also a name in the arm URDF; choose another prefix"),
        )),
        None => Ok(()),
    }
}

/// How a joint's value follows the drive: `value = multiplier · drive + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// Multiplier of the drive value.
    pub multiplier: f64,
    /// Offset added (m or rad).
    pub offset: f64,
}

impl Mimic {
    /// The drive itself.
    pub const DRIVE: Mimic = Mimic {
        multiplier: 1.0,
        offset: 0.0,
    };

    /// The joint value at drive value `g`.
    pub fn value(&self, g: f64) -> f64 {
        self.multiplier * g + self.offset
    }
}

/// For every URDF joint (by index): how it follows the drive joint `drive` (Some for the drive
/// itself and for every joint whose `<mimic>` chain leads to it), or None. A mimic naming a
/// missing joint, or a chain of mimics that loops, is an error naming the joint.
pub fn mimic_relations(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    drive: usize,
    path: &Path,
) -> Result<Vec<Option<Mimic>>> {
    let rel = (0..urdf.joints.len())
        .map(|j| {
            if j == drive {
                Ok(Some(Mimic::DRIVE))
            } else {
                follow(urdf, index, drive, j, path)
            }
        })
        .collect::<Result<Vec<_>>>()?;
    for (j, m) in rel.iter().enumerate() {
        if let Some(m) = m.filter(|_| j != drive) {
            check_follower(urdf, drive, j, m).map_err(|e| urdf_err(path, e))?;
        }
    }
    Ok(rel)
}

/// A follower's value over the drive's whole URDF range stays inside its own limits (a
/// continuous joint on either side has none to check): an absurd `<mimic>` multiplier or
/// offset would otherwise drive the follower far outside what it can reach.
fn check_follower(
    urdf: &urdf_rs::Robot,
    drive: usize,
    j: usize,
    m: Mimic,
) -> std::result::Result<(), String> {
    use urdf_rs::JointType::{Continuous, Prismatic, Revolute};
    let (d, f) = (&urdf.joints[drive], &urdf.joints[j]);
    let limited = |t: &urdf_rs::JointType| matches!(t, Revolute | Prismatic);
    if !limited(&d.joint_type) || !limited(&f.joint_type) || matches!(f.joint_type, Continuous) {
        return Ok(());
    }
    let ends = [m.value(d.limit.lower), m.value(d.limit.upper)];
    let (lo, hi) = (ends[0].min(ends[1]), ends[0].max(ends[1]));
    let tol = 1e-6 * (1.0 + f.limit.lower.abs().max(f.limit.upper.abs()));
    let inside =
        lo.is_finite() && hi.is_finite() && lo >= f.limit.lower - tol && hi <= f.limit.upper + tol;
    if inside {
        return Ok(());
    }
    Err(format!(
        "joint `{}`: its <mimic> of `{}` (multiplier {}, offset {}) gives {lo:.6e}..{hi:.6e} over the drive's limits {}..{}, outside its own limits {}..{}",
        f.name, d.name, m.multiplier, m.offset, d.limit.lower, d.limit.upper, f.limit.lower, f.limit.upper
    ))
}

/// How joint `start` follows the drive through its `<mimic>` chain, or None if the chain
/// ends elsewhere.
fn follow(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    drive: usize,
    start: usize,
    path: &Path,
) -> Result<Option<Mimic>> {
    let mut chain = Vec::new();
    let mut j = start;
    while j != drive {
        let Some(m) = &urdf.joints[j].mimic else {
            return Ok(None);
        };
        if chain.contains(&j) {
            let names: Vec<&str> = chain
                .iter()
                .map(|&k| urdf.joints[k].name.as_str())
                .collect();
            return Err(urdf_err(
                path,
                format!(
                    "joint `{}`: its <mimic> chain loops ({} -> ...)",
                    urdf.joints[start].name,
                    names.join(" -> ")
                ),
            ));
        }
        chain.push(j);
        j = index.joint(&m.joint).ok_or_else(|| {
            urdf_err(
                path,
                format!(
                    "joint `{}`: <mimic joint=\"{}\"> names no joint of the URDF",
                    urdf.joints[j].name, m.joint
                ),
            )
        })?;
    }
    // Compose from the drive outwards; a direct follower is exactly (m, o).
    let mut rel: Option<Mimic> = None;
    for &c in chain.iter().rev() {
        let m = urdf.joints[c].mimic.as_ref().expect("in the chain");
        let (mul, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        rel = Some(match rel {
            None => Mimic {
                multiplier: mul,
                offset: off,
            },
            Some(r) => Mimic {
                multiplier: mul * r.multiplier,
                offset: mul * r.offset + off,
            },
        });
    }
    Ok(rel)
}
