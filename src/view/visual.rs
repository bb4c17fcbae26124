//! A robot's visual meshes for a clip: each link's URDF `<visual>` meshes (STL, OBJ) that
//! load, thinned by vertex clustering (vertices merged per cell of a [`GRID`] grid,
//! triangles that collapse dropped) so that a clip stays a few MB. Visual primitives and
//! meshes that do not load are left out (the collision shapes are always drawn).

use std::collections::HashMap;

use crate::geometry::mesh_triangles;
use crate::robot::model::{xyz_rpy, RobotModel};
use crate::view::shapes::{pose7, round, ClipShape};

/// Cell size of the vertex clustering, m.
pub const GRID: f64 = 0.003;
/// Most triangles of all visual meshes of a clip after thinning; more are left out.
pub const MAX_TRIANGLES: usize = 120_000;

/// Vertex clustering (Rossignac and Borrel 1993): every vertex moves to the mean of the
/// vertices in its `grid` cell; triangles with two corners in one cell, and repeats, go.
pub fn thin(
    vertices: &[[f32; 3]],
    triangles: &[[u32; 3]],
    grid: f64,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut cell_of: HashMap<[i64; 3], u32> = HashMap::new();
    let mut sums: Vec<([f64; 3], f64)> = Vec::new();
    let index: Vec<u32> = vertices
        .iter()
        .map(|v| {
            let key = v.map(|x| (x as f64 / grid).floor() as i64);
            let i = *cell_of.entry(key).or_insert_with(|| {
                sums.push(([0.0; 3], 0.0));
                (sums.len() - 1) as u32
            });
            let s = &mut sums[i as usize];
            for (sum, x) in s.0.iter_mut().zip(v) {
                *sum += *x as f64;
            }
            s.1 += 1.0;
            i
        })
        .collect();
    let points = sums.iter().map(|(s, n)| s.map(|x| x / n)).collect();
    let mut seen = std::collections::HashSet::new();
    let tris = triangles
        .iter()
        .filter_map(|t| {
            let c = t.map(|i| index.get(i as usize).copied().unwrap_or(0));
            let distinct = c[0] != c[1] && c[1] != c[2] && c[0] != c[2];
            let mut key = c;
            key.sort_unstable();
            (distinct && seen.insert(key)).then_some(c)
        })
        .collect();
    (points, tris)
}

/// The thinned visual meshes of model link `link`, posed in its frame.
fn link_visuals(robot: &RobotModel, link: usize) -> Vec<ClipShape> {
    let l = &robot.urdf.links[robot.links[link].urdf_link];
    let mut out = Vec::new();
    for v in &l.visual {
        let urdf_rs::Geometry::Mesh { filename, scale } = &v.geometry else {
            continue;
        };
        let scale = scale.map_or([1.0; 3], |s| s.0);
        let Ok((vertices, triangles)) = mesh_triangles(std::path::Path::new(filename), scale)
        else {
            continue;
        };
        let (points, tris) = thin(&vertices, &triangles, GRID);
        out.push(ClipShape::Mesh {
            v: points.iter().flatten().map(|x| round(*x, 4)).collect(),
            i: tris.iter().flatten().copied().collect(),
            p: pose7(&xyz_rpy(&v.origin.xyz.0, &v.origin.rpy.0)),
        });
    }
    out
}

/// The visual meshes of the model links `drawn` (one list each), or none with the reason
/// when there are none or they exceed [`MAX_TRIANGLES`] after thinning.
pub fn visuals(robot: &RobotModel, drawn: &[usize]) -> (Vec<Vec<ClipShape>>, String) {
    let all: Vec<Vec<ClipShape>> = drawn.iter().map(|&m| link_visuals(robot, m)).collect();
    let triangles: usize = all
        .iter()
        .flatten()
        .map(|s| match s {
            ClipShape::Mesh { i, .. } => i.len() / 3,
            _ => 0,
        })
        .sum();
    if triangles == 0 {
        return (Vec::new(), "no visual meshes that load".into());
    }
    if triangles > MAX_TRIANGLES {
        let why = format!(
            "visual meshes left out: {triangles} triangles after thinning > {MAX_TRIANGLES}"
        );
        return (Vec::new(), why);
    }
    (
        all,
        format!(
            "visual meshes: {triangles} triangles (thinned to a {} mm grid)",
            GRID * 1000.0
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clustering_merges_close_vertices_and_drops_collapsed_triangles() {
        // Two triangles: one 1 mm across (collapses at a 3 mm grid), one 10 mm across.
        let v = [
            [0.0001, 0.0001, 0.0],
            [0.0011, 0.0001, 0.0],
            [0.0001, 0.0011, 0.0],
            [0.0101, 0.0001, 0.0],
            [0.0001, 0.0101, 0.0],
        ];
        let (p, t) = thin(&v, &[[0, 1, 2], [0, 3, 4], [0, 3, 4]], GRID);
        assert_eq!(
            t.len(),
            1,
            "the small triangle collapsed, the repeat dropped"
        );
        assert_eq!(p.len(), 3);
        assert!(
            (p[t[0][0] as usize][0] - 0.0004333).abs() < 1e-6,
            "the cell's mean"
        );
    }
}
