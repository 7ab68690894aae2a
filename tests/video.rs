//! `spatial-ee video`: a short run's window rendered offscreen (MuJoCo
//! through EGL, encoded by ffmpeg) decodes with the asked frame count and
//! size, moves, and shows every robot where the run's records put it; bad
//! input is refused at once, naming what is missing. `spatial-ee replay
//! BAG --video`: the bag of an ecosystem run gives, frame for frame, the
//! video of its run folder (a DDS test: run it inside
//! `launch_scripts/loopback.sh`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod support;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spatial-ee"))
}

/// 6 robots on a 10 m x 10 m torus (so a core box is ~9 px wide in a
/// 640x480 top view), two zones, 3 s windows, points every 0.5 s.
const SMALL: &str = "name: video\nseed: 5\ngenerations: 2\npopulation: {initial: 6, min: 2, max: 40}\n\
    world: {width: 10, height: 10}\nevaluation: {duration_s: 1.0}\n\
    window: {duration_s: 3.0, bias: nearest_zone, trajectory_interval_s: 0.5}\n\
    pairing: {method: zones, radius: 3}\nzones: {count: 2, radius: 1.5}\n";

/// A finished small run (made once per test binary run and test).
fn small_run(test: &str) -> PathBuf {
    let dir = support::tmp("video", test);
    let cfg = dir.join("small.yaml");
    std::fs::write(&cfg, SMALL).expect("config");
    let out = dir.join("run");
    let o = support::output(
        bin()
            .arg("run")
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .args(["--threads", "2"]),
        Duration::from_secs(240),
        &[],
    );
    support::ok(&o, "spatial-ee run");
    out
}

fn video(args: &[&std::ffi::OsStr], env: &[(&str, &str)], limit: Duration) -> Output {
    let mut cmd = bin();
    cmd.arg("video").args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    support::output(&mut cmd, limit, &[])
}

/// `spatial-ee SUBCOMMAND ARGS` (with `env`) is refused within 10 s, its
/// error naming every one of `needles`, and leaves no `out`.
fn refused(
    subcommand: &str,
    args: &[&std::ffi::OsStr],
    env: &[(&str, &str)],
    out: &Path,
    needles: &[&str],
) {
    let t = Instant::now();
    let mut cmd = bin();
    cmd.arg(subcommand).args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = support::output(&mut cmd, Duration::from_secs(60), &[]);
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "{subcommand} {args:?} succeeded");
    for n in needles {
        assert!(
            stderr.contains(n),
            "{subcommand} {args:?}: no `{n}` in:\n{stderr}"
        );
    }
    assert!(
        t.elapsed() < Duration::from_secs(10),
        "{subcommand} {args:?}: refused only after {:?}",
        t.elapsed()
    );
    assert!(
        !out.exists(),
        "{subcommand} {args:?} left {}",
        out.display()
    );
    eprintln!("{subcommand} bad input: {}", stderr.trim());
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

/// The JSON report of a video command that succeeded and logged no ERROR
/// or WARN line.
fn healthy_report(o: &Output, what: &str) -> serde_json::Value {
    support::ok(o, what);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !stderr.contains("ERROR") && !stderr.contains("WARN"),
        "{what}: a healthy video logs no ERROR or WARN:\n{stderr}"
    );
    serde_json::from_slice(&o.stdout).expect("JSON report")
}

/// ffprobe's JSON of `mp4` (frames counted by decoding) and its first
/// video stream.
fn probe(mp4: &Path) -> (serde_json::Value, serde_json::Value) {
    let probe = support::output(
        Command::new("ffprobe")
            .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
            .args([
                "-show_entries",
                "stream=nb_read_frames,width,height,codec_name",
            ])
            .args(["-of", "json"])
            .arg(mp4),
        Duration::from_secs(60),
        &[],
    );
    support::ok(&probe, "ffprobe");
    let p: serde_json::Value = serde_json::from_slice(&probe.stdout).expect("ffprobe JSON");
    let s = p["streams"][0].clone();
    (p, s)
}

/// Every decoded frame of `mp4` as RGB rows.
fn decode(mp4: &Path, w: usize, h: usize) -> Vec<Vec<u8>> {
    let o = support::output(
        Command::new("ffmpeg")
            .args(["-v", "error", "-nostdin", "-i"])
            .arg(mp4)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "pipe:1"]),
        Duration::from_secs(60),
        &[],
    );
    assert!(
        o.status.success(),
        "ffmpeg decode: {}",
        support::tail(&o.stderr)
    );
    assert_eq!(o.stdout.len() % (w * h * 3), 0, "whole frames");
    o.stdout.chunks(w * h * 3).map(<[u8]>::to_vec).collect()
}

/// The centroid of the strongly coloured pixels (robot cores: fully
/// saturated hues; floor, zones, labels and limbs are not) within `r` px of
/// (`cx`, `cy`), and how many there were.
fn blob(frame: &[u8], w: usize, h: usize, cx: f64, cy: f64, r: f64) -> Option<(f64, f64, usize)> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let y0 = (cy - r).floor().max(0.0) as usize;
    let y1 = ((cy + r).ceil() as usize).min(h - 1);
    let x0 = (cx - r).floor().max(0.0) as usize;
    let x1 = ((cx + r).ceil() as usize).min(w - 1);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            if (fx - cx).hypot(fy - cy) > r {
                continue;
            }
            let p = &frame[(y * w + x) * 3..(y * w + x) * 3 + 3];
            let hi = *p.iter().max().unwrap_or(&0) as i32;
            let lo = *p.iter().min().unwrap_or(&0) as i32;
            if hi - lo > 120 {
                sx += fx;
                sy += fy;
                n += 1;
            }
        }
    }
    (n > 0).then(|| (sx / n as f64, sy / n as f64, n))
}

#[test]
fn a_two_second_top_video_decodes_moves_and_shows_the_robots_on_their_trajectories() {
    let run = small_run("top");
    let mp4 = run.with_file_name("gen1.mp4");
    let (w, h, fps) = (640usize, 480usize, 10u32);
    let t = Instant::now();
    let o = video(
        &[
            run.as_os_str(),
            os("--generation"),
            os("1"),
            os("--seconds"),
            os("2"),
            os("--fps"),
            os(&fps.to_string()),
            os("--size"),
            os("640x480"),
            os("--camera"),
            os("top"),
            mp4.as_os_str(),
        ],
        &[],
        Duration::from_secs(180),
    );
    let report = healthy_report(&o, "spatial-ee video");
    eprintln!(
        "video: 20 frames of 6 robots at 640x480 in {:.1} s, {:.1} frames/s rendered",
        t.elapsed().as_secs_f64(),
        report["render_frames_per_s"].as_f64().unwrap_or(0.0)
    );
    assert_eq!(report["frames"], 20);
    assert_eq!(
        report["replay_max_error_m"].as_f64(),
        Some(0.0),
        "the replayed window is the recorded one"
    );

    // ffprobe decodes the file: 20 frames of 640x480.
    let (p, s) = probe(&mp4);
    assert_eq!(s["width"], 640, "{p}");
    assert_eq!(s["height"], 480, "{p}");
    assert_eq!(s["nb_read_frames"], "20", "{p}");
    assert_eq!(s["codec_name"], "h264", "{p}");

    let frames = decode(&mp4, w, h);
    assert_eq!(frames.len(), 20);
    // Below the overlay's rows, the picture changes: the robots walk.
    let skip = 4 * (h / 28) * w * 3;
    let changed = frames[0][skip..]
        .chunks(3)
        .zip(frames[19][skip..].chunks(3))
        .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| x.abs_diff(*y) > 40))
        .count();
    assert!(changed > 50, "only {changed} pixels changed in 2 s");

    // Every robot's core where the records say, in the top view's
    // projection the report states.
    let top = &report["top_view"];
    let ppm = top["px_per_m"].as_f64().expect("px_per_m");
    let centre = [
        top["centre"][0].as_f64().expect("centre"),
        top["centre"][1].as_f64().expect("centre"),
    ];
    let project = |p: [f64; 2]| {
        (
            w as f64 / 2.0 + (p[0] - centre[0]) * ppm,
            h as f64 / 2.0 - (p[1] - centre[1]) * ppm,
        )
    };
    let start = record::read_window(&run, 1).expect("window start");
    let trajs = record::read_trajectories(&run).expect("trajectories");
    let steps: Vec<u64> = report["frame_steps"]
        .as_array()
        .expect("frame_steps")
        .iter()
        .map(|v| v.as_u64().expect("step"))
        .collect();
    // Trajectory points every 0.5 s = 250 steps; frame k at step 50 k.
    let mut worst: f64 = 0.0;
    let mut later_worst: f64 = 0.0;
    let mut checked = 0;
    for r in &start.robots {
        // Frame 0 (one step in): the start pose, with the core box's
        // centre 0.1 m ahead of the core body origin along the yaw.
        let c = [
            r.position[0] - 0.1 * r.yaw.sin(),
            r.position[1] + 0.1 * r.yaw.cos(),
        ];
        let (ex, ey) = project(c);
        let (bx, by, n) = blob(&frames[0], w, h, ex, ey, 0.4 * ppm)
            .unwrap_or_else(|| panic!("robot {} not drawn near ({ex:.1}, {ey:.1})", r.id));
        let d = (bx - ex).hypot(by - ey);
        assert!(n >= 20, "robot {}: a blob of {n} px", r.id);
        assert!(d <= 2.5, "robot {} at start: {d:.2} px off", r.id);
        worst = worst.max(d);
        let traj = trajs
            .iter()
            .find(|t| t.generation == 1 && t.id == r.id)
            .expect("the robot's trajectory");
        for (i, point) in traj.points.iter().enumerate().take(4).skip(1) {
            let step = 250 * i as u64;
            let k = steps
                .iter()
                .position(|&s| s == step)
                .expect("a frame at the point");
            let (ex, ey) = project(*point);
            // Later the yaw is not recorded: the core box may be anywhere
            // 0.1 m around the origin.
            let (bx, by, _) = blob(&frames[k], w, h, ex, ey, 0.4 * ppm)
                .unwrap_or_else(|| panic!("robot {} not drawn at frame {k}", r.id));
            let d = (bx - ex).hypot(by - ey);
            later_worst = later_worst.max(d);
            assert!(
                d <= 0.1 * ppm + 2.5,
                "robot {} frame {k}: {d:.2} px from its trajectory point",
                r.id
            );
            checked += 1;
        }
    }
    eprintln!(
        "video: {} robots, start blobs within {worst:.2} px; {checked} later trajectory points within {later_worst:.2} px ({ppm:.1} px/m)",
        start.robots.len()
    );
    let _ = std::fs::remove_dir_all(run.parent().expect("tmp"));
}

#[test]
fn bad_input_is_refused_at_once_naming_what_is_missing() {
    let run = small_run("bad");
    let dir = run.parent().expect("tmp").to_path_buf();
    let out = dir.join("x.mp4");
    let expect = |args: Vec<&std::ffi::OsStr>, env: &[(&str, &str)], needles: &[&str]| {
        refused("video", &args, env, &out, needles);
    };
    let g = |n: &'static str| vec![run.as_os_str(), os("--generation"), os(n), out.as_os_str()];
    expect(
        g("9"),
        &[],
        &["no window of generation 9", "generations 1 to 2"],
    );
    expect(g("0"), &[], &["initial population"]);
    // A run folder of the layout before windows/ were recorded.
    let old = dir.join("old");
    std::fs::create_dir_all(&old).expect("old");
    for f in ["config.yaml", "genomes.jsonl", "generations.csv"] {
        std::fs::copy(run.join(f), old.join(f)).expect("copy");
    }
    expect(
        vec![
            old.as_os_str(),
            os("--generation"),
            os("1"),
            out.as_os_str(),
        ],
        &[],
        &["windows/", "older spatial-ee", "spatial-ee run"],
    );
    expect(
        vec![
            dir.as_os_str(),
            os("--generation"),
            os("1"),
            out.as_os_str(),
        ],
        &[],
        &["not a run folder", "config.yaml"],
    );
    let unwritable = dir.join("no-such-folder").join("x.mp4");
    expect(
        vec![
            run.as_os_str(),
            os("--generation"),
            os("1"),
            unwritable.as_os_str(),
        ],
        &[],
        &["cannot write", "no-such-folder"],
    );
    let mut follow = g("1");
    follow.extend([os("--camera"), os("follow:424242")]);
    expect(
        follow,
        &[],
        &["robot 424242 is not in generation 1's window"],
    );
    expect(
        g("1"),
        &[("SPATIAL_EE_FFMPEG", "/nonexistent/ffmpeg")],
        &["ffmpeg", "launch_scripts/setup.sh"],
    );
    // No EGL vendor library: libglvnd finds no implementation.
    expect(
        g("1"),
        &[("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/egl.json")],
        &["no offscreen OpenGL context", "EGL", "libegl1"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `spatial-ee replay BAG --video`: a tiny ecosystem run recorded into a
/// bag, whose window's video from the bag alone decodes with the asked
/// frame count and size and is, frame for frame, the video `spatial-ee
/// video` makes of the same window from the run folder; then the bag's
/// bad input: a generation it does not hold, a bag without
/// `/evolution/config` (recorded as an older version did, here by a second
/// recorder with `--topics`), video options without `--video`.
#[test]
fn a_bag_makes_the_video_its_run_folder_makes() {
    support::require_loopback_only();
    let bins = support::bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
        "bag_recorder",
    ]);
    let dir = support::tmp("video", "bag");
    let cfg = dir.join("small.yaml");
    std::fs::write(&cfg, SMALL).expect("config");
    let (run, bag, old) = (dir.join("run"), dir.join("bag"), dir.join("old-bag"));
    let domain = (180 + std::process::id() % 20).to_string();
    // The older recording: every topic a video needs but the config.
    let old_log = dir.join("old-recorder.log");
    let mut old_recorder = support::Proc::spawn(
        Command::new(bins.join("bag_recorder"))
            .arg("--out")
            .arg(&old)
            .args([
                "--topics",
                "/evolution/roster,/evolution/genomes,/evolution/window_end",
                "--robots",
                "none",
            ])
            .env("ROS_DOMAIN_ID", &domain)
            .env("ROS_LOCALHOST_ONLY", "1")
            .stdout(std::process::Stdio::null())
            .stderr(std::fs::File::create(&old_log).expect("log")),
        &[&old_log],
    );
    let t = Instant::now();
    let eco = support::output(
        Command::new("bash")
            .arg(support::root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&run)
            .arg("--record")
            .arg(&bag)
            .args(["--record-robots", "none"])
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env("ROS_DOMAIN_ID", &domain),
        Duration::from_secs(240),
        &[&run.join("logs")],
    );
    support::ok(&eco, "ecosystem.sh --record");
    eprintln!(
        "bag video: the recorded ecosystem run took {:.1} s",
        t.elapsed().as_secs_f64()
    );
    old_recorder.signal("TERM");
    let status = old_recorder.wait(Duration::from_secs(20));
    assert!(status.success(), "{}", old_recorder.report());

    let (w, h, fps) = (320usize, 240usize, 10u32);
    let look = ["--seconds", "2", "--fps", "10", "--size", "320x240"];
    let from_bag = dir.join("from-bag.mp4");
    let t = Instant::now();
    let o = support::output(
        bin()
            .arg("replay")
            .arg(&bag)
            .arg("--video")
            .arg(&from_bag)
            .args(look),
        Duration::from_secs(180),
        &[],
    );
    let bag_s = t.elapsed().as_secs_f64();
    let report = healthy_report(&o, "spatial-ee replay --video");
    assert_eq!(report["generation"], 2, "the last generation by default");
    assert_eq!(report["frames"], 20);
    assert_eq!(
        report["replay_max_error_m"].as_f64(),
        Some(0.0),
        "the window replayed from the bag is the recorded one: {report}"
    );
    let (p, s) = probe(&from_bag);
    assert_eq!(
        (&s["width"], &s["height"], &s["nb_read_frames"]),
        (&320.into(), &240.into(), &"20".into()),
        "{p}"
    );

    let from_run = dir.join("from-run.mp4");
    let t = Instant::now();
    let o = video(
        &[
            run.as_os_str(),
            os("--generation"),
            os("2"),
            os(look[0]),
            os(look[1]),
            os(look[2]),
            os(look[3]),
            os(look[4]),
            os(look[5]),
            from_run.as_os_str(),
        ],
        &[],
        Duration::from_secs(180),
    );
    support::ok(&o, "spatial-ee video");
    let run_report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["frame_steps"], run_report["frame_steps"]);
    assert_eq!(report["robots"], run_report["robots"]);
    let (a, b) = (decode(&from_bag, w, h), decode(&from_run, w, h));
    assert_eq!(a.len(), 20);
    assert_eq!(a.len(), b.len());
    for (k, (fa, fb)) in a.iter().zip(&b).enumerate() {
        let differ = fa.iter().zip(fb).filter(|(x, y)| x != y).count();
        assert_eq!(differ, 0, "frame {k}: {differ} bytes differ");
    }
    eprintln!(
        "bag video: {} robots, {fps} fps {w}x{h}, 20 frames from the bag in {bag_s:.1} s and from the run folder in {:.1} s, every frame equal",
        report["robots"],
        t.elapsed().as_secs_f64()
    );

    // Bad input: refused at once, naming what is wrong, leaving no file.
    let out = dir.join("x.mp4");
    let refused = |args: &[&std::ffi::OsStr], needles: &[&str]| {
        refused("replay", args, &[], &out, needles);
    };
    refused(
        &[
            bag.as_os_str(),
            os("--video"),
            out.as_os_str(),
            os("--generation"),
            os("9"),
        ],
        &["no window of generation 9", "generations 1 to 2"],
    );
    refused(
        &[old.as_os_str(), os("--video"), out.as_os_str()],
        &[
            "/evolution/config",
            "older spatial-ee",
            "ecosystem.sh CONFIG --record BAG",
        ],
    );
    refused(
        &[bag.as_os_str(), os("--fps"), os("10")],
        &["options of --video"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
