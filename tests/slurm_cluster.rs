//! The Slurm round trip on a real cluster: a small sweep (2 fleets x 2 seeds x 2
//! strategies, 60 s runs on grid10) written with `--slurm`, submitted, run by
//! Slurm, collected, and its tables, plots and every run's summary identical to the
//! same sweep run locally. On the way: a run made to fail is reported by spec with
//! its exit status and log, the partial table is written, a resubmission covers
//! only the run that is missing, and a run still queued is not submitted twice.
//! The sweep directory's name has a space, an apostrophe and a `%`. Then a task
//! given a time limit (1 minute) shorter than its run: warned by Slurm before the
//! limit, it stops at the end of a step, keeps what it measured (marked
//! interrupted), and `--collect` names it as interrupted, not missing.
//!
//! It needs a running cluster (`SLURM_CONF`), so it is ignored by a plain `cargo
//! test`; scripts/test runs it inside `scripts/slurm-local run -- cargo test --test
//! slurm_cluster -- --ignored` and says so when it cannot.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"));
    c.current_dir(root());
    c
}

fn sweep(out: &Path) -> Command {
    let mut c = bin();
    c.args([
        "sweep",
        "nets/grid10.sumocfg",
        "--fleet",
        "20,40",
        "--seeds",
        "2",
        "--strategies",
        "random,greedy",
        "--end",
        "60",
        "--quiet",
        "--out",
    ])
    .arg(out);
    c
}

fn run(c: &mut Command) -> Output {
    c.output().expect("the command starts")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn ok(o: Output) -> String {
    let (out, err) = text(&o);
    assert!(
        o.status.success(),
        "failed ({}):\nstdout:\n{out}\nstderr:\n{err}",
        o.status
    );
    out
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{} should exist: {e}", p.display()))
}

/// The number after `label` in `text` (`submitted batch 2 as job 17`).
fn job_after<'a>(text: &'a str, label: &str) -> &'a str {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("no {label:?} in:\n{text}"));
    text[at + label.len()..]
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap_or("")
}

/// Waits until Slurm no longer lists the job.
fn wait_for(job: &str) {
    let start = Instant::now();
    loop {
        let o = run(Command::new("squeue").args(["--noheader", "--jobs", job]));
        if !o.status.success() || o.stdout.is_empty() {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "job {job} still queued after 5 minutes:\n{}",
            String::from_utf8_lossy(&o.stdout)
        );
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// The cluster's two CPUs, one test at a time (the tests of a file run at once).
static CLUSTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn cluster() -> std::sync::MutexGuard<'static, ()> {
    CLUSTER
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn check_cluster() {
    let conf = std::env::var("SLURM_CONF").unwrap_or_default();
    assert!(
        !conf.is_empty(),
        "SLURM_CONF is not set: run this inside scripts/slurm-local run -- ..."
    );
    let sinfo = run(Command::new("sinfo").args(["--noheader", "--format=%t"]));
    assert!(
        sinfo.status.success(),
        "sinfo fails with SLURM_CONF={conf}: {}",
        String::from_utf8_lossy(&sinfo.stderr)
    );
}

const IDS: [&str; 8] = [
    "random-n20-s1",
    "greedy-n20-s1",
    "random-n20-s2",
    "greedy-n20-s2",
    "random-n40-s1",
    "greedy-n40-s1",
    "random-n40-s2",
    "greedy-n40-s2",
];

#[test]
#[ignore = "needs a Slurm cluster: scripts/slurm-local run -- cargo test --test slurm_cluster -- --ignored"]
fn a_sweep_run_by_slurm_gives_the_tables_of_a_local_sweep() {
    let _one = cluster();
    check_cluster();

    let tmp = tempfile::tempdir().expect("temp dir");
    let local = tmp.path().join("local");
    let dir = tmp.path().join("slurm sweep's 100%");

    // Locally.
    ok(run(sweep(&local).args(["-j", "2"])));

    // Written for Slurm but not submitted; one spec broken, the script submitted by
    // hand as the output says.
    let out = ok(run(sweep(&dir).args(["--slurm", "--max-parallel", "2"])));
    assert!(
        out.contains("8 to run") && out.contains("submit with:"),
        "{out}"
    );
    let script = dir.join("slurm").join("001").join("job.sbatch");
    let broken = dir.join("specs").join("greedy-n40-s2.json");
    let spec = read(&broken).replace(
        &root().join("nets/grid10.sumocfg").display().to_string(),
        "/nonexistent/grid10.sumocfg",
    );
    assert!(spec.contains("/nonexistent/"), "the spec names its sumocfg");
    std::fs::write(&broken, spec).expect("break a spec");
    let o = ok(run(Command::new("sbatch").arg("--parsable").arg(&script)));
    let first = o.trim().split(';').next().unwrap_or("").to_string();
    wait_for(&first);

    // Collected: seven runs, the eighth reported with its exit status and log.
    let o = run(bin().arg("sweep").arg("--collect").arg(&dir));
    let (out, err) = text(&o);
    assert!(
        !o.status.success(),
        "a missing run fails the collect:\n{out}"
    );
    assert!(out.contains("collected 7 of 8 runs"), "{out}");
    assert!(
        err.contains("greedy-n40-s2: FAILED with exit status 2")
            && err.contains("array task 7 of")
            && err.contains("logs/7.err")
            && err.contains("/nonexistent/grid10.sumocfg"),
        "{err}"
    );
    assert!(err.contains("1 of 8 runs are missing (1 failed"), "{err}");
    let md = read(&dir.join("table.md"));
    assert!(md.contains("(n=1)"), "the partial cell is marked:\n{md}");

    // Resubmitted, held: only the missing run; asked again while it is queued,
    // nothing is submitted twice.
    let out = ok(run(sweep(&dir).args([
        "--slurm",
        "--submit",
        "--max-parallel",
        "2",
        "--sbatch-arg=--hold",
    ])));
    assert!(
        out.contains("7 finished") && out.contains("1 to run"),
        "{out}"
    );
    let second = job_after(&out, "submitted batch 2 as job ").to_string();
    assert!(!second.is_empty(), "{out}");
    assert_eq!(
        read(&dir.join("slurm").join("002").join("tasks.txt")),
        "greedy-n40-s2\n"
    );
    let out = ok(run(sweep(&dir).args(["--slurm", "--submit"])));
    assert!(
        out.contains("1 still queued or running") && out.contains("nothing to submit"),
        "{out}"
    );
    assert!(!dir.join("slurm").join("003").exists());
    ok(run(Command::new("scontrol").args(["release", &second])));
    wait_for(&second);

    // Complete, and the same as the local sweep.
    let out = ok(run(bin().arg("sweep").arg("--collect").arg(&dir)));
    assert!(out.contains("collected 8 of 8 runs"), "{out}");
    for f in [
        "report.html",
        "table.md",
        "table.csv",
        "alloc_mean_vs_fleet.svg",
        "alloc_worst_vs_fleet.svg",
        "alloc_mean_incl_open_vs_fleet.svg",
    ] {
        assert_eq!(read(&dir.join(f)), read(&local.join(f)), "{f} differs");
    }
    for id in IDS {
        let run = |d: &Path| read(&d.join("runs").join(id).join("summary.json"));
        assert_eq!(run(&dir), run(&local), "{id}: summary.json differs");
    }
    assert_eq!(read(&dir.join("runs.jsonl")).lines().count(), 8);
    assert_eq!(read(&dir.join("times.csv")).lines().count(), 9);
    let log = read(&dir.join("slurm").join("002").join("logs").join("0.out"));
    assert!(
        log.contains("run greedy-n40-s2, array task 0 of job") && log.contains("exit status 0"),
        "{log}"
    );
}

#[test]
#[ignore = "needs a Slurm cluster: scripts/slurm-local run -- cargo test --test slurm_cluster -- --ignored"]
fn a_task_at_its_time_limit_keeps_what_it_measured_and_is_collected_as_interrupted() {
    let _one = cluster();
    check_cluster();
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("time limit");
    // 1000 taxis for three hours of simulated time: minutes of work, in one minute
    // (an hour's run was about 45 s on a quiet machine, and once ended before the
    // signal).
    let long = |c: &mut Command| {
        c.args([
            "sweep",
            "nets/grid10.sumocfg",
            "--fleet",
            "1000",
            "--seeds",
            "1",
        ])
        .args([
            "--strategies",
            "random",
            "--end",
            "10800",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .args(["--slurm", "--time", "1"]);
    };
    let mut c = bin();
    long(&mut c);
    let out = ok(run(c.arg("--submit")));
    let job = job_after(&out, "submitted batch 1 as job ").to_string();
    let script = read(&dir.join("slurm").join("001").join("job.sbatch"));
    assert!(script.contains("#SBATCH --signal=B:TERM@15\n"), "{script}");
    let started = Instant::now();
    wait_for(&job);
    let took = started.elapsed();
    assert!(took < Duration::from_secs(90), "the task took {took:?}");

    let id = "random-n1000-s1";
    let batch = dir.join("slurm").join("001");
    assert_eq!(read(&batch.join("status").join("0")).trim(), "143");
    let run_dir = dir.join("runs").join(id);
    assert!(
        !run_dir.join("result.json").exists(),
        "an interrupted run is not finished"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&run_dir.join("summary.json"))).expect("summary.json");
    let status = summary["settings"]["extra"]["status"]
        .as_str()
        .expect("a status");
    let t: f64 = status
        .strip_prefix("interrupted at t = ")
        .and_then(|r| r.strip_suffix(" by SIGTERM"))
        .unwrap_or_else(|| panic!("status {status:?}"))
        .parse()
        .expect("a time");
    assert!(t > 0.0 && t < 10800.0, "{status}");
    assert_eq!(summary["window"]["to"].as_f64(), Some(t));
    let tripinfo = read(&run_dir.join("tripinfo.xml"));
    assert!(
        tripinfo.trim_end().ends_with("</tripinfos>"),
        "SUMO was closed"
    );
    let log = read(&batch.join("logs").join("0.err"));
    assert!(log.contains("stopping run random-n1000-s1"), "{log}");
    assert!(
        log.contains(&format!("interrupted by SIGTERM at t = {t} s")),
        "{log}"
    );

    let o = run(bin().arg("sweep").arg("--collect").arg(&dir));
    let (out, err) = text(&o);
    assert!(!o.status.success(), "{out}");
    assert!(out.contains("collected 0 of 1 runs"), "{out}");
    assert!(
        err.contains("1 of 1 runs are missing (0 failed, 1 interrupted")
            && err.contains(&format!("{id}: INTERRUPTED: {status}"))
            && err.contains("give it more --time")
            && err.contains("array task 0 of job"),
        "{err}"
    );

    // Not finished: the next submission runs it again.
    let mut c = bin();
    long(&mut c);
    let out = ok(run(&mut c));
    assert!(
        out.contains("0 finished") && out.contains("1 to run"),
        "{out}"
    );
    eprintln!("the task was warned and ended {took:?} after submission, at t = {t} s");
}
