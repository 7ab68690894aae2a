//! The test infrastructure itself (`tests/support`): a child that
//! overstays its deadline is killed with every process it started and the
//! test fails with its output's tail; stale or foreign binaries are refused;
//! the loopback check sees the interfaces that are up. No DDS.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod support;

use support::{Proc, alive, check_fresh, dep_info_sources};

/// The panic message of `f`, which must panic.
fn panic_text(f: impl FnOnce() + std::panic::UnwindSafe) -> String {
    let err = std::panic::catch_unwind(f).expect_err("it must panic");
    err.downcast_ref::<String>()
        .cloned()
        .or_else(|| err.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

fn read_pid(path: &Path) -> u32 {
    support::poll(Duration::from_secs(5), Duration::from_millis(10), || {
        std::fs::read_to_string(path).ok()?.trim().parse().ok()
    })
    .unwrap_or_else(|| panic!("{} holds no pid", path.display()))
}

#[test]
fn a_child_past_its_deadline_is_killed_with_its_children_and_fails_the_test() {
    let dir = support::tmp("support", "deadline");
    let pids = dir.join("pids");
    let log = dir.join("node.log");
    std::fs::write(&log, "the log's last line\n").expect("log");
    let script = format!(
        "sleep 300 & echo $! > {p}.child; echo $$ > {p}; echo started; wait",
        p = pids.display()
    );
    let t0 = Instant::now();
    let text = panic_text(|| {
        let _ = support::output(
            Command::new("bash").args(["-c", &script]),
            Duration::from_secs(1),
            &[&log],
        );
    });
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    assert!(text.contains("did not finish within 1s"), "{text}");
    assert!(text.contains("started"), "stdout tail in: {text}");
    assert!(text.contains("the log's last line"), "log tail in: {text}");
    let (shell, sleeper) = (read_pid(&pids), read_pid(&dir.join("pids.child")));
    let gone = support::poll(Duration::from_secs(5), Duration::from_millis(20), || {
        (!alive(shell) && !alive(sleeper)).then_some(())
    });
    assert!(
        gone.is_some(),
        "still running: shell {shell} {}, its child {sleeper} {}",
        alive(shell),
        alive(sleeper)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dropping_a_proc_kills_it_and_what_it_started() {
    let dir = support::tmp("support", "drop");
    let pids = dir.join("pids");
    let script = format!("sleep 300 & echo $! > {p}; wait", p = pids.display());
    let mut p = Proc::spawn(Command::new("bash").args(["-c", &script]), &[]);
    let sleeper = read_pid(&pids);
    assert!(support::descendants(p.id()).contains(&sleeper));
    p.assert_running();
    drop(p);
    let gone = support::poll(Duration::from_secs(5), Duration::from_millis(20), || {
        (!alive(sleeper)).then_some(())
    });
    assert!(gone.is_some(), "the grandchild {sleeper} survived the drop");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_finished_child_gives_its_output_and_status() {
    let out = support::output(
        Command::new("bash").args(["-c", "echo out; echo err >&2; exit 3"]),
        Duration::from_secs(10),
        &[],
    );
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(out.stdout, b"out\n");
    assert_eq!(out.stderr, b"err\n");
}

#[test]
fn stale_and_foreign_binaries_are_refused() {
    // A fake binary and its dep-info under target/ (inside the checkout,
    // so the sources it lists count as this checkout's).
    let dir = support::root().join("target/support-checks");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let source = dir.join("source.rs");
    let bin = dir.join("node");
    std::fs::write(&source, "fn main() {}").expect("source");
    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(&bin, "binary").expect("bin");
    std::fs::write(
        bin.with_extension("d"),
        format!("{}: {}\n", bin.display(), source.display()),
    )
    .expect("dep-info");
    check_fresh(&bin); // newer than its source: accepted

    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(&source, "fn main() { edited() }").expect("edit");
    let text = panic_text(|| check_fresh(&bin));
    assert!(
        text.contains("stale") && text.contains("cargo build --release --workspace --bins"),
        "{text}"
    );

    std::fs::write(
        bin.with_extension("d"),
        format!("{}: /elsewhere/main.rs\n", bin.display()),
    )
    .expect("dep-info");
    let text = panic_text(|| check_fresh(&bin));
    assert!(text.contains("another checkout"), "{text}");

    let text = panic_text(|| check_fresh(&dir.join("missing")));
    assert!(text.contains("missing"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dep_info_paths_are_split_and_unescaped() {
    assert_eq!(
        dep_info_sources("/t/bin: /a/x.rs /a/b\\ c.rs\n\n/a/x.rs:\n"),
        [Path::new("/a/x.rs"), Path::new("/a/b c.rs")]
    );
}

#[test]
fn the_interfaces_that_are_up_include_loopback() {
    // Wherever tests run, lo is up (inside loopback.sh it is the only one).
    assert!(
        support::interfaces_up().iter().any(|i| i == "lo"),
        "{:?}",
        support::interfaces_up()
    );
}
