//! The check of a run folder's provenance, shared by the suites that make
//! runs (included with `#[path]`; it uses the `record` crate, which the node
//! crates' copies of `support` do not have).
// Each suite uses part of it.
#![allow(dead_code)]

use std::path::Path;

/// What one session of a run should say.
#[derive(Debug, Clone, Copy)]
pub struct Expect<'a> {
    /// `start` or `resume`.
    pub action: record::Action,
    /// `spatial-ee`, `evolution_manager`.
    pub program: &'a str,
    /// In process or the ecosystem.
    pub driver: record::Driver,
    /// The ecosystem's lockstep form.
    pub lockstep: Option<&'a str>,
    /// Whether it ended the run (wrote the summary).
    pub ended: bool,
    /// The command line holds these arguments, in order.
    pub args: &'a [&'a str],
}

impl<'a> Expect<'a> {
    /// A session of `spatial-ee run`.
    pub const fn in_process(action: record::Action, ended: bool, args: &'a [&'a str]) -> Self {
        Self {
            action,
            program: "spatial-ee",
            driver: record::Driver::InProcess,
            lockstep: None,
            ended,
            args,
        }
    }

    /// A session of the ecosystem's manager in `lockstep`.
    pub const fn ecosystem(
        action: record::Action,
        lockstep: &'a str,
        ended: bool,
        args: &'a [&'a str],
    ) -> Self {
        Self {
            action,
            program: "evolution_manager",
            driver: record::Driver::Ecosystem,
            lockstep: Some(lockstep),
            ended,
            args,
        }
    }
}

/// Panics unless the run in `dir` records `expected` in its `config.yaml`
/// header (and, when the run finished, the same sessions in
/// `summary.json`); returns the sessions.
pub fn check(dir: &Path, expected: &[Expect<'_>]) -> record::Provenance {
    let text = std::fs::read_to_string(dir.join("config.yaml"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    assert!(
        text.starts_with(record::HEADER_MARKER),
        "config.yaml does not open with the provenance header:\n{text}"
    );
    let split = record::split_header(&text);
    let p = match split.provenance {
        Some(Ok(p)) => p,
        other => panic!("the header does not parse: {other:?}\n{text}"),
    };
    // The header is comments: the file is the config to any YAML reader.
    let whole: serde_yaml::Value = serde_yaml::from_str(&text).expect("config.yaml is YAML");
    let config: serde_yaml::Value = serde_yaml::from_str(split.config).expect("the config");
    assert_eq!(whole, config, "the header changes what config.yaml says");
    assert_eq!(p.sessions.len(), expected.len(), "sessions: {p:#?}");
    // The package's build script embeds the checkout's commit in these
    // tests as in the binaries they start (both built from this tree).
    let build = record::build_info!("tests");
    for (s, e) in p.sessions.iter().zip(expected) {
        assert_eq!(s.action, e.action, "{s:#?}");
        assert_eq!(s.process.program, e.program, "{s:#?}");
        assert_eq!(s.process.version, env!("CARGO_PKG_VERSION"), "{s:#?}");
        assert_eq!(
            s.process.commit.as_deref(),
            build.commit,
            "the build's commit: {s:#?}"
        );
        if build.commit.is_some() {
            assert!(
                s.process.dirty.is_some(),
                "whether the tree was dirty: {s:#?}"
            );
        }
        assert_eq!(s.mujoco.as_deref(), Some("3.17.0"), "{s:#?}");
        assert_eq!(s.process.host, record::host_name(), "{s:#?}");
        assert!(s.threads >= 1, "{s:#?}");
        assert_eq!(s.driver, e.driver, "{s:#?}");
        assert_eq!(s.lockstep.as_deref(), e.lockstep, "{s:#?}");
        assert!(
            s.process
                .command
                .first()
                .is_some_and(|c| c.ends_with(e.program)),
            "the command line starts with the program: {s:#?}"
        );
        let mut rest = s.process.command.iter();
        for a in e.args {
            assert!(
                rest.any(|c| c == a),
                "the command line holds {:?} in order: {s:#?}",
                e.args
            );
        }
        for t in std::iter::once(&s.process.started).chain(&s.process.ended) {
            assert!(
                t.len() == 20 && t.ends_with('Z') && t.as_bytes()[10] == b'T',
                "an RFC 3339 UTC time: {t}"
            );
        }
        assert_eq!(s.process.ended.is_some(), e.ended, "{s:#?}");
        if let Some(end) = &s.process.ended {
            assert!(*end >= s.process.started, "ended before it started: {s:#?}");
        }
    }
    let summary = dir.join("summary.json");
    if summary.exists() {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary"))
                .expect("summary JSON");
        let got: record::Provenance =
            serde_json::from_value(v["provenance"].clone()).expect("summary.json's provenance");
        assert_eq!(got, p, "summary.json and config.yaml disagree");
    }
    p
}
