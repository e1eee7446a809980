//! The bake as a user runs it: the recipe (`recipe`: YAML with line:column errors, then a
//! resolved [`recipe::plan::Plan`]), the orchestration of every stage below (`bake`),
//! the lock files that make a second bake skip what is up to date (`manifest`), the report
//! and its summary (`report`) and the progress bars (`progress`).

pub mod bake;
pub mod manifest;
pub mod progress;
pub mod recipe;
pub mod report;

impl recipe::plan::Plan {
    /// Reads, parses and resolves a recipe file; `out` overrides its `output.dir` (as
    /// `--out` does). Errors name the file and line:column, or the recipe key.
    pub fn load(recipe: &std::path::Path, out: Option<&std::path::Path>) -> crate::Result<Self> {
        recipe::plan::load(recipe, out)
    }
}
