//! Timing: child processes measured with `wait4` (wall, CPU and peak RSS),
//! in-process runs timed with this process's CPU clock, and the best of N.

use super::*;

/// Wall time, CPU time and peak resident memory of one finished child process.
#[derive(Serialize, Clone, Copy, Debug)]
pub(super) struct Measured {
    pub(super) seconds: f64,
    /// User + system CPU seconds of the process and its waited-for children:
    /// less affected than wall time when other jobs share the cores.
    pub(super) cpu_seconds: Option<f64>,
    /// Largest resident set of the process and its waited-for children, MB.
    pub(super) peak_rss_mb: Option<f64>,
}

/// Runs `cmd` with stdout and stderr sent to files (no pipe can fill up),
/// and fails with the end of its stderr if it does not exit with 0.
pub(super) fn measure(cmd: &mut Command, name: &str, stdout: &Path, stderr: &Path) -> anyhow::Result<Measured> {
    measure_input(cmd, name, None, stdout, stderr)
}

/// [`measure`] with standard input read from `stdin` (none if `None`).
pub(super) fn measure_input(cmd: &mut Command, name: &str, stdin: Option<&Path>, stdout: &Path, stderr: &Path) -> anyhow::Result<Measured> {
    let open = |p: &Path| File::create(p).with_context(|| format!("{}: cannot create", p.display()));
    let input = match stdin {
        Some(p) => std::process::Stdio::from(File::open(p).with_context(|| format!("{}: cannot open", p.display()))?),
        None => std::process::Stdio::null(),
    };
    cmd.stdin(input).stdout(open(stdout)?).stderr(open(stderr)?);
    let t0 = Instant::now();
    let child = cmd.spawn().with_context(|| format!("cannot start {name} ({:?})", cmd.get_program()))?;
    let (status, usage) = wait_with_usage(child).with_context(|| format!("waiting for {name}"))?;
    let seconds = t0.elapsed().as_secs_f64();
    if !status.success() {
        let err = std::fs::read_to_string(stderr).unwrap_or_default();
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        bail!("{name} failed ({status}):\n{}", tail.join("\n"));
    }
    Ok(Measured {
        seconds,
        cpu_seconds: usage.map(|u| u.cpu_seconds),
        peak_rss_mb: usage.map(|u| u.peak_rss_bytes as f64 / 1e6),
    })
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Usage {
    pub(super) cpu_seconds: f64,
    pub(super) peak_rss_bytes: u64,
}

/// Waits with `wait4`, which returns the child's own resource usage
/// (std's `wait` does not).
#[cfg(unix)]
pub(super) fn wait_with_usage(child: std::process::Child) -> std::io::Result<(std::process::ExitStatus, Option<Usage>)> {
    use std::os::unix::process::ExitStatusExt;
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain data, and wait4 only writes to the two
    // pointers for our own, not yet reaped, child.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        if unsafe { libc::wait4(pid, &mut status, 0, &mut ru) } == pid {
            break;
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    // Linux reports ru_maxrss in KiB.
    let usage =
        Usage { cpu_seconds: secs(ru.ru_utime) + secs(ru.ru_stime), peak_rss_bytes: ru.ru_maxrss as u64 * 1024 };
    Ok((std::process::ExitStatus::from_raw(status), Some(usage)))
}

#[cfg(not(unix))]
pub(super) fn wait_with_usage(mut child: std::process::Child) -> std::io::Result<(std::process::ExitStatus, Option<Usage>)> {
    Ok((child.wait()?, None))
}

/// The fastest of `repeat` runs of `f` (by the seconds `time` reads from
/// its result): the run least disturbed by other jobs on the machine.
pub(super) fn best_of<T>(repeat: u32, time: impl Fn(&T) -> f64, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<T> {
    let mut best = f()?;
    for _ in 1..repeat {
        let r = f()?;
        if time(&r) < time(&best) {
            best = r;
        }
    }
    Ok(best)
}

/// CPU seconds this process has used so far, all threads.
#[cfg(unix)]
pub(super) fn own_cpu_seconds() -> Option<f64> {
    // SAFETY: getrusage only writes the rusage it is given.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return None;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some(secs(ru.ru_utime) + secs(ru.ru_stime))
}

#[cfg(not(unix))]
pub(super) fn own_cpu_seconds() -> Option<f64> {
    None
}

/// Runs `f`, returning its value, wall seconds and CPU seconds.
pub(super) fn timed<T>(f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<(T, f64, Option<f64>)> {
    let (c0, t0) = (own_cpu_seconds(), Instant::now());
    let v = f()?;
    let cpu = own_cpu_seconds().zip(c0).map(|(c1, c0)| c1 - c0);
    Ok((v, t0.elapsed().as_secs_f64(), cpu))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measured_child_reports_status_and_memory() {
        let dir = tempfile::tempdir().unwrap();
        let (out, err) = (dir.path().join("out"), dir.path().join("err"));
        let m = measure(Command::new("sh").args(["-c", "echo hello"]), "sh", &out, &err).unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "hello\n");
        assert!(m.seconds >= 0.0);
        // Any running process has some resident memory, and sh far less than 1 GB.
        let rss = m.peak_rss_mb.unwrap();
        assert!(rss > 0.0 && rss < 1000.0, "{rss} MB");
        // A single-threaded busy loop: CPU time is positive and cannot exceed
        // wall time (plus the kernel's 1-tick accounting granularity).
        let busy = "i=0; while [ $i -lt 100000 ]; do i=$((i+1)); done";
        let m = measure(Command::new("sh").args(["-c", busy]), "sh", &out, &err).unwrap();
        let cpu = m.cpu_seconds.unwrap();
        assert!(cpu > 0.0 && cpu <= m.seconds + 0.01, "{cpu} s CPU in {} s", m.seconds);
        let e = measure(Command::new("sh").args(["-c", "echo broken >&2; exit 3"]), "sh", &out, &err).unwrap_err();
        let e = format!("{e:#}");
        assert!(e.contains("sh failed") && e.contains('3') && e.contains("broken"), "{e}");
    }

    #[test]
    fn best_of_keeps_the_fastest_run_and_stops_on_errors() {
        let mut times = [3.0, 1.0, 2.0].into_iter();
        assert_eq!(best_of(3, |t: &f64| *t, || Ok(times.next().unwrap())).unwrap(), 1.0);
        let mut calls = 0;
        let r = best_of(3, |t: &f64| *t, || {
            calls += 1;
            anyhow::ensure!(calls < 2, "run {calls} failed");
            Ok(1.0)
        });
        assert_eq!(r.unwrap_err().to_string(), "run 2 failed");
    }
}
