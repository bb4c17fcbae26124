//! Dense collision meshes load in bounded time: vertices are deduplicated (an STL repeats
//! each one in every triangle) and the hull is built on the unique set, so a 100 000-triangle
//! sphere — every vertex on its hull, the worst case — loads in well under the seconds it
//! took (5 s; 4 s allowed here on a loaded machine, 0.6 s measured alone); above the documented triangle limit the error says how to simplify the mesh.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use grasp_harness::geometry::{mesh_shapes, to_vector, MeshCollision, MAX_HULL_TRIANGLES};

/// Writes a binary STL of a UV sphere of radius 5 cm with about `n` triangles; returns
/// the number written.
fn sphere_stl(path: &Path, n: usize) -> usize {
    let segs = (n as f64).sqrt() as usize;
    let rings = (n / (2 * segs) + 1).max(2);
    let p = |i: usize, j: usize| {
        let (th, ph) = (
            std::f32::consts::PI * i as f32 / rings as f32,
            2.0 * std::f32::consts::PI * j as f32 / segs as f32,
        );
        [
            0.05 * th.sin() * ph.cos(),
            0.05 * th.sin() * ph.sin(),
            0.05 * th.cos(),
        ]
    };
    let mut tris = Vec::new();
    for i in 0..rings {
        for j in 0..segs {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if i > 0 {
                tris.push([a, b, d]);
            }
            if i + 1 < rings {
                tris.push([b, c, d]);
            }
        }
    }
    let mut out = Vec::with_capacity(84 + 50 * tris.len());
    out.extend_from_slice(&[0u8; 80]);
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in &tris {
        out.extend_from_slice(&[0u8; 12]);
        for v in t.iter().flatten() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    std::fs::File::create(path)
        .unwrap()
        .write_all(&out)
        .unwrap();
    tris.len()
}

fn load(path: &Path) -> (Result<usize, String>, f64) {
    let start = Instant::now();
    let one = to_vector(&nalgebra::Vector3::new(1.0, 1.0, 1.0));
    let r = mesh_shapes(path, one, MeshCollision::ConvexHull);
    (r.map(|s| s.len()), start.elapsed().as_secs_f64())
}

#[test]
fn a_100k_triangle_sphere_loads_as_one_hull_in_well_under_the_old_time() {
    let d = tempfile::tempdir().unwrap();
    for (n, limit_s) in [(10_000, 1.0), (100_000, 4.0)] {
        let p = d.path().join(format!("sphere{n}.stl"));
        let written = sphere_stl(&p, n);
        let (r, secs) = load(&p);
        eprintln!("{written} triangles: {secs:.2} s");
        assert_eq!(r.unwrap(), 1, "one hull");
        assert!(
            secs < limit_s,
            "{written} triangles took {secs:.2} s (limit {limit_s} s)"
        );
    }
}

#[test]
fn a_mesh_over_the_triangle_limit_is_an_error_that_says_how_to_simplify() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("dense.stl");
    let written = sphere_stl(&p, 1_000_000);
    assert!(written > MAX_HULL_TRIANGLES);
    let (r, secs) = load(&p);
    let e = r.unwrap_err();
    assert!(e.contains(&format!("{written} triangles")), "{e}");
    assert!(e.contains("simplify") && e.contains("Decimat"), "{e}");
    assert!(secs < 10.0, "refused only after {secs:.1} s");
}
