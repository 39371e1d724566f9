//! Everything a PSF is made of and the rasterised PSF itself (THEORY §2–§4): image-plane motion
//! paths, shutters, the spec language that names them, and rasterisers whose weights are the
//! exact integral of the continuous PSF over each cell, so they stay finite where the density is
//! singular (start from rest, turnaround points) and a 1e-6 px path keeps its sub-pixel position.
//!
//! Grid convention: cell `(i, j)` covers `[i, i+1) × [j, j+1)` in grid units, `x` right, `y`
//! down; a grid unit is `pitch` pixels (`1/supersample`). Displacement zero sits at
//! [`Psf::origin`] in grid units. Components are rasterised separately and cascaded by discrete
//! convolution (the paper's figure 5: aperture ⊛ motion ⊛ shutter).
//!
//! Inside the folder data flows one way: `path`, `shutter` and `raster` (the grid) → the
//! rasterisers `motion`, `disc`, `gauss`, `focal_plane`, `cascade` → `spec` (the model that names them)
//! → `build`.

mod build;
mod cascade;
mod disc;
mod files;
mod focal_plane;
mod gauss;
mod motion;
pub mod path;
mod path_bounds;
mod raster;
pub mod shutter;
pub mod spec;

pub use build::build;
pub use cascade::cascade;
pub use disc::DiscSpec;
pub use files::{csv_header, sidecar_json};
pub use focal_plane::FocalPlaneSpec;
pub(crate) use gauss::gauss_interval;
pub use gauss::GaussSpec;
pub use path::{Path, PathSpec};
pub use raster::{Options, Psf, MAX_CELLS};
pub use shutter::{Shutter, ShutterSpec};
pub use spec::Model;
