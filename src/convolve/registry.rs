//! Every engine in one list, and a handle on one of them: adding an engine is its file and one
//! line in [`ENGINES`].

use super::direct::Direct;
use super::engine::Engine;
use super::fft::Fft;
use super::lattice::Lattice;
use super::model::{Constant, Costs, OVERHEAD, PER_OUTPUT};
use super::overlap_save::OverlapSave;
use super::running::Running;
use super::separable::Separable;
use super::sparse::Sparse;

/// Every engine, in the order `--explain` lists them and ties are broken.
pub static ENGINES: &[&dyn Engine] = &[
    &Direct,
    &Sparse,
    &Separable,
    &Running,
    &Lattice,
    &Fft::F64,
    &Fft::F32,
    &OverlapSave::AUTO,
    &OverlapSave::AUTO32,
];

/// A handle on one engine of [`ENGINES`] (compared by name).
#[derive(Clone, Copy)]
pub struct EngineKind(&'static dyn Engine);

impl PartialEq for EngineKind {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for EngineKind {}

impl std::hash::Hash for EngineKind {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.name().hash(state)
    }
}

impl std::fmt::Debug for EngineKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "EngineKind({})", self.name())
    }
}

impl EngineKind {
    /// Dense direct sum.
    pub const DIRECT: EngineKind = EngineKind(&Direct);
    /// Direct sum over the non-zero weights only.
    pub const SPARSE: EngineKind = EngineKind(&Sparse);
    /// Two 1D passes for rank-1 kernels.
    pub const SEPARABLE: EngineKind = EngineKind(&Separable);
    /// Running sums along rows (or columns) of constant weight.
    pub const RUNNING: EngineKind = EngineKind(&Running);
    /// Running sums along a lattice step for kernels that repeat along it.
    pub const LATTICE: EngineKind = EngineKind(&Lattice);
    /// FFT in f64.
    pub const FFT: EngineKind = EngineKind(&Fft::F64);
    /// FFT in f32.
    pub const FFT32: EngineKind = EngineKind(&Fft::F32);
    /// FFT overlap-save in cache-sized tiles, f64.
    pub const OVERLAP_SAVE: EngineKind = EngineKind(&OverlapSave::AUTO);
    /// FFT overlap-save in cache-sized tiles, f32.
    pub const OVERLAP_SAVE32: EngineKind = EngineKind(&OverlapSave::AUTO32);

    /// Every engine, in [`ENGINES`] order.
    pub fn all() -> Vec<EngineKind> {
        ENGINES.iter().map(|e| EngineKind(*e)).collect()
    }

    /// The engine called `name` on the command line.
    pub fn from_name(name: &str) -> Option<EngineKind> {
        ENGINES.iter().find(|e| e.name() == name).map(|e| EngineKind(*e))
    }

    /// The engine object.
    pub fn engine(self) -> &'static dyn Engine {
        self.0
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        self.0.name()
    }
}

/// Every constant of the cost model: the overhead and per-output cost every engine pays, then
/// each engine's own, in [`ENGINES`] order (the calibration file's order).
pub fn constants() -> Vec<Constant> {
    let mut all = vec![OVERHEAD, PER_OUTPUT];
    all.extend(ENGINES.iter().flat_map(|e| e.constants().iter().copied()));
    all
}

impl Default for Costs {
    /// The shipped value of every constant of [`constants`].
    fn default() -> Self {
        Costs::shipped(&constants())
    }
}
