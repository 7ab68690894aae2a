//! Printing a result on stdout, shared by the `spatial-ee` and
//! `spatial-ee-bench` binaries (each includes this file as a module).

use std::io::Write;

/// Write `text` and a newline to stdout. A closed pipe (`| head`) ends the
/// program quietly instead of panicking as `println!` would.
pub fn emit(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        other => Ok(other?),
    }
}
