//! Progress of a long bake, as events: the library reports, the binary draws (a bar on
//! a terminal, nothing otherwise). Reporting never changes what is computed or written.

/// A stage of one character's bake.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Loading the target, mapping markers, cleaning clips (units: clips).
    Prepare,
    /// Building and factoring the system and its response basis (one unit).
    Factor,
    /// Solving frames: keyshapes, fitted weights, per-frame targets (units: frames).
    Solve,
    /// Normals of the deformed surface and the glTF document (units: targets).
    Build,
    /// Writing the output files (units: bytes).
    Write,
}

impl Stage {
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Prepare => "prepare",
            Stage::Factor => "factor",
            Stage::Solve => "solve frames",
            Stage::Build => "build glTF",
            Stage::Write => "write",
        }
    }
}

/// Receives progress events. Every method has a silent default.
pub trait Progress: Sync {
    /// `stage` of `character` begins, with `total` units of work.
    fn start(&self, _character: &str, _stage: Stage, _total: u64) {}
    /// `n` more units of the current stage are done.
    fn advance(&self, _n: u64) {}
}

/// Reports nothing.
pub struct Silent;

impl Progress for Silent {}
