//! What stage 2 is told (its settings, the planner's constants among them) and what it tells
//! back about each layer.

use crate::convolve::planner::Costs;

/// Processor settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The convolutions' largest error relative to each band's peak (what the planner plans
    /// for).
    pub relative_error: f64,
    /// Largest space-variance figure (pixels) for which one PSF serves the whole object.
    pub max_variance: f64,
    /// Largest displacement (pixels) timing a travelling curtain's band of lines at its centre
    /// may cost (`blur::bands`): the bands' staircase is periodic, so it gets a tighter budget
    /// than the space-variance figure.
    pub band_displacement: f64,
    /// Side of a region (pixels) when an object is split.
    pub region: usize,
    /// Time steps of the image paths.
    pub path_steps: usize,
    /// Focal-plane shutter cut-off `d` (cycles per pixel), if any.
    pub focal_plane: Option<f64>,
    /// Largest border rendered around the frame for content moving into it, pixels.
    pub max_overscan: usize,
    /// The planner's time constants (the CLI reads them from a calibration file; the library
    /// never reads files for them, so results depend only on the arguments).
    pub costs: Costs,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            relative_error: 5e-6,
            max_variance: 0.5,
            band_displacement: 0.1,
            region: 24,
            path_steps: 256,
            focal_plane: None,
            max_overscan: 128,
            costs: Costs::default(),
        }
    }
}

/// How one layer was blurred.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerReport {
    /// Object index (`None`: the stationary layer).
    pub object: Option<usize>,
    /// Object name.
    pub name: String,
    /// Space-variance figure, pixels: how far the image paths of the object's points stray from
    /// one another; for a shape without bounding points (an infinite plane), how far its
    /// regions' paths do over its visible part.
    pub variance: f64,
    /// Regions blurred (1: one PSF for the object).
    pub regions: usize,
    /// Largest PSF `(width, height)` used.
    pub psf_size: (usize, usize),
    /// Engines the planner chose (distinct, in order of first use).
    pub engines: Vec<crate::convolve::EngineKind>,
    /// Path length of the reference point, pixels.
    pub travel: f64,
    /// Multiply-adds the layer's blur needs at least: for every job, its output cells times its
    /// kernel's non-zeros times the bands with content — the arithmetic floor of stage 2's
    /// convolutions, against which its time is judged.
    pub multiply_adds: f64,
    /// A split moving layer's regions, each with the path stage 2 moved it along (frame pixels),
    /// for the error prediction's model; empty for a layer blurred whole, depth-sliced or under a
    /// travelling curtain.
    pub paths: Vec<crate::render::RegionPath>,
}
