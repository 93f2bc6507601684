//! What the workspace's tests and benchmarks share, written once: parametric meshes (the torus
//! every benchmark measures), a generated many-part assembly, KTX2 textures to feed the readers, and child processes with a
//! deadline. A dev-dependency only: nothing here ships.

mod assembly;
mod ktx2;
mod mesh;
mod process;

pub use assembly::assembly;
pub use ktx2::{patterned_texture, texture};
pub use mesh::{bounds, cube, grid, torus, Mesh, TORUS_RADII};
pub use process::output_within;
