//! Reading URDF files: XML parsing with urdf-rs, mesh URI resolution (a missing mesh is
//! an error, never silently dropped geometry), and the one index of the URDF's names and
//! tree that every later step uses ([`UrdfIndex`]).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use crate::error::{one_line, HarnessError, Result};
use crate::robot::urdf_values::check_values;

/// A URDF error naming the file.
pub fn urdf_err(file: &Path, message: impl Into<String>) -> HarnessError {
    HarnessError::Urdf {
        file: file.to_path_buf(),
        message: message.into(),
    }
}

/// Resolves a mesh URI against the URDF's folder with no extra package paths
/// ([`resolve_mesh_with`]).
pub fn resolve_mesh(uri: &str, urdf_dir: &Path) -> std::result::Result<PathBuf, Vec<PathBuf>> {
    resolve_mesh_with(uri, urdf_dir, &[])
}

/// Resolves a mesh URI against the URDF's folder. `package://NAME/rest` is looked for in
/// every ancestor A of `urdf_dir` (inclusive, nearest first): `A/rest` if A is named NAME,
/// then `A/NAME/rest`; then in each of `package_paths` P the same way (`P/rest` if P is
/// named NAME, then `P/NAME/rest`) — the ROS_PACKAGE_PATH idea. `file://` URIs are
/// absolute paths; anything else is a path relative to `urdf_dir`. Returns the first
/// existing file or the places tried, in order.
pub fn resolve_mesh_with(
    uri: &str,
    urdf_dir: &Path,
    package_paths: &[PathBuf],
) -> std::result::Result<PathBuf, Vec<PathBuf>> {
    let candidates: Vec<PathBuf> = if let Some(rest) = uri.strip_prefix("package://") {
        let (name, tail) = rest.split_once('/').unwrap_or((rest, ""));
        let mut v = Vec::new();
        for a in urdf_dir
            .ancestors()
            .chain(package_paths.iter().map(PathBuf::as_path))
        {
            if a.file_name().is_some_and(|n| n == name) {
                v.push(a.join(tail));
            }
            v.push(a.join(name).join(tail));
        }
        let mut seen = HashSet::new();
        v.retain(|p| seen.insert(p.clone()));
        v
    } else if let Some(rest) = uri.strip_prefix("file://") {
        vec![PathBuf::from(rest)]
    } else {
        vec![urdf_dir.join(uri)]
    };
    match candidates.iter().find(|c| c.is_file()) {
        Some(c) => Ok(c.canonicalize().unwrap_or_else(|_| c.clone())),
        None => Err(candidates),
    }
}

/// Reads and parses a URDF file, resolving every mesh URI (a missing mesh is an error).
pub fn read_urdf(path: &Path) -> Result<urdf_rs::Robot> {
    read_urdf_with(path, &[])
}

/// [`read_urdf`] with extra folders searched for `package://` meshes (the scene's
/// `robot.package_paths`, already resolved against the scene's folder).
pub fn read_urdf_with(path: &Path, package_paths: &[PathBuf]) -> Result<urdf_rs::Robot> {
    let text = crate::read::text(path).map_err(|e| HarnessError::io(path, "reading URDF", e))?;
    if let Some(m) = xacro_message(path, &text, "urdf") {
        return Err(urdf_err(path, m));
    }
    parse_urdf_with(&text, path, package_paths)
}

/// The one-line message for a xacro file given where a URDF (`kind` "urdf") or SRDF
/// ("srdf") is expected: by its `.xacro` name, or by xacro markup in its text (a `<xacro:`
/// element, a `$(find ...)` or `$(arg ...)`). It gives the command that expands it. None for a file
/// that is neither.
pub fn xacro_message(path: &Path, text: &str, kind: &str) -> Option<String> {
    let named = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xacro"));
    // A namespace declaration alone is common in expanded files; xacro elements and
    // substitution args are not.
    let markup = text.contains("<xacro:") || text.contains("$(find ") || text.contains("$(arg ");
    if !named && !markup {
        return None;
    }
    let file = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let stem = file
        .strip_suffix(".xacro")
        .unwrap_or(&file)
        .trim_end_matches(&format!(".{kind}"));
    let out = path.with_file_name(format!("{stem}.{kind}"));
    let fields = if kind == "urdf" {
        "robot.urdf or gripper.urdf"
    } else {
        "robot.srdf"
    };
    Some(format!(
        "this is a xacro file (ROS macros), not a plain {}: expand it first with `xacro {} > {}` (pip install xacro, or `ros2 run xacro xacro`; add the arguments it needs as name:=value) and name the result in the scene ({fields})",
        kind.to_uppercase(),
        path.display(),
        out.display(),
    ))
}

/// The folders of the `ROS_PACKAGE_PATH` environment variable (searched for `package://`
/// URIs after `robot.package_paths`), in order; none when it is unset or empty.
pub fn ros_package_path() -> Vec<PathBuf> {
    std::env::var_os("ROS_PACKAGE_PATH")
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// Parses URDF text as if read from `path` (mesh URIs resolve against its folder). A
/// collision mesh that is not found, or not in a supported format
/// ([`crate::geometry::MESH_FORMATS`]), is an error; visual meshes are only drawn in clips,
/// so one that is not found or not readable is left as written (and left out of clips).
pub fn parse_urdf(text: &str, path: &Path) -> Result<urdf_rs::Robot> {
    parse_urdf_with(text, path, &[])
}

/// [`parse_urdf`] with extra folders searched for `package://` meshes.
pub fn parse_urdf_with(
    text: &str,
    path: &Path,
    package_paths: &[PathBuf],
) -> Result<urdf_rs::Robot> {
    // urdf-rs's XML layer (RustyXML) panics on some malformed input (an unbound namespace
    // prefix, found by fuzzing): that is malformed XML too, not a crash.
    let text = declare_prefixes(text);
    let parsed = crate::panics::catch_quietly(|| urdf_rs::read_from_string(&text))
        .map_err(|m| urdf_err(path, format!("malformed URDF: {}", one_line(&m))))?;
    let mut robot = parsed.map_err(|e| {
        urdf_err(
            path,
            format!("malformed URDF: {}", one_line(&e.to_string())),
        )
    })?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    for link in &mut robot.links {
        for c in &mut link.collision {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &mut c.geometry {
                if !crate::geometry::is_supported_mesh(Path::new(filename.as_str())) {
                    return Err(urdf_err(
                        path,
                        format!(
                            "link `{}`: collision mesh `{filename}` is not in a supported format (supported: {})",
                            link.name,
                            crate::geometry::supported_formats()
                        ),
                    ));
                }
                *filename = resolved(filename, &dir, package_paths).map_err(|tried| {
                    let more = if filename.starts_with("package://") {
                        "; a package:// URI is also looked for in robot.package_paths and ROS_PACKAGE_PATH"
                    } else {
                        ""
                    };
                    urdf_err(
                        path,
                        format!(
                            "link `{}`: mesh `{filename}` not found (tried {tried}){more}",
                            link.name
                        ),
                    )
                })?;
            }
        }
        for v in &mut link.visual {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &mut v.geometry {
                if let Ok(p) = resolved(filename, &dir, package_paths) {
                    *filename = p;
                }
            }
        }
    }
    Ok(robot)
}

/// Vendors' URDFs use tool-specific XML namespaces without declaring them (`drake:` in the
/// UR5e's `<limit drake:acceleration=…>` and the 2F-85's `<drake:collision_filter_group>`),
/// which urdf-rs's XML layer rejects as unbound prefixes. Declares every prefix used in a tag
/// or attribute name and not declared on the root `<robot>` element, so those elements parse
/// and are ignored like any unknown element. Text without a `<robot` tag is left alone.
pub fn declare_prefixes(text: &str) -> std::borrow::Cow<'_, str> {
    let Some(root) = find_root(text) else {
        return text.into();
    };
    let mut prefixes: Vec<&str> = Vec::new();
    let bytes = text.as_bytes();
    for (i, _) in text.match_indices(':') {
        // A name `p:local` starts after `<`, `</` or whitespace inside a tag.
        // After the last character that cannot be in a name (which may be several bytes long).
        let start = text[..i]
            .char_indices()
            .rev()
            .find(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.'))
            .map_or(0, |(k, c)| k + c.len_utf8());
        let prefix = &text[start..i];
        let before = start.checked_sub(1).map(|k| bytes[k]);
        let after_ok = bytes
            .get(i + 1)
            .is_some_and(|b| b.is_ascii_alphabetic() || *b == b'_');
        let named = matches!(before, Some(b'<' | b'/' | b' ' | b'\t' | b'\n' | b'\r'));
        if !named || !after_ok || prefix.is_empty() || prefix == "xmlns" || prefix == "xml" {
            continue;
        }
        if !prefix.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
            continue;
        }
        if !prefixes.contains(&prefix) && !text.contains(&format!("xmlns:{prefix}=")) {
            prefixes.push(prefix);
        }
    }
    if prefixes.is_empty() {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + 64 * prefixes.len());
    out.push_str(&text[..root]);
    for p in prefixes {
        out.push_str(&format!(" xmlns:{p}=\"urn:grasp-harness:undeclared:{p}\""));
    }
    out.push_str(&text[root..]);
    out.into()
}

/// Byte offset just after `<robot` of the root element's start tag.
fn find_root(text: &str) -> Option<usize> {
    text.match_indices("<robot").find_map(|(i, m)| {
        let end = i + m.len();
        let next = text.as_bytes().get(end)?;
        (next.is_ascii_whitespace() || *next == b'>' || *next == b'/').then_some(end)
    })
}

/// [`resolve_mesh_with`] as a path string, or the places tried as one list.
fn resolved(
    uri: &str,
    dir: &Path,
    package_paths: &[PathBuf],
) -> std::result::Result<String, String> {
    resolve_mesh_with(uri, dir, package_paths)
        .map(|p| p.to_string_lossy().into_owned())
        .map_err(|tried| tried_list(&tried))
}

/// The most places a "mesh not found" message lists.
const MAX_TRIED_LISTED: usize = 10;

/// `a, b, c`: the places a mesh was looked for, at most [`MAX_TRIED_LISTED`] of them, then
/// `… and N more` (20 000 package paths make one short line, not a 700 KB one).
fn tried_list(tried: &[PathBuf]) -> String {
    let mut s = tried
        .iter()
        .take(MAX_TRIED_LISTED)
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if tried.len() > MAX_TRIED_LISTED {
        s.push_str(&format!(" … and {} more", tried.len() - MAX_TRIED_LISTED));
    }
    s
}

/// The URDF's names and tree, checked once: every joint joins two distinct known links,
/// every link and joint name is unique, and no link has two parents. The kinematic model
/// and (through it) the physics arm use these indices; nothing else looks names up.
#[derive(Debug)]
pub struct UrdfIndex<'a> {
    links: HashMap<&'a str, usize>,
    joints: HashMap<&'a str, usize>,
    /// For each link (URDF order), the joint attaching it to its parent; None for a root.
    parent_joint: Vec<Option<usize>>,
}

impl<'a> UrdfIndex<'a> {
    /// Indexes `urdf`'s links and joints, checks the joints' links and every value
    /// ([`check_values`]). Errors name `path` and the joint or link.
    pub fn new(urdf: &'a urdf_rs::Robot, path: &Path) -> Result<Self> {
        check_values(urdf).map_err(|e| urdf_err(path, e))?;
        let mut links = HashMap::with_capacity(urdf.links.len());
        for (i, l) in urdf.links.iter().enumerate() {
            if links.insert(l.name.as_str(), i).is_some() {
                return Err(urdf_err(
                    path,
                    format!("link `{}` is defined twice", l.name),
                ));
            }
        }
        let mut joints = HashMap::with_capacity(urdf.joints.len());
        let mut children = HashSet::with_capacity(urdf.joints.len());
        for (ji, j) in urdf.joints.iter().enumerate() {
            if joints.insert(j.name.as_str(), ji).is_some() {
                return Err(urdf_err(
                    path,
                    format!("joint `{}` is defined twice", j.name),
                ));
            }
            if !children.insert(j.child.link.as_str()) {
                return Err(urdf_err(
                    path,
                    format!(
                        "link `{}` is the child of more than one joint",
                        j.child.link
                    ),
                ));
            }
            if j.child.link == j.parent.link {
                return Err(urdf_err(
                    path,
                    format!("joint `{}` joins link `{}` to itself", j.name, j.child.link),
                ));
            }
        }
        let mut parent_joint = vec![None; urdf.links.len()];
        for (ji, j) in urdf.joints.iter().enumerate() {
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(urdf_err(
                        path,
                        format!("joint `{}` names unknown link `{l}`", j.name),
                    ));
                }
            }
            parent_joint[links[j.child.link.as_str()]] = Some(ji);
        }
        Ok(UrdfIndex {
            links,
            joints,
            parent_joint,
        })
    }

    /// Index in `urdf.links` of the link named `name`.
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.get(name).copied()
    }

    /// Index in `urdf.joints` of the joint named `name`.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.get(name).copied()
    }

    /// Index in `urdf.joints` of the joint attaching link `link` to its parent (None for
    /// the root).
    pub fn parent_joint(&self, link: usize) -> Option<usize> {
        self.parent_joint[link]
    }

    /// Link indices with parents before children: breadth-first from the one root,
    /// children in joint order (linear in the size of the URDF). Errors unless there is exactly one root and every link
    /// hangs from it.
    pub fn topological_order(&self, urdf: &urdf_rs::Robot, path: &Path) -> Result<Vec<usize>> {
        let n = urdf.links.len();
        let roots: Vec<usize> = (0..n).filter(|&i| self.parent_joint[i].is_none()).collect();
        if roots.len() != 1 {
            return Err(urdf_err(
                path,
                format!("expected one root link, found {}", roots.len()),
            ));
        }
        let mut order = Vec::with_capacity(n);
        let mut placed = vec![false; n];
        order.push(roots[0]);
        placed[roots[0]] = true;
        // Each link's children in joint order: one pass over the joints, not one per link.
        let mut children = vec![Vec::new(); n];
        for j in &urdf.joints {
            children[self.links[j.parent.link.as_str()]].push(self.links[j.child.link.as_str()]);
        }
        let mut head = 0;
        while head < order.len() {
            for &c in &children[order[head]] {
                if !placed[c] {
                    placed[c] = true;
                    order.push(c);
                }
            }
            head += 1;
        }
        if order.len() != n {
            let lost: Vec<&str> = (0..n)
                .filter(|&i| !placed[i])
                .map(|i| urdf.links[i].name.as_str())
                .collect();
            return Err(urdf_err(
                path,
                format!(
                    "links not connected to the root `{}` (a kinematic loop?): {}",
                    urdf.links[roots[0]].name,
                    lost.join(", ")
                ),
            ));
        }
        Ok(order)
    }
}
