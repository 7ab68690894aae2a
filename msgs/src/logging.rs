//! The log setup every binary of the ecosystem shares: human-readable lines
//! on stderr (coloured on a terminal), `RUST_LOG` honoured, and by default
//! `info` with RustDDS at `error` and ros2-client at `warn` (their info and
//! warn lines are per endpoint, per large datagram and per full
//! notification pipe: noise for a user).

/// The filter when `RUST_LOG` is not set.
pub const DEFAULT_FILTER: &str = "info,rustdds=error,ros2_client=warn";

/// Installs the process's log subscriber. Call once, first thing in `main`.
pub fn init_logging() {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(DEFAULT_FILTER)),
        )
        .init();
}
