//! `spatial-ee model`: the compiled world as JSON, and as MJCF on request.

use std::path::Path;

use anyhow::Context;
use arena::{Arena, ArenaConfig, Spawn};

pub fn run(robots: usize, save_xml: Option<&Path>) -> anyhow::Result<()> {
    let mut arena = Arena::new(ArenaConfig::default()).context("creating the arena")?;
    let roster = Spawn::grid(robots, arena.torus());
    arena
        .rebuild(&roster)
        .with_context(|| format!("building a world of {robots} robots"))?;
    if let Some(path) = save_xml {
        arena.save_xml(path)?;
        tracing::info!(path = %path.display(), "saved the world as MJCF");
    }
    crate::emit(&serde_json::to_string_pretty(&arena.summary())?)?;
    Ok(())
}
