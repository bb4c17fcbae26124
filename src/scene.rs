//! Scene files (`scenes/*.toml`): serde structs, `--set` overrides, and validation.
//!
//! Every number of SPEC §1 is a field here, not a constant in code. Errors name the file,
//! the dotted field path and, for syntax errors, the line and column.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{one_line, HarnessError, Result};
use crate::grasp::acceptance::AcceptanceConfig;
use crate::grasp::candidates::SweepConfig;
use crate::grasp::sampling::{CylinderConfig, TableConfig};
use crate::grasp::seed::SweepParams;
use crate::robot::gripper::GripperConfig;
use crate::robot::ik::IkParams;
use crate::robot::model::{RobotConfig, RobotFiles};
use crate::run::fault::FaultConfig;
use crate::sim::motion::{MotionConfig, PlanConfig};
use crate::sim::robust::RobustConfig;
use crate::sim::settings::PhysicsSettings;
use crate::sim::simulate::{SimConfig, Thresholds};
use crate::sim::world::WorldSpec;

pub mod extends;

/// Outcome thresholds (SPEC §3): the physics module's [`Thresholds`].
pub type OutcomeConfig = Thresholds;

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name used in output folder names.
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// The arm.
    pub robot: RobotConfig,
    /// The gripper: its drive, pads and, for a separate gripper URDF, its mount.
    pub gripper: GripperConfig,
    /// The sampled cylinder.
    pub cylinder: CylinderConfig,
    /// The table.
    pub table: TableConfig,
    /// The seed's candidate sweep.
    pub sweep: SweepParams,
    /// The IK solver.
    pub ik: IkParams,
    /// Candidate acceptance.
    pub acceptance: AcceptanceConfig,
    /// Motion phases.
    pub motion: MotionConfig,
    /// Tugs after the hold (optional; off by default).
    #[serde(default)]
    pub robustness: RobustConfig,
    /// Outcome thresholds.
    pub outcome: OutcomeConfig,
    /// Physics of dynamic trials.
    pub physics: PhysicsSettings,
    /// A deliberate fault on chosen trials, for testing the regression gate (optional;
    /// absent = off, and then nothing changes).
    #[serde(
        default,
        skip_serializing_if = "crate::run::fault::FaultConfig::is_off"
    )]
    pub fault: FaultConfig,
}

/// A scene as loaded: the parsed fields plus where it came from and what was overridden.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The fields.
    pub scene: Scene,
    /// The scene file.
    pub path: PathBuf,
    /// The text of the file, or with an `extends` chain the resolved scene as TOML text
    /// ([`extends::resolve`]); recorded with runs for resume, replay and check.
    pub text: String,
    /// `--set` overrides applied, as given.
    pub overrides: Vec<String>,
}

impl Scene {
    /// The sections the candidate sweep reads.
    pub fn sweep_config(&self) -> SweepConfig<'_> {
        SweepConfig {
            sweep: &self.sweep,
            ik: &self.ik,
            acceptance: &self.acceptance,
            table: &self.table,
        }
    }

    /// The sections the motion plan of a dynamic trial reads.
    pub fn plan_config(&self) -> PlanConfig<'_> {
        PlanConfig {
            motion: &self.motion,
            robustness: &self.robustness,
            ik: &self.ik,
            dt: self.physics.dt,
        }
    }

    /// The sections the simulation of a dynamic trial reads.
    pub fn sim_config(&self) -> SimConfig<'_> {
        SimConfig {
            world: WorldSpec {
                physics: &self.physics,
                table: &self.table,
                cylinder_friction: self.cylinder.friction,
            },
            motion: &self.motion,
            thresholds: &self.outcome,
        }
    }
}

impl std::ops::Deref for LoadedScene {
    type Target = Scene;

    /// The scene's fields.
    fn deref(&self) -> &Scene {
        &self.scene
    }
}

impl LoadedScene {
    /// The URDF path, resolved against the scene file's folder.
    pub fn urdf_path(&self) -> PathBuf {
        self.dir().join(&self.scene.robot.urdf)
    }

    /// The robot's URDF files (arm, and a separate gripper if any), resolved against the
    /// scene file's folder; `package://` URIs are looked for in `robot.package_paths`, then
    /// in `ROS_PACKAGE_PATH`'s folders.
    pub fn robot_files(&self) -> RobotFiles {
        let mut package_paths = self.package_paths();
        package_paths.extend(crate::robot::urdf::ros_package_path());
        RobotFiles {
            arm: self.urdf_path(),
            gripper: self.scene.gripper.urdf.as_ref().map(|g| self.dir().join(g)),
            package_paths,
            srdf: self.scene.robot.srdf.as_ref().map(|s| self.dir().join(s)),
        }
    }

    fn dir(&self) -> &Path {
        self.path.parent().unwrap_or_else(|| Path::new("."))
    }

    /// The `robot.package_paths`, each resolved against the scene file's folder.
    pub fn package_paths(&self) -> Vec<PathBuf> {
        let dir = self.dir();
        self.scene
            .robot
            .package_paths
            .iter()
            .map(|p| dir.join(p))
            .collect()
    }
}

pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn scene_err(path: &Path, message: impl Into<String>) -> HarnessError {
    HarnessError::Scene {
        file: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads, overrides, parses and validates a scene file.
///
/// ```
/// let s = grasp_harness::scene::load(
///     "scenes/default.toml".as_ref(),
///     &["physics.finger_friction=0.5".to_string()],
/// )?;
/// assert_eq!(s.physics.finger_friction, 0.5);
/// assert_eq!(s.overrides, ["physics.finger_friction=0.5"]);
/// let set = ["physics.arm_friction=-1".to_string()];
/// let bad = grasp_harness::scene::load("scenes/default.toml".as_ref(), &set).unwrap_err();
/// assert_eq!(
///     bad.to_string(),
///     "scenes/default.toml: physics.arm_friction: must be a finite number >= 0, got -1"
/// );
/// # Ok::<(), grasp_harness::error::HarnessError>(())
/// ```
pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedScene> {
    let text = crate::read::text(path).map_err(|e| HarnessError::io(path, "reading scene", e))?;
    load_str(path, &text, overrides)
}

/// Parses a scene from text (`path` is used for messages, relative URDF paths and the
/// `extends` parent, which is read from disk).
pub fn load_str(path: &Path, text: &str, overrides: &[String]) -> Result<LoadedScene> {
    let resolved = extends::resolve(path, text)?;
    let positions = resolved.is_none();
    let text = resolved.as_deref().unwrap_or(text);
    let scene = parse_with_position(path, text, positions)?;
    let scene = if overrides.is_empty() {
        scene
    } else {
        apply_overrides(path, text, overrides)?
    };
    validate(&scene).map_err(|m| scene_err(path, m))?;
    Ok(LoadedScene {
        scene,
        path: path.to_path_buf(),
        text: text.to_string(),
        overrides: overrides.to_vec(),
    })
}

/// Scene fields that were renamed or replaced, with what to write instead.
const RENAMED: &[(&str, &str)] = &[
    (
        "physics.finger_max_force",
        "was replaced by physics.grip_force, the normal force of each pad in N for any \
         gripper (the drive's force or torque now follows from the linkage)",
    ),
    (
        "physics.finger_kp",
        "was removed: the gripper is held open with its grip effort (remove the field)",
    ),
    (
        "physics.finger_kd",
        "was removed: the gripper is held open with its grip effort (remove the field)",
    ),
];

/// The message for a field named in [`RENAMED`], if `path` is one.
fn renamed(path: &str) -> Option<String> {
    RENAMED
        .iter()
        .find(|(old, _)| *old == path)
        .map(|(old, new)| format!("`{old}` {new}"))
}

/// A serde message, or the [`RENAMED`] hint when it is about an unknown field that was
/// renamed (`section` is the path of the table it was found in).
fn field_message(section: &str, message: &str) -> String {
    let unknown = message
        .strip_prefix("unknown field `")
        .and_then(|m| m.split('`').next());
    unknown
        .and_then(|f| renamed(&format!("{section}.{f}")))
        .unwrap_or_else(|| one_line(message))
}

/// The scene in `text`; errors name the field and, with `positions` (the text is the
/// file's, not a resolved `extends` chain), the line and column.
fn parse_with_position(path: &Path, text: &str, positions: bool) -> Result<Scene> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize::<_, Scene>(de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        let mut msg = String::new();
        if let Some(span) = inner.span().filter(|_| positions) {
            let (l, c) = line_col(text, span.start);
            msg.push_str(&format!("line {l}, column {c}: "));
        }
        if field != "." && !field.is_empty() {
            msg.push_str(&format!("field `{field}`: "));
        }
        msg.push_str(&field_message(&field, inner.message()));
        scene_err(path, msg)
    })
}

/// The scene file's TOML tree with `section.field=value` overrides applied exactly as the
/// loader applies them (used by the loader, the gate's settings diff and the report).
pub fn overridden_table(path: &Path, text: &str, overrides: &[String]) -> Result<toml::Table> {
    let mut root: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| scene_err(path, one_line(e.message())))?;
    for ov in overrides {
        set_path(&mut root, ov)?;
    }
    Ok(root)
}

/// Applies `section.field=value` overrides to the TOML tree, then deserialises again.
fn apply_overrides(path: &Path, text: &str, overrides: &[String]) -> Result<Scene> {
    let root = overridden_table(path, text, overrides)?;
    let value = toml::Value::Table(root);
    serde_path_to_error::deserialize::<_, Scene>(value).map_err(|e| {
        HarnessError::arg("--set", {
            let field = e.path().to_string();
            let message = field_message(&field, e.into_inner().message());
            format!("field `{field}`: {message}")
        })
    })
}

fn set_path(root: &mut toml::Table, ov: &str) -> Result<()> {
    let (key, raw) = ov.split_once('=').ok_or_else(|| {
        HarnessError::arg("--set", format!("`{ov}`: expected section.field=value"))
    })?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(HarnessError::arg(
            "--set",
            format!("`{ov}`: empty path component"),
        ));
    }
    let mut parsed = Some(set_value(raw));
    let mut table = root;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let here = parts[..=i].join(".");
        if last {
            let existing = table.get(*part).ok_or_else(|| {
                let why = renamed(&here).unwrap_or(format!("no field `{here}` in the scene"));
                HarnessError::arg("--set", format!("`{key}`: {why}"))
            })?;
            let new = coerce(existing, parsed.take().expect("set once"))
                .map_err(|m| HarnessError::arg("--set", format!("`{key}`: {m}")))?;
            table.insert(part.to_string(), new);
        } else {
            table = match table.get_mut(*part) {
                Some(toml::Value::Table(t)) => t,
                Some(_) => {
                    return Err(HarnessError::arg(
                        "--set",
                        format!("`{key}`: `{here}` is a value, not a section"),
                    ))
                }
                None => {
                    return Err(HarnessError::arg(
                        "--set",
                        format!("`{key}`: no section `{here}` in the scene"),
                    ))
                }
            };
        }
    }
    Ok(())
}

/// The value of a `--set` override's text: a TOML value; a bare word that is not TOML
/// becomes a string.
fn set_value(raw: &str) -> toml::Value {
    format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.trim().to_string()))
}

/// The canonical text of a `--set` value (or a `--vary` value): the value as parsed, whole
/// numbers as floats, so that `0.5`, `5e-1` and ` 0.50` give one text (`1` and `1.0` too,
/// as a float field reads both).
pub fn value_key(raw: &str) -> String {
    fn norm(v: toml::Value) -> toml::Value {
        use toml::Value as V;
        match v {
            V::Integer(i) => V::Float(i as f64),
            V::Array(a) => V::Array(a.into_iter().map(norm).collect()),
            V::Table(t) => V::Table(t.into_iter().map(|(k, v)| (k, norm(v))).collect()),
            v => v,
        }
    }
    norm(set_value(raw)).to_string()
}

/// The canonical form of a `--set section.field=value` override: the path without spaces,
/// the value's [`value_key`] (an override without `=` stays as given).
pub fn override_key(ov: &str) -> String {
    match ov.split_once('=') {
        Some((k, v)) => format!("{}={}", k.trim(), value_key(v)),
        None => ov.to_string(),
    }
}

/// Whether two lists of `--set` overrides mean the same ([`override_key`] of each, in order).
pub fn same_overrides(a: &[String], b: &[String]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || override_key(x) == override_key(y))
}

fn type_name(v: &toml::Value) -> &'static str {
    v.type_str()
}

fn coerce(existing: &toml::Value, new: toml::Value) -> std::result::Result<toml::Value, String> {
    use toml::Value as V;
    match (existing, new) {
        (V::Float(_), V::Integer(i)) => Ok(V::Float(i as f64)),
        (V::Float(_), V::String(s)) if matches!(s.as_str(), "nan" | "inf" | "-inf") => {
            Ok(V::Float(s.parse().unwrap_or(f64::NAN)))
        }
        (V::Array(_), V::Array(a)) => Ok(V::Array(a)),
        // A number for a `{ min, max }` range: the fixed value (see `UniformRange`).
        (V::Table(t), n @ (V::Float(_) | V::Integer(_)))
            if t.len() == 2 && t.contains_key("min") && t.contains_key("max") =>
        {
            Ok(n)
        }
        (V::Table(t), n) if t.len() == 2 && t.contains_key("min") && t.contains_key("max") => Err(
            format!(
                "is a range {{ min, max }}; give a number (a fixed value) or set .min and .max (got {})",
                type_name(&n)
            ),
        ),
        (V::Table(_), n) => Err(format!(
            "is a section; set one of its fields instead (got {})",
            type_name(&n)
        )),
        (e, n) if std::mem::discriminant(e) == std::mem::discriminant(&n) => Ok(n),
        (e, n) => Err(format!(
            "expected a {}, got a {} `{}`",
            type_name(e),
            type_name(&n),
            n
        )),
    }
}

/// The longest scene `name` (it is part of output folder names).
pub const MAX_NAME_LEN: usize = 100;

/// Checks that the scene's `name` is a plain file-name component — ASCII letters, digits,
/// `.`, `_` and `-`, at most [`MAX_NAME_LEN`] characters, not `.` or `..` — since it names
/// the default output folder (`results/<name>-…`, `results/sweep-<name>-…`): a `/`, a `..`
/// or an absolute name would write elsewhere.
fn check_name(name: &str) -> std::result::Result<(), String> {
    let plain = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c));
    if plain && !name.is_empty() && name.len() <= MAX_NAME_LEN && name != "." && name != ".." {
        return Ok(());
    }
    Err(format!(
        "name: must be a plain file-name part of 1..={MAX_NAME_LEN} ASCII letters, digits, `.`, `_` or `-` (not `.` or `..`): it names the output folder; got {name:?}"
    ))
}

/// Checks the values that parse but cannot be right. Returns a message naming the field.
pub fn validate(s: &Scene) -> std::result::Result<(), String> {
    check_name(&s.name)?;
    let r = &s.robot;
    r.validate()?;
    let c = &s.cylinder;
    c.validate()?;
    s.table.validate()?;
    crate::grasp::sampling::check_on_table(c, &s.table)?;
    s.gripper.validate()?;
    if r.arm_joints.len() < MIN_ARM_DOF {
        return Err(format!(
            "robot.arm_joints: a grasp pose is 6-D (position and orientation); an arm needs at least {MIN_ARM_DOF} joints, got {}",
            r.arm_joints.len()
        ));
    }

    s.sweep.validate()?;

    s.ik.validate()?;
    s.acceptance.validate()?;

    s.motion.validate()?;
    s.robustness.validate()?;
    s.outcome.validate()?;
    s.fault.validate()?;
    s.physics.validate()?;
    check_step_count(s)?;
    s.robustness.check_dt(s.physics.dt)
}

/// Fewest arm joints that can reach a 6-D grasp pose.
pub const MIN_ARM_DOF: usize = 6;

/// The largest cylinder of the scene fits between the pads of the open gripper (the
/// opening derived from the URDF, [`crate::robot::model::GripperModel::opening`]).
pub fn check_opening(s: &Scene, opening: f64) -> std::result::Result<(), String> {
    let d = 2.0 * s.cylinder.radius.max;
    if d >= opening {
        return Err(format!(
            "cylinder.radius.max: a cylinder of radius {} (diameter {d:.3} m) does not fit the open gripper ({opening:.3} m between gripper.pad_links at gripper.open, from the URDF)",
            s.cylinder.radius.max
        ));
    }
    Ok(())
}

/// Most physics steps one dynamic trial may take (about 45 s of computing at 44 µs a step):
/// a time step far below the motion's durations would otherwise run a trial for hours.
pub const MAX_STEPS_PER_TRIAL: u64 = 1_000_000;

/// The motion's total duration, tugs included, at `physics.dt` stays within
/// [`MAX_STEPS_PER_TRIAL`].
fn check_step_count(s: &Scene) -> std::result::Result<(), String> {
    let (m, p, r) = (&s.motion, &s.physics, &s.robustness);
    let tugs = if r.enabled {
        r.duration(r.directions.len() * r.accelerations.len())
    } else {
        0.0
    };
    let total = m.pregrasp + m.approach + m.close + m.lift + m.hold + tugs;
    let steps = (total / p.dt).ceil();
    if steps > MAX_STEPS_PER_TRIAL as f64 {
        return Err(format!(
            "physics.dt: a trial of {total} s (the motion.* durations and the robustness tugs) would take {steps:.0} steps at dt = {} s, more than the bound {MAX_STEPS_PER_TRIAL}",
            p.dt
        ));
    }
    Ok(())
}
