//! What every stage of `comminute run` is given: the scene, the run directory and the flags.

use super::scene::Scene;
use crate::output::Output;
use std::path::PathBuf;

/// Where the run goes and how.
#[derive(Debug, Clone)]
pub struct Ctx<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The run directory.
    pub out_dir: PathBuf,
    /// Recompute every stage.
    pub force: bool,
    /// Build missing tables with `comminute tables build`.
    pub build_tables: bool,
    /// Human output and progress.
    pub out: Output,
}

impl Ctx<'_> {
    /// The directory of stage `name`.
    pub fn stage_dir(&self, name: &str) -> PathBuf {
        self.out_dir.join("stages").join(name)
    }
}
