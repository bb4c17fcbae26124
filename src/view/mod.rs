//! Clips: a 3-D replay of one trial as a self-contained HTML page (three.js, bundled under
//! `vendor/three/`), written by `replay --view` and `report --clips`.
//!
//! Modules, in data-flow order: [`shapes`] (parry shapes as the page draws them) and
//! [`visual`] (the URDF's visual meshes, thinned) →
//! [`data`] (the clip's JSON: links, frames, phases, candidates, culprits) → [`page`] (the
//! HTML and [`page::write_clip`]) → [`clips`] (the clips of a report's worst trials).

pub mod clips;
pub mod data;
pub mod page;
pub mod shapes;
pub mod visual;
