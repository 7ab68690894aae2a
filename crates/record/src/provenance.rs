//! What made a run: the program and its build, the machine, the driver
//! and the command line, once per session (the start, then each resume).
//!
//! The sessions are kept in two places. `config.yaml` opens with them as a
//! comment header, so the file stays the run's exact config (the config
//! loader, `spatial-ee run RUN/config.yaml` and any YAML reader skip it)
//! and an unfinished run holds them too; `summary.json` carries them under
//! `provenance` at the end. A header is a marker line, then the YAML of
//! [`Provenance`] with every line behind `# `:
//!
//! ```text
//! # provenance: what made this run (written by spatial-ee; each resume adds a session)
//! # sessions:
//! # - action: start
//! #   program: spatial-ee
//! #   version: 0.1.0
//! #   ...
//! name: quickstart
//! ```

use serde::{Deserialize, Serialize};

/// The first line of a provenance header in `config.yaml`.
pub const HEADER_MARKER: &str =
    "# provenance: what made this run (written by spatial-ee; each resume adds a session)";

/// What the build of a binary says of itself: the workspace version and
/// the git state of the tree it was built from (embedded at build time by
/// the build script of the package that makes the binary; see
/// [`build_info!`](crate::build_info)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuildInfo {
    /// The program's name (`spatial-ee`, `evolution_manager`, ...).
    pub program: &'static str,
    /// The workspace version.
    pub version: &'static str,
    /// The commit checked out when the binary was built, when it was built
    /// from a git checkout.
    pub commit: Option<&'static str>,
    /// Whether tracked files differed from that commit then.
    pub dirty: Option<bool>,
}

/// The [`BuildInfo`] of the calling binary, named `program`: its package
/// version and the `SPATIAL_EE_GIT_COMMIT` and `SPATIAL_EE_GIT_DIRTY` its
/// build script set (`crates/record/git_build_info.rs`).
#[macro_export]
macro_rules! build_info {
    ($program:expr) => {
        $crate::BuildInfo {
            program: $program,
            version: env!("CARGO_PKG_VERSION"),
            commit: option_env!("SPATIAL_EE_GIT_COMMIT"),
            dirty: $crate::dirty_flag(option_env!("SPATIAL_EE_GIT_DIRTY")),
        }
    };
}

/// `SPATIAL_EE_GIT_DIRTY` as the build script sets it (`true`, `false`)
/// read at compile time; anything else is unknown.
pub const fn dirty_flag(value: Option<&str>) -> Option<bool> {
    match value {
        Some(v) => match v.as_bytes() {
            b"true" => Some(true),
            b"false" => Some(false),
            _ => None,
        },
        None => None,
    }
}

/// Which program drove the run's generations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Driver {
    /// `spatial-ee run`: the whole experiment in one process.
    InProcess,
    /// The evolution manager of the ROS 2 ecosystem, with the physics node
    /// and controller processes over DDS.
    Ecosystem,
}

impl Driver {
    /// The name the records use.
    pub const fn name(self) -> &'static str {
        match self {
            Self::InProcess => "in-process",
            Self::Ecosystem => "ecosystem",
        }
    }
}

/// Whether a session started the run or continued it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Action {
    /// The run's first session.
    Start,
    /// `--resume` of the run.
    Resume,
}

impl Action {
    /// The name the records use.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Start => "start",
            Self::Resume => "resume",
        }
    }
}

/// A process that wrote records (a run's session, a bag's recorder): the
/// program and its build, where it ran and how it was started, when.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Process {
    /// The program (`spatial-ee`, `evolution_manager`, `bag_recorder`).
    pub program: String,
    /// Its version.
    pub version: String,
    /// The git commit it was built from (`null`: not built from a
    /// checkout).
    pub commit: Option<String>,
    /// Whether tracked files differed from the commit at build time.
    pub dirty: Option<bool>,
    /// The host name.
    pub host: String,
    /// The full command line.
    pub command: Vec<String>,
    /// When it began, RFC 3339 UTC.
    pub started: String,
    /// When it finished its work (a run's summary, a bag's end), RFC 3339
    /// UTC; `null` while it runs or when it stopped first (killed, failed,
    /// interrupted).
    pub ended: Option<String>,
}

impl Process {
    /// This process, begun now: `build`, and the host name, command line
    /// and start time read here.
    pub fn begin(build: &BuildInfo) -> Self {
        Self {
            program: build.program.to_owned(),
            version: build.version.to_owned(),
            commit: build.commit.map(str::to_owned),
            dirty: build.dirty,
            host: host_name(),
            command: std::env::args().collect(),
            started: now_rfc3339(),
            ended: None,
        }
    }

    /// Marks it finished now.
    pub fn end(&mut self) {
        self.ended = Some(now_rfc3339());
    }

    /// The commit as people quote it: its first 12 digits, `+dirty` when
    /// the tree was dirty, `unknown` without one.
    pub fn commit_label(&self) -> String {
        let commit = self
            .commit
            .as_deref()
            .map_or("unknown", |c| c.get(..12).unwrap_or(c));
        match self.dirty {
            Some(true) => format!("{commit}+dirty"),
            _ => commit.to_owned(),
        }
    }
}

/// One process that worked on the run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Session {
    /// Started the run or resumed it.
    pub action: Action,
    /// The process: program, build, host, command line, start and end.
    #[serde(flatten)]
    pub process: Process,
    /// The MuJoCo library the process loaded.
    pub mujoco: Option<String>,
    /// Evaluation threads (the config's `threads`, 0 resolved to this
    /// host's cores).
    pub threads: usize,
    /// Who drove the generations.
    pub driver: Driver,
    /// The lockstep form of the ecosystem (`batched`, `per-robot`); `null`
    /// in process.
    pub lockstep: Option<String>,
}

/// Who drives a run: the binary and how it drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Origin<'a> {
    /// The binary's build.
    pub build: BuildInfo,
    /// In process or the ecosystem's manager.
    pub driver: Driver,
    /// The ecosystem's lockstep form (`batched`, `per-robot`).
    pub lockstep: Option<&'a str>,
}

impl Session {
    /// The session of this process, begun now ([`Process::begin`]), driven
    /// as `origin` says, with the MuJoCo version it loaded and its
    /// evaluation threads.
    pub fn begin(
        action: Action,
        origin: &Origin<'_>,
        mujoco: Option<String>,
        threads: usize,
    ) -> Self {
        Self {
            action,
            process: Process::begin(&origin.build),
            mujoco,
            threads,
            driver: origin.driver,
            lockstep: origin.lockstep.map(str::to_owned),
        }
    }
}

/// Every session of a run, oldest first.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The start, then each resume.
    pub sessions: Vec<Session>,
}

impl Provenance {
    /// `config_yaml` (a config without a header) with this provenance as
    /// its header.
    pub fn header_on(&self, config_yaml: &str) -> String {
        let yaml = serde_yaml::to_string(self)
            .expect("invariant: a Provenance of strings, numbers and enums serializes");
        let mut out = String::with_capacity(yaml.len() + config_yaml.len() + 200);
        out.push_str(HEADER_MARKER);
        out.push('\n');
        for line in yaml.lines() {
            out.push_str("# ");
            out.push_str(line);
            out.push('\n');
        }
        out.push_str(config_yaml);
        out
    }
}

/// A `config.yaml` split into its provenance header and the config.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigWithHeader<'a> {
    /// The header's sessions: `None` when the file has no header (a run of
    /// an older version, or a config written by hand), `Some(Err(why))`
    /// when it has one that does not parse.
    pub provenance: Option<Result<Provenance, String>>,
    /// The config text after the header.
    pub config: &'a str,
}

/// Splits `text` (a run's `config.yaml`) into its provenance header and the
/// config after it.
pub fn split_header(text: &str) -> ConfigWithHeader<'_> {
    let Some(rest) = text
        .strip_prefix(HEADER_MARKER)
        .and_then(|r| r.strip_prefix('\n'))
    else {
        return ConfigWithHeader {
            provenance: None,
            config: text,
        };
    };
    let mut yaml = String::new();
    let mut end = 0;
    for line in rest.split_inclusive('\n') {
        let Some(body) = line.strip_prefix('#') else {
            break;
        };
        yaml.push_str(body.strip_prefix(' ').unwrap_or(body));
        end += line.len();
    }
    let provenance = serde_yaml::from_str::<Provenance>(&yaml).map_err(|e| e.to_string());
    ConfigWithHeader {
        provenance: Some(provenance),
        config: &rest[end..],
    }
}

/// This machine's host name (empty when the system does not say): for a
/// run's provenance and the sweep's markers of runs on cluster nodes.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_default()
}

/// Now, RFC 3339 in UTC to the second.
pub fn now_rfc3339() -> String {
    let now = time::OffsetDateTime::now_utc();
    let now = now.replace_nanosecond(0).unwrap_or(now);
    now.format(&time::format_description::well_known::Rfc3339)
        .unwrap_or_else(|_| now.unix_timestamp().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session(action: Action) -> Session {
        Session::begin(
            action,
            &Origin {
                build: BuildInfo {
                    program: "spatial-ee",
                    version: "0.1.0",
                    commit: Some("0123456789abcdef0123456789abcdef01234567"),
                    dirty: Some(false),
                },
                driver: Driver::Ecosystem,
                lockstep: Some("per-robot"),
            },
            Some("3.17.0".into()),
            2,
        )
    }

    #[test]
    fn a_header_round_trips_and_leaves_the_config_as_it_was() {
        let config = "name: x\nseed: 3\n# a comment of the config\nworld: {width: 25}\n";
        let mut p = Provenance {
            sessions: vec![session(Action::Start)],
        };
        p.sessions[0].process.end();
        p.sessions.push(session(Action::Resume));
        let text = p.header_on(config);
        assert!(text.starts_with(HEADER_MARKER), "{text}");
        let split = split_header(&text);
        assert_eq!(split.config, config);
        assert_eq!(split.provenance, Some(Ok(p.clone())));
        // The whole file is the config to a YAML reader.
        let a: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
        let b: serde_yaml::Value = serde_yaml::from_str(config).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn a_file_without_a_header_is_all_config() {
        let split = split_header("# my notes\nname: x\n");
        assert_eq!(split.provenance, None);
        assert_eq!(split.config, "# my notes\nname: x\n");
    }

    #[test]
    fn a_damaged_header_is_an_error_and_the_config_still_splits_off() {
        let text = format!("{HEADER_MARKER}\n# sessions: [oops\nname: x\n");
        let split = split_header(&text);
        assert!(matches!(split.provenance, Some(Err(_))), "{split:?}");
        assert_eq!(split.config, "name: x\n");
    }

    #[test]
    fn labels_mark_dirty_trees_and_unknown_commits() {
        let mut s = session(Action::Start).process;
        s.dirty = Some(true);
        assert_eq!(s.commit_label(), "0123456789ab+dirty");
        s.commit = None;
        s.dirty = None;
        assert_eq!(s.commit_label(), "unknown");
        assert!(
            s.started.ends_with('Z') && s.started.len() == 20,
            "{}",
            s.started
        );
    }
}
