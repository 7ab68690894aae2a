//! The Foxglove arm of `spatial-ee-bench dds`: a `foxglove_bridge` on the
//! bench's domain with one Foxglove WebSocket client connected and
//! subscribed to every channel (`tests/interop/foxglove_client.py`).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

/// A bridge and, while `client` is set, one connected client; both are
/// stopped on drop.
pub struct FoxgloveView {
    bridge: Child,
    client: Option<Child>,
    /// The bridge's WebSocket URL.
    pub url: String,
}

fn stop(c: &mut Child) {
    let _ = c.kill();
    let _ = c.wait();
}

impl FoxgloveView {
    /// Start the bridge on a free port of 127.0.0.1 (for the run `config`
    /// on `domain`) and wait until it listens.
    pub fn start(bins: &Path, config: &Path, domain: u32) -> anyhow::Result<Self> {
        let mut bridge = Command::new(bins.join("foxglove_bridge"))
            .args(["--port", "0", "--config"])
            .arg(config)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("RUST_LOG", node_support::BENCH_NODE_FILTER)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .context("starting foxglove_bridge")?;
        let stderr = bridge.stderr.take().context("bridge stderr")?;
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.split_whitespace().find(|w| w.starts_with("ws://")) {
                    let _ = tx.send(url.to_string());
                }
            }
        });
        let url = match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(url) => url,
            Err(_) => {
                stop(&mut bridge);
                anyhow::bail!("foxglove_bridge did not listen within 30 s");
            }
        };
        Ok(Self {
            bridge,
            client: None,
            url,
        })
    }

    /// Connect one client (`python script URL ...`), subscribed to every
    /// channel; waits until it has received a message (a connection is
    /// slow to start in Python).
    pub fn connect(&mut self, python: &Path, script: &Path, dir: &Path) -> anyhow::Result<()> {
        let summary = dir.join("foxglove-client.json");
        let client = Command::new(python)
            .arg(script)
            .arg(&self.url)
            .arg("3600")
            .arg(&summary)
            // Receive and count only: the bridge's cost, not the client's
            // protobuf decoding (a viewer's own CPU).
            .arg("count")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .context("starting the Foxglove client")?;
        self.client = Some(client);
        // The client is connected once the server counts it; it shows in
        // nothing but its own traffic, so give it time to subscribe.
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(2) {
            if let Some(c) = self.client.as_mut()
                && let Ok(Some(s)) = c.try_wait()
            {
                anyhow::bail!("the Foxglove client exited early: {s}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(())
    }

    /// Whether the client is still connected (it exits when the
    /// connection closes).
    pub fn client_alive(&mut self) -> bool {
        self.client
            .as_mut()
            .is_some_and(|c| matches!(c.try_wait(), Ok(None)))
    }

    /// Disconnect the client (the bridge stays).
    pub fn disconnect(&mut self) {
        if let Some(mut c) = self.client.take() {
            stop(&mut c);
        }
    }
}

impl Drop for FoxgloveView {
    fn drop(&mut self) {
        self.disconnect();
        stop(&mut self.bridge);
    }
}
