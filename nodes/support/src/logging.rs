//! The log setup every binary of the ecosystem shares: human-readable lines
//! on stderr (coloured on a terminal), `RUST_LOG` honoured, and by default
//! `info` with RustDDS at `error` and ros2-client at `warn` (their info and
//! warn lines are per endpoint, per large datagram and per full
//! notification pipe: noise for a user).
//!
//! A healthy run prints no WARN or ERROR line (a test runs the main job and
//! checks it). One warning of ros2-client is not about this run: at start it
//! compares `ROS_DISTRO` with the distribution it was built for (Jazzy) and
//! warns when the variable is unset, which is the normal case here, without
//! a ROS installation sourced. With `ROS_DISTRO` unset that check is kept at
//! `error` (a mismatch, e.g. `ROS_DISTRO=humble`, still shows: ros2-client
//! logs it as an error); with it set the check logs as usual.

/// The filter when `RUST_LOG` is not set.
pub const DEFAULT_FILTER: &str = "info,rustdds=error,ros2_client=warn";

/// Added to [`DEFAULT_FILTER`] when `ROS_DISTRO` is unset: ros2-client's
/// "ROS_DISTRO is not set" warning says nothing wrong about a binary built
/// for Jazzy and run without a ROS installation.
pub const UNSET_DISTRO_FILTER: &str = "ros2_client::distributions=error";

/// `RUST_LOG` of the nodes a bench starts with their output thrown away:
/// warnings only, with RustDDS kept at `error` as in [`DEFAULT_FILTER`].
/// (A bare `warn` let RustDDS format and write a line for every datagram
/// over 1500 bytes, i.e. for every 30-robot `/lockstep/states`: two lines
/// per control step that slowed the very lockstep `bench dds` measures.)
pub const BENCH_NODE_FILTER: &str = "warn,rustdds=error,ros2_client::distributions=error";

/// The default filter for an environment where `ROS_DISTRO` is `distro`.
pub fn default_filter(distro: Option<&str>) -> String {
    match distro {
        Some(d) if !d.is_empty() => DEFAULT_FILTER.to_owned(),
        _ => format!("{DEFAULT_FILTER},{UNSET_DISTRO_FILTER}"),
    }
}

/// `filter` with its first (default) level replaced by `level` when given
/// (`--ros-args --log-level`).
fn leveled(filter: &str, level: Option<&str>) -> String {
    match (level, filter.split_once(',')) {
        (Some(l), Some((_, rest))) => format!("{l},{rest}"),
        (Some(l), None) => l.to_owned(),
        (None, _) => filter.to_owned(),
    }
}

/// Installs the process's log subscriber. Call once, first thing in `main`
/// (after [`crate::ros_args::take`], whose `--log-level` it honours).
pub fn init_logging() {
    let distro = std::env::var("ROS_DISTRO").ok();
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        // A stderr nobody reads any more (the pipe of a `ros2 launch` or a
        // `| tee` killed with -9) must not stop the node: by default the
        // subscriber reports a failed write with `eprintln!`, which panics
        // on that same broken stderr, and a panic in the parent watch
        // would leave the orphaned node running.
        .log_internal_errors(false)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
                tracing_subscriber::EnvFilter::new(leveled(
                    &default_filter(distro.as_deref()),
                    crate::ros_args::current().log_level.as_deref(),
                ))
            }),
        )
        .init();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unset_distro_keeps_only_the_mismatch_error() {
        assert_eq!(
            default_filter(None),
            "info,rustdds=error,ros2_client=warn,ros2_client::distributions=error"
        );
        assert_eq!(default_filter(Some("")), default_filter(None));
        assert_eq!(default_filter(Some("jazzy")), DEFAULT_FILTER);
        assert_eq!(
            leveled(DEFAULT_FILTER, Some("warn")),
            "warn,rustdds=error,ros2_client=warn"
        );
        assert_eq!(leveled(DEFAULT_FILTER, None), DEFAULT_FILTER);
        for f in [
            default_filter(None),
            default_filter(Some("humble")),
            BENCH_NODE_FILTER.to_owned(),
        ] {
            tracing_subscriber::EnvFilter::try_new(&f).expect("a valid filter");
        }
    }
}
