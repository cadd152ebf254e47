//! Runs a command and prints its wall time, CPU time and peak resident set size,
//! for `benches/run.py`: `peak_rss CMD [ARGS…]` prints
//! `wall_s cpu_s maxrss_kib exit_code` on one line; the command's stdout is
//! discarded, its stderr passed through.
//!
//! Why not measure from Python: a child's peak RSS (`ru_maxrss`) includes the
//! memory of the process it was forked from, before `exec`, so every command
//! started from a Python process of ~17 MiB reports at least that. Started from
//! this small process, the floor is this process's own few MiB.

#[cfg(unix)]
fn main() {
    use std::process::{Command, Stdio};
    use std::time::Instant;

    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    let Some((cmd, rest)) = args.split_first() else {
        eprintln!("usage: peak_rss CMD [ARGS…]");
        std::process::exit(2);
    };
    let start = Instant::now();
    let child = match Command::new(cmd).args(rest).stdout(Stdio::null()).spawn() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("peak_rss: cannot start {cmd:?}: {e}");
            std::process::exit(2);
        }
    };
    let mut status = 0;
    // SAFETY: `rusage` is plain data, valid when zeroed; `wait4` reaps our own child,
    // whose `Child` handle is not waited on afterwards.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    let wall = start.elapsed().as_secs_f64();
    if pid < 0 {
        eprintln!(
            "peak_rss: wait4 failed: {}",
            std::io::Error::last_os_error()
        );
        std::process::exit(2);
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 / 1e6;
    let cpu = secs(usage.ru_utime) + secs(usage.ru_stime);
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        128 + libc::WTERMSIG(status)
    };
    // Linux reports ru_maxrss in KiB.
    println!("{wall:.6} {cpu:.6} {} {code}", usage.ru_maxrss);
}

#[cfg(not(unix))]
fn main() {
    eprintln!("peak_rss: Unix only");
    std::process::exit(2);
}
