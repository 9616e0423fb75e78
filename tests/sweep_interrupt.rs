//! A sweep stopped by a terminal's Ctrl-C (SIGINT to its process group) starts no
//! more runs and passes the signal on to the running ones, which stop at the end
//! of their step and keep what they measured, marked interrupted and without a
//! `result.json`; it exits 130, names the runs finished, interrupted and not
//! started, and prints the exact command that continues it. `--collect` names
//! an interrupted run as such, and that command, run by a shell, ends with the
//! table of the same sweep never interrupted. The real binary and SUMO (fails,
//! never skips, without it).

mod signal_support;

use std::io::Read as _;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const END: f64 = 240.0;

/// 2 fleets x 2 strategies x 2 seeds = 8 runs of 240 s.
fn sweep(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"));
    c.current_dir(root())
        .args(["sweep", "nets/grid10.sumocfg", "--fleet", "10,20"])
        .args(["--seeds", "2", "--strategies", "random,hotspot"])
        .args(["--end", &END.to_string(), "-j", "2", "--quiet", "--out"])
        .arg(out);
    c
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn runs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("runs"))
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// The time of the last row of a run's events.csv (0 before any).
fn simulated(run: &Path) -> f64 {
    read_or_empty(&run.join("events.csv"))
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or(0.0)
}

fn read_or_empty(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_default()
}

#[test]
fn a_sweep_stopped_by_ctrl_c_says_how_to_resume_and_resumes_to_the_uninterrupted_table() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let o = sweep(&whole).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (md, csv) = (
        read(&whole.join("table.md")),
        read(&whole.join("table.csv")),
    );

    // A name a shell must quote, so that the printed command is checked too.
    let cut = tmp.path().join("cut sweep's");
    let mut cmd = sweep(&cut);
    cmd.stdout(Stdio::null())
        .stderr(Stdio::piped())
        .process_group(0);
    signal_support::default_stop_signals(&mut cmd);
    let mut child = cmd.spawn().unwrap();
    // Once a run has finished and another is well inside its run.
    let started = Instant::now();
    loop {
        let finished = read_or_empty(&cut.join("runs.jsonl")).lines().count();
        let midway = runs(&cut).iter().any(|r| {
            let t = simulated(r);
            !r.join("result.json").exists() && (20.0..END - 100.0).contains(&t)
        });
        if finished >= 1 && midway {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before a run was midway"
        );
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no run midway"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // SAFETY: kill(2) on the process group of our own child, as a terminal does.
    unsafe {
        libc::kill(-(child.id() as i32), libc::SIGINT);
    }
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("sweep interrupted by SIGINT: "), "{err}");
    let interrupted: Vec<&str> = err
        .lines()
        .filter(|l| l.contains(": interrupted at t = "))
        .collect();
    assert!(
        !interrupted.is_empty(),
        "no run named as interrupted:\n{err}"
    );
    for line in &interrupted {
        let id = line.trim().split(':').next().unwrap();
        let run = cut.join("runs").join(id);
        assert!(
            !run.join("result.json").exists(),
            "{id} was interrupted but left a result that counts as finished"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&read(&run.join("summary.json"))).unwrap();
        let st = summary["settings"]["extra"]["status"].as_str().unwrap();
        assert!(st.starts_with("interrupted at t = ") && st.ends_with(" by SIGINT"));
    }
    let resume = err
        .split("continue with:\n  ")
        .nth(1)
        .unwrap_or_else(|| panic!("no command to continue:\n{err}"))
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert!(resume.ends_with(" --resume"), "{resume}");

    // Collected, the interrupted runs are named as such.
    let o = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
        .current_dir(root())
        .args(["sweep", "--collect"])
        .arg(&cut)
        .output()
        .unwrap();
    let collected = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{collected}");
    assert!(
        collected.contains(&format!("{} interrupted", interrupted.len())),
        "{collected}"
    );
    assert!(
        collected.contains("INTERRUPTED: interrupted at t = "),
        "{collected}"
    );

    // The printed command, as the user would paste it into a shell.
    let o = Command::new("bash")
        .arg("-c")
        .arg(&resume)
        .current_dir(root())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{resume}:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("already finished (skipped)"), "{stdout}");
    assert_eq!(read(&cut.join("table.md")), md);
    assert_eq!(read(&cut.join("table.csv")), csv);
}
