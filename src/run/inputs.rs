//! The files a run read — the scene file, the URDF and every mesh its collision and visual
//! geometry names — with their SHA-256, recorded in `run.json` and checked again before a
//! recorded run is resumed, replayed or judged, so a file changed under a run is named.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};
use crate::run::progress::sha256_hex;

/// One file a run read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// Absolute path.
    pub path: String,
    /// SHA-256 of its bytes, lowercase hex.
    pub sha256: String,
}

/// The digests of `scene`, `urdf` and the existing mesh files of `robot` (mesh filenames
/// already resolved), each once, in that order (meshes sorted).
pub fn input_files(
    scene: &Path,
    urdfs: &crate::robot::model::RobotFiles,
    robot: &urdf_rs::Robot,
) -> Result<Vec<InputFile>> {
    let meshes: BTreeSet<PathBuf> = robot
        .links
        .iter()
        .flat_map(|l| {
            let c = l.collision.iter().map(|c| &c.geometry);
            c.chain(l.visual.iter().map(|v| &v.geometry))
        })
        .filter_map(|g| match g {
            urdf_rs::Geometry::Mesh { filename, .. } => Some(PathBuf::from(filename)),
            _ => None,
        })
        .filter(|p| p.is_file())
        .collect();
    let mut out: Vec<InputFile> = Vec::new();
    for p in [scene.to_path_buf(), urdfs.arm.clone()]
        .into_iter()
        .chain(urdfs.gripper.clone())
        .chain(urdfs.srdf.clone())
        .chain(meshes)
    {
        let f = digest(&absolute(&p))?;
        if !out.iter().any(|o| o.path == f.path) {
            out.push(f);
        }
    }
    Ok(out)
}

/// Checks that every recorded file still has its recorded digest; the error names the
/// first file that changed or cannot be read.
pub fn check_inputs(files: &[InputFile]) -> Result<()> {
    for f in files {
        let changed = |gone| HarnessError::InputChanged {
            file: f.path.clone(),
            gone,
        };
        let now = digest(Path::new(&f.path)).map_err(|_| changed(true))?;
        if now.sha256 != f.sha256 {
            return Err(changed(false));
        }
    }
    Ok(())
}

/// `path` made absolute (canonical if it exists).
pub fn absolute(path: &Path) -> PathBuf {
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
}

fn digest(path: &Path) -> Result<InputFile> {
    let bytes = crate::read::bytes(path, crate::read::MESH_LIMIT, "input files")
        .map_err(|e| HarnessError::io(path, "reading", e))?;
    Ok(InputFile {
        path: path.display().to_string(),
        sha256: sha256_hex(&bytes),
    })
}
