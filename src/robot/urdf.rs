//! Reading URDF files: XML parsing with urdf-rs and mesh URI resolution (a missing mesh is
//! an error, never silently dropped geometry).

use std::path::{Path, PathBuf};

use crate::error::{one_line, HarnessError, Result};

/// A URDF error naming the file.
pub fn urdf_err(file: &Path, message: impl Into<String>) -> HarnessError {
    HarnessError::Urdf {
        file: file.to_path_buf(),
        message: message.into(),
    }
}

/// Resolves a mesh URI against the URDF's folder: `package://pkg/rest` tries
/// `<dir>/pkg/rest`, `<dir>/rest` and `<dir>/../pkg/rest`; `file://` and relative paths
/// are taken as paths. Returns the first existing file or the list of places tried.
pub fn resolve_mesh(uri: &str, urdf_dir: &Path) -> std::result::Result<PathBuf, Vec<PathBuf>> {
    let mut tried = Vec::new();
    let candidates: Vec<PathBuf> = if let Some(rest) = uri.strip_prefix("package://") {
        let mut v = vec![urdf_dir.join(rest)];
        if let Some((_, tail)) = rest.split_once('/') {
            v.push(urdf_dir.join(tail));
        }
        v.push(urdf_dir.join("..").join(rest));
        v
    } else if let Some(rest) = uri.strip_prefix("file://") {
        vec![PathBuf::from(rest)]
    } else {
        vec![urdf_dir.join(uri)]
    };
    for c in candidates {
        if c.is_file() {
            return Ok(c);
        }
        tried.push(c);
    }
    Err(tried)
}

/// Reads and parses a URDF file, resolving every mesh URI (a missing mesh is an error).
pub fn read_urdf(path: &Path) -> Result<urdf_rs::Robot> {
    let text =
        std::fs::read_to_string(path).map_err(|e| HarnessError::io(path, "reading URDF", e))?;
    parse_urdf(&text, path)
}

/// Parses URDF text as if read from `path` (mesh URIs resolve against its folder).
pub fn parse_urdf(text: &str, path: &Path) -> Result<urdf_rs::Robot> {
    let mut robot = urdf_rs::read_from_string(text).map_err(|e| {
        urdf_err(
            path,
            format!("malformed URDF: {}", one_line(&e.to_string())),
        )
    })?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    for link in &mut robot.links {
        let name = link.name.clone();
        let geoms = link
            .collision
            .iter_mut()
            .map(|c| &mut c.geometry)
            .chain(link.visual.iter_mut().map(|v| &mut v.geometry));
        for g in geoms {
            if let urdf_rs::Geometry::Mesh { filename, .. } = g {
                match resolve_mesh(filename, &dir) {
                    Ok(p) => *filename = p.to_string_lossy().into_owned(),
                    Err(tried) => {
                        return Err(urdf_err(
                            path,
                            format!(
                                "link `{name}`: mesh `{filename}` not found (tried {})",
                                tried
                                    .iter()
                                    .map(|p| p.display().to_string())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        ))
                    }
                }
            }
        }
    }
    Ok(robot)
}
