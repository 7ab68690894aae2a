//! The Foxglove live view end to end: `ecosystem.sh --foxglove PORT` runs
//! `foxglove_bridge` beside the nodes, and an independent Python client of
//! the Foxglove WebSocket protocol (`tests/interop/foxglove_client.py`,
//! PyPI `websockets` and Foxglove's own `foxglove-schemas-protobuf`)
//! connects during a short run, subscribes to every advertised channel and
//! sees the channels with Foxglove's schemas, poses at the advertised rate
//! equal to the run's trajectories, the generations' statistics and the
//! scene. Needs the release binaries and `.venv`; runs inside the
//! loopback-only namespace.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

mod support;

use support::{Proc, root};

const SMALL: &str = "name: fox\nseed: 5\ngenerations: 3\npopulation: {initial: 6, min: 2, max: 40}\n\
    world: {width: 10, height: 10}\nevaluation: {duration_s: 1.0}\n\
    window: {duration_s: 3.0, bias: nearest_zone, trajectory_interval_s: 0.5}\n\
    pairing: {method: zones, radius: 3}\nzones: {count: 2, radius: 1.5}\n";

fn python() -> PathBuf {
    support::venv_python()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// Every string in `v` that looks like a topic path (`/topic[.field]`).
fn collect_topic_paths(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) if s.starts_with('/') => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| collect_topic_paths(x, out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| {
            if k.starts_with('/') {
                out.push(k.clone());
            }
            collect_topic_paths(x, out);
        }),
        _ => {}
    }
}

#[test]
fn a_foxglove_client_sees_every_channel_and_the_poses_of_the_run() {
    support::require_loopback_only();
    let bins = support::bin_dir(&[
        "physics_node",
        "controller_node",
        "evolution_manager",
        "foxglove_bridge",
    ]);
    let dir = support::tmp("foxglove", "live");
    let cfg = dir.join("small.yaml");
    std::fs::write(&cfg, SMALL).expect("config");
    let out = dir.join("run");
    let logs = out.join("logs");
    let port = free_port();
    let domain = 110 + std::process::id() % 100;
    let mut eco = Proc::spawn_captured(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .args(["--foxglove", &port.to_string()])
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env("ROS_DOMAIN_ID", domain.to_string()),
        &[&logs],
    );
    let bridge_log = logs.join("foxglove.log");
    support::poll(Duration::from_secs(60), Duration::from_millis(20), || {
        std::fs::read_to_string(&bridge_log)
            .ok()
            .filter(|t| t.contains("listening on"))
    })
    .unwrap_or_else(|| panic!("the bridge never listened:\n{}", eco.report()));
    let summary = dir.join("client.json");
    // The client ends when the bridge closes the connection (the run's end).
    let client = support::output(
        Command::new(python())
            .arg(root().join("tests/interop/foxglove_client.py"))
            .arg(format!("ws://127.0.0.1:{port}"))
            .arg("150")
            .arg(&summary),
        Duration::from_secs(180),
        &[&logs],
    );
    support::ok(&client, "the Foxglove client");
    let status = eco.wait(Duration::from_secs(60));
    assert!(status.success(), "ecosystem.sh: {status}\n{}", eco.report());
    let bridge_text = std::fs::read_to_string(&bridge_log).expect("bridge log");
    assert!(
        !bridge_text.contains("ERROR") && !bridge_text.contains("WARN"),
        "a healthy bridge logs no ERROR or WARN:\n{bridge_text}"
    );

    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&summary).expect("summary")).expect("JSON");
    assert!(r["server_info"].is_object(), "no serverInfo: {r}");
    // The channels, with Foxglove's schemas where they fit.
    let channels: BTreeMap<String, (String, String)> = r["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| {
            assert_eq!(c["encoding"], "protobuf", "{c}");
            (
                c["topic"].as_str().expect("topic").to_string(),
                (
                    c["schemaName"].as_str().expect("schema").to_string(),
                    c["metadata"]["rate_hz"].as_str().unwrap_or("").to_string(),
                ),
            )
        })
        .collect();
    let names: Vec<(&str, &str)> = channels
        .iter()
        .map(|(t, (s, _))| (t.as_str(), s.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("/arena/poses", "foxglove.PosesInFrame"),
            ("/arena/scene", "foxglove.SceneUpdate"),
            ("/clock", "simclock.SimClock"),
            ("/evolution/generation", "generationplot.GenerationPlot"),
            ("/tf", "foxglove.FrameTransforms"),
        ]
    );
    assert_eq!(channels["/arena/poses"].1, "10", "advertised pose rate");
    for topic in channels.keys() {
        assert!(
            r["counts"][topic].as_u64().unwrap_or(0) > 0,
            "nothing on {topic}: {}",
            r["counts"]
        );
    }
    assert_eq!(
        r["decode_errors"].as_array().map(Vec::len),
        Some(0),
        "{}",
        r["decode_errors"]
    );

    // Poses: windows of 3 s at 10 Hz of simulation time, stamps restart
    // every window.
    let poses = r["poses"].as_array().expect("poses");
    let mut windows: Vec<Vec<&serde_json::Value>> = Vec::new();
    let mut last = u64::MAX;
    for p in poses {
        let t = p["stamp_ns"].as_u64().expect("stamp");
        if t <= last && last != u64::MAX || windows.is_empty() {
            windows.push(Vec::new());
        }
        last = t;
        windows.last_mut().expect("window").push(p);
        assert_eq!(p["frame_id"], "arena");
    }
    let generations = record::recorded_windows(&out);
    assert_eq!(generations, [1, 2, 3]);
    assert_eq!(windows.len(), 3, "the client saw {} windows", windows.len());
    let trajs = record::read_trajectories(&out).expect("trajectories");
    let mut matched = 0;
    for (w, g) in windows.iter().zip(&generations) {
        let stamps: Vec<u64> = w
            .iter()
            .map(|p| p["stamp_ns"].as_u64().expect("stamp"))
            .collect();
        let expected: Vec<u64> = (1..=30).map(|k| k * 100_000_000).collect();
        assert_eq!(
            stamps, expected,
            "generation {g}: poses every 0.1 s of the window"
        );
        let start = record::read_window(&out, *g).expect("window start");
        for p in w {
            let t = p["stamp_ns"].as_u64().expect("stamp");
            if t % 500_000_000 != 0 {
                continue;
            }
            let k = (t / 500_000_000) as usize;
            let xy = p["xy"].as_array().expect("xy");
            assert_eq!(xy.len(), start.robots.len(), "one pose per robot");
            for (slot, robot) in start.robots.iter().enumerate() {
                let traj = trajs
                    .iter()
                    .find(|t| t.generation == *g && t.id == robot.id)
                    .expect("trajectory");
                let (x, y) = (
                    xy[slot][0].as_f64().expect("x"),
                    xy[slot][1].as_f64().expect("y"),
                );
                let want = traj.points[k];
                assert!(
                    (x - want[0]).abs() < 1e-9 && (y - want[1]).abs() < 1e-9,
                    "generation {g} robot {} at {} s: ({x}, {y}) vs recorded {want:?}",
                    robot.id,
                    k as f64 * 0.5
                );
                matched += 1;
            }
        }
    }
    // The generations' statistics as the records hold them.
    let rows = record::read_generations(&out).expect("generations.csv");
    let stats = r["generation"].as_array().expect("generation stats");
    assert_eq!(stats.len(), 3, "{stats:?}");
    for s in stats {
        let g = s["generation"].as_u64().expect("generation");
        let row = rows.iter().find(|row| row.generation == g).expect("row");
        let n = |k: &str| {
            s[k].as_str()
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0)
        };
        assert_eq!(n("population"), row.population as u64, "{s}");
        assert_eq!(n("matings"), row.matings, "{s}");
        assert_eq!(s["fitness_max"].as_f64(), Some(row.fitness_max), "{s}");
    }
    // The last scene: the box, the zones, every robot of the last window.
    let scene = &r["last_scene"]["entities"];
    let ids: Vec<&str> = scene
        .as_array()
        .expect("entities")
        .iter()
        .map(|e| e["id"].as_str().expect("id"))
        .collect();
    let last_start = record::read_window(&out, 3).expect("window 3");
    let mut want = vec!["boundary".to_string(), "zones".to_string()];
    want.extend(last_start.robots.iter().map(|r| format!("robot_{}", r.id)));
    assert_eq!(ids, want);
    assert_eq!(scene[0]["lines"], 1);
    assert_eq!(scene[1]["cylinders"], 2);
    assert!(
        scene[2]["texts"][0]
            .as_str()
            .unwrap_or("")
            .starts_with(&format!("#{} ", last_start.robots[0].id)),
        "{}",
        scene[2]
    );
    // The layout of assets/ names only what the bridge serves.
    let layout: serde_json::Value = serde_json::from_slice(
        &std::fs::read(root().join("assets/foxglove_layout.json")).expect("layout"),
    )
    .expect("the layout is JSON");
    let mut paths = Vec::new();
    collect_topic_paths(&layout, &mut paths);
    assert!(paths.len() >= 8, "{paths:?}");
    for p in &paths {
        let topic = p.split('.').next().unwrap_or("");
        assert!(
            channels.contains_key(topic),
            "the layout names {p}, not served"
        );
        if let Some(field) = p.split_once('.').map(|(_, f)| f) {
            let sample = if topic == "/evolution/generation" {
                &stats[0]
            } else {
                continue;
            };
            assert!(
                sample.get(field).is_some(),
                "the layout plots {p}: no such field in {sample}"
            );
        }
    }
    eprintln!(
        "foxglove: {} channels, {} pose messages in {} windows at 10 Hz, {matched} robot positions equal to the trajectories, counts {}",
        channels.len(),
        poses.len(),
        windows.len(),
        r["counts"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
