//! The subnet arms of `spatial-ee-bench dds`: a whole short run spread over
//! three simulated hosts (`launch_scripts/subnet.sh`: physics, the
//! controller processes and the manager, each started by `ecosystem.sh
//! --only`), over clean links and over links that lose 5% and hold every
//! packet 2 ms, against the same run with every node on this host's
//! loopback; rounds in rotating order, ratios of the medians.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use serde_json::json;

/// Where an arm's nodes run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Link {
    Loopback,
    Subnet,
    Lossy,
}

impl Link {
    fn name(self) -> &'static str {
        match self {
            Self::Loopback => "loopback",
            Self::Subnet => "subnet",
            Self::Lossy => "lossy_subnet",
        }
    }
}

/// What the arms share.
pub(crate) struct SubnetBench<'a> {
    /// The node binaries and spatial-ee-bench.
    pub bins: &'a Path,
    /// The run's config.
    pub config: &'a Path,
    /// Controller processes.
    pub controllers: u32,
    /// Scratch folder.
    pub dir: &'a Path,
}

/// A subnet of `subnet.sh`, removed on drop.
struct Subnet {
    name: String,
    script: PathBuf,
}

impl Subnet {
    fn up(bins: &Path, name: &str, lossy: bool) -> anyhow::Result<Self> {
        let mut cmd = Command::new("bash");
        cmd.arg(crate::launch_script("subnet.sh")?)
            .args(["up", name, "3"]);
        if lossy {
            cmd.args(["--loss", "5", "--delay-ms", "2"]);
        }
        let out = cmd
            .env("SPATIAL_EE_BIN_DIR", bins)
            .stdout(Stdio::null())
            .output()
            .context("running launch_scripts/subnet.sh")?;
        let subnet = Self {
            name: name.into(),
            script: crate::launch_script("subnet.sh")?,
        };
        anyhow::ensure!(
            out.status.success(),
            "subnet.sh up {name}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        Ok(subnet)
    }
}

impl Drop for Subnet {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(&self.script)
            .args(["down", &self.name])
            .status();
    }
}

impl SubnetBench<'_> {
    /// `ecosystem.sh CONFIG --controllers M ARGS` (inside `host`'s
    /// namespace when one is given), its console in `log`.
    fn ecosystem(
        &self,
        host: Option<&str>,
        args: &[&str],
        domain: u32,
        log: &Path,
    ) -> anyhow::Result<Child> {
        let mut cmd = match host {
            Some(ns) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", ns, "bash"]);
                c.env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
                    .env_remove("ROS_LOCALHOST_ONLY");
                c
            }
            None => Command::new("bash"),
        };
        let f = std::fs::File::create(log)?;
        cmd.arg(crate::launch_script("ecosystem.sh")?)
            .arg(self.config)
            .args(["--controllers", &self.controllers.to_string()])
            .args(args)
            .env("SPATIAL_EE_BIN_DIR", self.bins)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdin(Stdio::null())
            .stdout(f.try_clone()?)
            .stderr(f);
        cmd.spawn().context("starting ecosystem.sh")
    }

    /// One whole run over `link`: its wall time, s, and its rows.
    fn run_once(
        &self,
        link: Link,
        round: usize,
        domain: u32,
    ) -> anyhow::Result<(f64, Vec<String>)> {
        let tag = format!("{}-{round}", link.name());
        let out = self.dir.join(&tag);
        let run = out.join("run");
        std::fs::create_dir_all(&out)?;
        let wait = |child: &mut Child, what: &str, limit: Duration| -> anyhow::Result<()> {
            let t = Instant::now();
            loop {
                if let Some(status) = child.try_wait()? {
                    anyhow::ensure!(status.success(), "{what} ({tag}) failed: {status}");
                    return Ok(());
                }
                anyhow::ensure!(t.elapsed() < limit, "{what} ({tag}) not done in {limit:?}");
                std::thread::sleep(Duration::from_millis(20));
            }
        };
        let run_arg = run.display().to_string();
        let mut t0 = Instant::now();
        if link == Link::Loopback {
            let mut eco = crate::dds::Children(vec![self.ecosystem(
                None,
                &["--out", &run_arg],
                domain,
                &out.join("console.log"),
            )?]);
            wait(&mut eco.0[0], "ecosystem.sh", Duration::from_secs(600))?;
        } else {
            let name = format!("seeb{}{}", std::process::id(), round);
            let _subnet = Subnet::up(self.bins, &name, link == Link::Lossy)?;
            // Timed from the first node's start, as the loopback run.
            t0 = Instant::now();
            let host = |k: usize| format!("{name}-h{k}");
            let physics_out = out.join("physics-host").display().to_string();
            let mut nodes = crate::dds::Children(vec![self.ecosystem(
                Some(&host(1)),
                &["--only", "physics", "--out", &physics_out],
                domain,
                &out.join("h1.log"),
            )?]);
            let log = out.join("physics-host/logs/physics.log");
            let t = Instant::now();
            while !std::fs::read_to_string(&log)
                .unwrap_or_default()
                .contains("serving evaluations and windows")
            {
                anyhow::ensure!(
                    t.elapsed() < Duration::from_secs(60) && nodes.0[0].try_wait()?.is_none(),
                    "physics_node ({tag}) did not come up"
                );
                std::thread::sleep(Duration::from_millis(20));
            }
            let controllers_out = out.join("controller-host").display().to_string();
            for (k, only, to) in [
                (2, "controllers", &controllers_out),
                (3, "manager", &run_arg),
            ] {
                nodes.0.push(self.ecosystem(
                    Some(&host(k)),
                    &["--only", only, "--out", to],
                    domain,
                    &out.join(format!("h{k}.log")),
                )?);
            }
            wait(
                &mut nodes.0[2],
                "the manager's host",
                Duration::from_secs(600),
            )?;
            for (k, what) in [(0, "the physics host"), (1, "the controllers' host")] {
                wait(&mut nodes.0[k], what, Duration::from_secs(60))?;
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        let rows = crate::rows_without_wall(&run);
        anyhow::ensure!(
            !rows.is_empty(),
            "{tag}: no generations.csv in {}",
            run.display()
        );
        Ok((wall, rows))
    }

    /// `rounds` rounds of the three arms, in rotating order; the arms'
    /// median wall times, their ratios to the loopback one, whether every
    /// run's records were the same. Skipped (with the reason) where network
    /// namespaces cannot be made.
    pub(crate) fn arms(&self, rounds: usize, domain: u32) -> anyhow::Result<serde_json::Value> {
        if let Err(why) = can_make_namespaces() {
            return Ok(json!({ "skipped": why }));
        }
        let links = [Link::Loopback, Link::Subnet, Link::Lossy];
        let mut walls: Vec<Vec<f64>> = vec![Vec::new(); links.len()];
        let mut first_rows: Option<Vec<String>> = None;
        let mut identical = true;
        for round in 0..rounds {
            for i in 0..links.len() {
                let k = (i + round) % links.len();
                let (wall, rows) = self.run_once(links[k], round, domain)?;
                walls[k].push(wall);
                match &first_rows {
                    None => first_rows = Some(rows),
                    Some(r) => identical &= *r == rows,
                }
            }
        }
        let median = crate::median;
        let loopback = median(&walls[0]);
        Ok(json!({
            "loopback_wall_s": loopback,
            "subnet_wall_s": median(&walls[1]),
            "lossy_subnet_wall_s": median(&walls[2]),
            "ratio_subnet_to_loopback": median(&walls[1]) / loopback,
            "ratio_lossy_subnet_to_loopback": median(&walls[2]) / loopback,
            "rounds": walls,
            "identical_records": identical,
        }))
    }
}

/// Whether the subnet can be made here: `ip netns add` (root, iproute2)
/// and iptables for the lossy links.
fn can_make_namespaces() -> Result<(), String> {
    let name = format!("seeb-probe-{}", std::process::id());
    let ok = Command::new("ip")
        .args(["netns", "add", &name])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        return Err("`ip netns add` is not allowed here (needs root and iproute2)".into());
    }
    let _ = Command::new("ip").args(["netns", "del", &name]).status();
    let iptables = Command::new("iptables")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if iptables {
        Ok(())
    } else {
        Err("iptables is missing (the lossy links need it: apt-get install iptables)".into())
    }
}

/// The scratch folder of the subnet arms under `dir`.
pub(crate) fn scratch(dir: &Path) -> PathBuf {
    dir.join("subnet")
}
