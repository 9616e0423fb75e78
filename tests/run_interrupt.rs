//! A run stopped by a signal keeps what it measured: SIGTERM, SIGHUP and a
//! terminal's Ctrl-C (SIGINT to the whole process group, SUMO's spared by its
//! own group) stop it at the end of the step, SUMO is closed (its tripinfo.xml a
//! whole XML document), `summary.json` says `interrupted at t = T by SIG` and
//! covers `[warmup, T]`, `events.csv` ends on a whole step, stderr says what was
//! kept, and the exit status is the shell's for the signal (130, 143, 129). A
//! second SIGINT ends it at once with `events.csv` still whole. The real binary
//! and the real SUMO (fails, never skips, without it); each run is signalled
//! from Rust, since a shell's background job would start with SIGINT ignored.

mod signal_support;

use std::io::Read as _;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A run far longer than the test waits for, in a process group of its own (as a
/// terminal's foreground job), its stderr read line by line into the channel.
fn start(out: &Path, extra: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"));
    cmd.current_dir(root())
        .args(["run", "nets/grid10.sumocfg", "--quiet", "--end", "3600"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .process_group(0);
    signal_support::default_stop_signals(&mut cmd);
    let mut child = cmd.spawn().expect("the wgc-sumo binary runs");
    let mut err = child.stderr.take().expect("stderr");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = Vec::new();
        let mut byte = [0u8; 1];
        while let Ok(1) = err.read(&mut byte) {
            if byte[0] == b'\n' {
                let _ = tx.send(String::from_utf8_lossy(&buf).into_owned());
                buf.clear();
            } else {
                buf.push(byte[0]);
            }
        }
    });
    (child, rx)
}

fn signal(pid: i32, sig: i32) {
    // SAFETY: kill(2) on our own child (or its process group, pid < 0).
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0, "kill({pid}, {sig})");
}

/// The time of the last row of events.csv (0 before any).
fn simulated(events: &Path) -> f64 {
    let text = std::fs::read_to_string(events).unwrap_or_default();
    text.lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or(0.0)
}

/// Waits until the run has simulated `t` seconds.
fn wait_until_simulated(child: &mut Child, out: &Path, t: f64) {
    let started = Instant::now();
    while simulated(&out.join("events.csv")) < t {
        if let Some(status) = child.try_wait().expect("try_wait") {
            panic!("the run ended before t = {t} s: {status}");
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the run did not reach t = {t} s in 2 minutes"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The SUMO this run started (its child named `sumo`).
fn sumo_of(pid: u32) -> u32 {
    let started = Instant::now();
    loop {
        for e in std::fs::read_dir("/proc").expect("/proc").flatten() {
            let Some(p) = e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
                continue;
            };
            let Some((name, rest)) = stat.split_once(") ") else {
                continue;
            };
            let ppid = rest.split_whitespace().nth(1).and_then(|x| x.parse().ok());
            if name.ends_with("(sumo") && ppid == Some(pid) {
                return p;
            }
        }
        assert!(started.elapsed() < Duration::from_secs(30), "no SUMO child");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        s.rsplit_once(") ")
            .is_some_and(|(_, r)| !r.starts_with('Z'))
    })
}

/// Waits for the exit; its status code, how long it took, and stderr's lines.
fn finish(child: &mut Child, rx: &mpsc::Receiver<String>, within: Duration) -> (i32, f64, String) {
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("try_wait") {
            break s;
        }
        if t0.elapsed() > within {
            let _ = child.kill();
            panic!("still running {within:?} after the signal");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = t0.elapsed().as_secs_f64();
    std::thread::sleep(Duration::from_millis(50));
    let err: Vec<String> = rx.try_iter().collect();
    let code = status
        .code()
        .unwrap_or_else(|| panic!("ended by a signal, not an exit: {status}"));
    (code, took, err.join("\n"))
}

/// events.csv ends on a whole row, every row has the header's columns, and the
/// last one is at `t`.
fn events_whole(path: &Path, t: f64) {
    let text = std::fs::read_to_string(path).expect("events.csv");
    assert!(text.ends_with('\n'), "events.csv ends mid-row");
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    let width = rows.headers().expect("header").len();
    let mut last = 0.0;
    for r in rows.records() {
        let r = r.expect("a whole row");
        assert_eq!(r.len(), width, "row {r:?}");
        last = r[0].parse().expect("a time");
    }
    assert_eq!(last, t, "events.csv's last row");
}

/// tripinfo.xml is one whole XML document; how many trips and persons it has.
fn tripinfo_whole(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).expect("tripinfo.xml");
    let mut reader = quick_xml::Reader::from_str(&text);
    let (mut depth, mut trips, mut roots) = (0i64, 0, 0);
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) => {
                if depth == 0 {
                    roots += 1;
                    assert_eq!(e.name().as_ref(), b"tripinfos");
                }
                trips += usize::from(depth == 1);
                depth += 1;
            }
            Ok(quick_xml::events::Event::Empty(_)) => trips += usize::from(depth == 1),
            Ok(quick_xml::events::Event::End(_)) => depth -= 1,
            Ok(quick_xml::events::Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!("tripinfo.xml at byte {}: {e}", reader.buffer_position()),
        }
    }
    assert_eq!(
        (depth, roots),
        (0, 1),
        "tripinfo.xml is not one whole document"
    );
    trips
}

fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// Stops a run with `sig` (to its process group: a terminal's way) after it has
/// simulated 40 s and checks everything it kept; the time it stopped at.
fn interrupted_run(extra: &[&str], sig: i32, name: &str, code: i32, warmup: f64) -> f64 {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run");
    let (mut child, rx) = start(&out, extra);
    wait_until_simulated(&mut child, &out, 40.0);
    // Under libsumo SUMO is this process.
    let sumo = (!extra.contains(&"libsumo")).then(|| sumo_of(child.id()));
    signal(-(child.id() as i32), sig);
    let (got, took, err) = finish(&mut child, &rx, Duration::from_secs(30));
    assert_eq!(got, code, "exit status; stderr:\n{err}");
    if let Some(sumo) = sumo {
        assert!(
            !alive(sumo),
            "SUMO {sumo} still running after the run ended"
        );
    }
    let s = summary(&out);
    let status = s["settings"]["extra"]["status"].as_str().expect("a status");
    let t: f64 = status
        .strip_prefix("interrupted at t = ")
        .and_then(|r| r.strip_suffix(&format!(" by {name}")))
        .unwrap_or_else(|| panic!("status {status:?}"))
        .parse()
        .expect("the time it stopped");
    assert!(t >= 40.0, "stopped at t = {t}, before it was signalled");
    // Its figures cover what it ran, from the warm-up on.
    assert_eq!(
        s["window"]["from"].as_f64(),
        Some(warmup),
        "{}",
        s["window"]
    );
    assert_eq!(s["window"]["to"].as_f64(), Some(t), "{}", s["window"]);
    assert_eq!(s["settings"]["end"].as_f64(), Some(3600.0));
    assert!(s["tripinfo"].is_object(), "cross-checked against tripinfo");
    for says in [
        format!("interrupted by {name} at t = {t} s of 3600 s"),
        format!("kept in {}", out.display()),
        "summary.json (marked interrupted".into(),
        format!("[{warmup}, {t}] s"),
        "events.csv".into(),
        "tripinfo.xml".into(),
    ] {
        assert!(err.contains(&says), "stderr lacks {says:?}:\n{err}");
    }
    assert!(!err.contains("error:"), "{err}");
    events_whole(&out.join("events.csv"), t);
    assert!(tripinfo_whole(&out.join("tripinfo.xml")) > 0);
    assert!(out.join("report.html").is_file() && out.join("drivers.csv").is_file());
    if extra.windows(2).any(|w| w == ["--strategy", "wgc"]) {
        // WGC's log, written out as the run went: every prediction up to the stop in
        // predictions.csv, the calibration computed from it, the spill file gone.
        assert!(
            s["calibration"].is_object(),
            "no calibration: {}",
            s["settings"]
        );
        let preds = std::fs::read_to_string(out.join("predictions.csv")).expect("predictions.csv");
        let made: Vec<f64> = preds
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert!(
            !made.is_empty() && made.iter().all(|&at| at <= t),
            "{made:?}"
        );
        assert!(
            !out.join(".forecast-bins.spill").exists(),
            "spill file left behind"
        );
    }
    eprintln!("{name}: stopped at t = {t} s, exited {took:.2} s after the signal");
    t
}

#[test]
fn sigterm_stops_a_run_at_the_end_of_its_step_and_keeps_what_it_measured() {
    let args = ["--strategy", "random", "--fleet", "300", "--warmup", "20"];
    interrupted_run(&args, libc::SIGTERM, "SIGTERM", 143, 20.0);
}

#[test]
fn ctrl_c_to_the_process_group_spares_sumo_until_the_run_has_closed_it() {
    // WGC, so its own outputs (predictions, calibration) are kept too.
    let args = ["--strategy", "wgc", "--fleet", "100"];
    interrupted_run(&args, libc::SIGINT, "SIGINT", 130, 0.0);
}

#[test]
fn sighup_stops_a_run_as_sigterm_does() {
    let args = ["--strategy", "greedy", "--fleet", "100"];
    interrupted_run(&args, libc::SIGHUP, "SIGHUP", 129, 0.0);
}

#[cfg(feature = "libsumo")]
#[test]
fn ctrl_c_stops_a_libsumo_run_too() {
    // SUMO and Python in this process: neither may take the signal first.
    let args = [
        "--strategy",
        "random",
        "--fleet",
        "100",
        "--backend",
        "libsumo",
    ];
    interrupted_run(&args, libc::SIGINT, "SIGINT", 130, 0.0);
}

#[test]
fn a_second_ctrl_c_ends_the_run_at_once_with_events_csv_whole() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run");
    let (mut child, rx) = start(&out, &["--strategy", "random", "--fleet", "100"]);
    wait_until_simulated(&mut child, &out, 20.0);
    // SUMO stopped: the step under way never ends, so only the second signal can.
    let sumo = sumo_of(child.id());
    signal(sumo as i32, libc::SIGSTOP);
    signal(-(child.id() as i32), libc::SIGINT);
    let first = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("a word on the first signal");
    assert!(
        first.contains("SIGINT: stopping at the end of this step"),
        "{first}"
    );
    // Blocked on SUMO's reply: events.csv has its last rows.
    std::thread::sleep(Duration::from_millis(200));
    let t = simulated(&out.join("events.csv"));
    signal(-(child.id() as i32), libc::SIGINT);
    let (code, _, err) = finish(&mut child, &rx, Duration::from_secs(10));
    assert_eq!(code, 130, "{err}");
    assert!(err.contains("SIGINT again: stopping at once"), "{err}");
    // SUMO dies with the controller, stopped or not.
    let gone = Instant::now();
    while alive(sumo) {
        assert!(
            gone.elapsed() < Duration::from_secs(5),
            "SUMO {sumo} left behind"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!out.join("summary.json").exists(), "no summary at once");
    events_whole(&out.join("events.csv"), t);
}
