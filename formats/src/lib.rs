//! The contract between `sketch-bake` and `sketch-runtime`: what a baked asset is
//! (`formats/SPEC.md`), with its reader and writer.
//!
//! - [`extension`]: serde types of the `SKETCH_pencil` glTF extension and [`FORMAT_VERSION`].
//! - [`ktx2`]: KTX 2.0 2D-array textures with mip chains.
//! - [`document`]: a glTF document as JSON + one binary buffer, read from and written to GLB / glTF.
//! - [`accessor`]: bounds-checked accessor reads.
//! - [`corners`]: the corner colouring the runtime draws with.
//! - [`lines`]: feature lines (creases, borders, part edges) baked per mesh.
//! - [`asset`]: a whole baked asset, written and read back with every check of the contract.
//! - [`ReadPolicy`] and [`Limits`]: which files a file may make us read, and how much it may declare.

pub mod accessor;
pub mod asset;
mod atomic;
pub mod corners;
mod decompress;
pub mod document;
mod error;
pub mod extension;
pub mod ktx2;
mod large;
pub mod lines;
#[doc(hidden)]
pub mod parallel;
mod policy;

pub use asset::{
    parse_baked, read_baked, read_baked_with, write_baked, Bake, BakedAsset, BakedTextures,
    PaperStorage, PrimitiveBake, TamStorage,
};
pub use atomic::{hold_writes, write_atomic, write_atomic_unsynced};
pub use document::{Container, GltfDocument};
pub use error::{DataError, FormatError, Located};
pub use extension::{PrincipalDirection, EXTENSION_NAME, FORMAT_VERSION};
pub use ktx2::{Ktx2Texture, Supercompression, TexelFormat};
pub use lines::{LineRole, LineSet, MeshLines};
pub use policy::{read_regular_file, read_regular_prefix, Limits, ReadPolicy};
