//! The provenance a run's records get from the process that drives it
//! (`record::Provenance`: the start, then each resume).

use std::path::Path;

use config::ExperimentConfig;
use record::{Action, Origin, Provenance, Session};

/// The evaluation threads `config` asks for on this host (its `threads`,
/// 0 meaning every core).
pub fn threads_of(config: &ExperimentConfig) -> usize {
    if config.threads == 0 {
        std::thread::available_parallelism().map_or(1, usize::from)
    } else {
        config.threads
    }
}

fn session(action: Action, config: &ExperimentConfig, who: &Origin<'_>) -> Session {
    Session::begin(
        action,
        who,
        Some(arena::mujoco_version()),
        threads_of(config),
    )
}

/// The provenance of a new run of `config`: this process's session.
pub fn provenance_of_start(config: &ExperimentConfig, who: &Origin<'_>) -> Provenance {
    Provenance {
        sessions: vec![session(Action::Start, config, who)],
    }
}

/// The provenance of resuming the run in `dir` (its `config` loaded from
/// there): the sessions of its `config.yaml`, then this one. A run of an
/// older version has none; a header that does not parse is named in a
/// warning and this session is the first one kept.
pub fn provenance_of_resume(dir: &Path, config: &ExperimentConfig, who: &Origin<'_>) -> Provenance {
    let path = dir.join(record::CONFIG_FILE);
    let mut earlier = match std::fs::read_to_string(&path) {
        Ok(text) => match record::split_header(&text).provenance {
            Some(Ok(p)) => p,
            Some(Err(why)) => {
                tracing::warn!(file = %path.display(), %why, "the provenance header does not parse; the resume starts it again with its own session");
                Provenance::default()
            }
            None => Provenance::default(),
        },
        Err(_) => Provenance::default(),
    };
    earlier.sessions.push(session(Action::Resume, config, who));
    earlier
}
