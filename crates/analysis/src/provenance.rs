//! Which builds a sweep's runs came from: each run's provenance header of
//! `config.yaml` (`record::Provenance`), grouped by commit, so a sweep
//! whose runs were made by different versions of the program says so.

use std::path::Path;

use record::Provenance;

use crate::records::CONFIG_FILE;
use crate::sweep::Sweep;

/// The label of runs whose `config.yaml` has no provenance header (a run
/// of a version before provenance, or a config written by hand).
pub const NOT_RECORDED: &str = "not recorded";
/// The label of runs whose header does not parse.
pub const UNREADABLE: &str = "unreadable header";

/// The provenance of the run in `dir`: `None` without a `config.yaml` or
/// without a header, `Some(Err(why))` for a header that does not parse.
pub fn read_provenance(dir: &Path) -> Option<Result<Provenance, String>> {
    let text = std::fs::read_to_string(dir.join(CONFIG_FILE)).ok()?;
    record::split_header(&text).provenance
}

/// One build of a sweep's runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Build {
    /// The commit as [`record::Process::commit_label`] writes it, or
    /// [`NOT_RECORDED`], or [`UNREADABLE`].
    pub label: String,
    /// The versions its sessions named.
    pub versions: Vec<String>,
    /// The folders (as `sweep.yaml` lists them) of the runs with a session
    /// of this build; a run resumed by another build is under both.
    pub runs: Vec<String>,
}

/// The builds of the runs of `sweep` that have a `config.yaml`, in order of
/// first appearance.
pub fn builds_of(sweep: &Sweep) -> Vec<Build> {
    let mut builds: Vec<Build> = Vec::new();
    let mut add = |label: String, version: Option<&str>, run: &str| {
        let i = match builds.iter().position(|b| b.label == label) {
            Some(i) => i,
            None => {
                builds.push(Build {
                    label,
                    versions: Vec::new(),
                    runs: Vec::new(),
                });
                builds.len() - 1
            }
        };
        let b = &mut builds[i];
        if let Some(v) = version
            && !b.versions.iter().any(|x| x == v)
        {
            b.versions.push(v.to_owned());
        }
        if b.runs.last().is_none_or(|r| r != run) {
            b.runs.push(run.to_owned());
        }
    };
    for r in &sweep.runs {
        if !r.dir.join(CONFIG_FILE).exists() {
            continue;
        }
        match read_provenance(&r.dir) {
            Some(Ok(p)) if !p.sessions.is_empty() => {
                for s in &p.sessions {
                    add(
                        s.process.commit_label(),
                        Some(&s.process.version),
                        &r.spec.dir,
                    );
                }
            }
            Some(Ok(_)) | None => add(NOT_RECORDED.to_owned(), None, &r.spec.dir),
            Some(Err(_)) => add(UNREADABLE.to_owned(), None, &r.spec.dir),
        }
    }
    builds
}

/// `label (N runs)` of each build, joined by `; `.
pub fn builds_sentence(builds: &[Build]) -> String {
    builds
        .iter()
        .map(|b| {
            let n = b.runs.len();
            let versions = if b.versions.is_empty() {
                String::new()
            } else {
                format!(", version {}", b.versions.join(", "))
            };
            format!(
                "{} ({n} run{}{versions})",
                b.label,
                if n == 1 { "" } else { "s" }
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}
