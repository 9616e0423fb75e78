//! Children that tests stop with signals. wgc-sumo keeps ignoring a stop signal
//! it was started ignoring (as under nohup, or in a test run a script started
//! with `&`, where SIGINT is ignored), so the tests' children start with SIGINT,
//! SIGHUP and SIGTERM at their defaults, as from a terminal.

use std::os::unix::process::CommandExt;
use std::process::Command;

/// `cmd` with the stop signals reset to their defaults in the child.
pub fn default_stop_signals(cmd: &mut Command) -> &mut Command {
    // SAFETY: between fork and exec, only async-signal-safe signal(2) calls.
    unsafe {
        cmd.pre_exec(|| {
            for sig in [libc::SIGINT, libc::SIGHUP, libc::SIGTERM] {
                libc::signal(sig, libc::SIG_DFL);
            }
            Ok(())
        })
    }
}
