//! `spatial-ee-bench link-delay`: the delay half of a slow link, for the
//! simulated subnet of `launch_scripts/subnet.sh --delay-ms` (this
//! machine's kernel has no `tc netem`). Every packet that iptables hands to
//! NFQUEUE `--queue` is held for `--delay-ms`, then let through, in order.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;

/// `link-delay` arguments.
#[derive(Debug, clap::Args)]
pub struct LinkDelayArgs {
    /// The NFQUEUE number the iptables rule sends packets to.
    #[arg(long, default_value_t = 0)]
    queue: u16,
    /// How long each packet is held, ms.
    #[arg(long, value_name = "MS")]
    delay_ms: f64,
}

/// Hold every queued packet `delay_ms`, until SIGINT or SIGTERM.
pub fn run(args: &LinkDelayArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.delay_ms.is_finite() && (0.0..=10_000.0).contains(&args.delay_ms),
        "--delay-ms must be in [0, 10000], got {}",
        args.delay_ms
    );
    let delay = Duration::from_secs_f64(args.delay_ms / 1000.0);
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .context("installing the SIGINT/SIGTERM handler")?;
    }
    let mut queue = nfq::Queue::open().context("opening a netfilter queue socket (needs root)")?;
    queue
        .bind(args.queue)
        .with_context(|| format!("binding NFQUEUE {}", args.queue))?;
    // Only the verdict matters: copy no payload.
    queue.set_copy_range(args.queue, 0)?;
    // A full queue lets packets through rather than dropping them: loss is
    // the iptables rule's business, not this program's.
    queue.set_fail_open(args.queue, true)?;
    queue.set_queue_max_len(args.queue, 65_536)?;
    queue.set_nonblocking(true);
    eprintln!(
        "link-delay: holding every packet of NFQUEUE {} for {} ms",
        args.queue, args.delay_ms
    );
    let mut held: VecDeque<(Instant, nfq::Message)> = VecDeque::new();
    let mut passed: u64 = 0;
    while !stop.load(Ordering::SeqCst) {
        let mut got = false;
        loop {
            match queue.recv() {
                Ok(msg) => {
                    held.push_back((Instant::now() + delay, msg));
                    got = true;
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => break,
                Err(e) => return Err(e).context("receiving from the netfilter queue"),
            }
        }
        let now = Instant::now();
        while held.front().is_some_and(|(due, _)| *due <= now) {
            if let Some((_, mut msg)) = held.pop_front() {
                msg.set_verdict(nfq::Verdict::Accept);
                queue.verdict(msg).context("releasing a packet")?;
                passed += 1;
            }
        }
        if !got {
            let next = held.front().map_or(Duration::from_micros(200), |(due, _)| {
                due.saturating_duration_since(now)
            });
            std::thread::sleep(next.min(Duration::from_micros(200)));
        }
    }
    for (_, mut msg) in held.drain(..) {
        msg.set_verdict(nfq::Verdict::Accept);
        let _ = queue.verdict(msg);
    }
    eprintln!("link-delay: stopped after {passed} packets");
    Ok(())
}
