//! `wgc-sumo run nets/ingolstadt.sumocfg`: the real city scenario end to end on
//! headless SUMO, checked through the files a user gets. Needs SUMO (scripts/test
//! installs it); fails, never skips, without it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
        .current_dir(root())
        .args(["run", "nets/ingolstadt.sumocfg", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("the wgc-sumo binary runs")
}

fn ok(o: &Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "wgc-sumo failed ({}):\nstdout:\n{stdout}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{} should exist: {e}", p.display()))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&dir.join("summary.json"))).expect("summary.json is JSON")
}

/// Requests = served + abandoned + still waiting; every taxi in exactly one state at
/// every step once all have entered; the tripinfo cross-check agrees.
fn check_accounting(dir: &Path, stdout: &str, fleet: usize) {
    let s = summary(dir);
    let p = &s["passengers"];
    let n = |k: &str| {
        p[k].as_u64()
            .unwrap_or_else(|| panic!("passengers.{k} in {s}"))
    };
    assert!(n("requests") > 0, "no requests in {s}");
    assert!(n("served") > 0, "nobody served: {s}");
    assert_eq!(
        n("requests"),
        n("served") + n("abandoned") + n("still_waiting"),
        "{s}"
    );
    for line in read(&dir.join("timeline.csv")).lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        if v[0] < 2.5 {
            continue;
        }
        let taxis = (v[1] + v[2] + v[3]) as usize;
        assert_eq!(taxis, fleet, "at t = {}: {taxis} taxis in a state", v[0]);
    }
    assert!(
        stdout.contains("tripinfo cross-check: agrees"),
        "cross-check: {stdout}"
    );
    // Every planned taxi is accounted for: all of these small fleets get in.
    let e = &s["entry"];
    assert_eq!(e["planned"].as_u64(), Some(fleet as u64), "{e}");
    assert_eq!(e["entered"].as_u64(), Some(fleet as u64), "{e}");
    assert_eq!(e["never_entered"].as_u64(), Some(0), "{e}");
    assert!(!stdout.contains("taxis entered"), "{stdout}");
}

#[test]
fn wgc_and_random_run_on_ingolstadt_and_pass_the_accounting_checks() {
    for strategy in ["wgc", "random"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(strategy);
        let stdout = ok(&run(
            &out,
            &["--strategy", strategy, "--fleet", "60", "--end", "240"],
        ));
        check_accounting(&out, &stdout, 60);
        let s = summary(&out);
        assert!(
            s["settings"]["network"]
                .as_str()
                .unwrap()
                .ends_with("ingolstadt_taxi.net.xml.gz"),
            "{s}"
        );
    }
}

#[test]
fn demand_from_the_trip_file_with_learned_then_historical_rates() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("learned");
    let stdout = ok(&run(
        &first,
        &[
            "--scenario",
            "nets/ingolstadt-trips.wgc.toml",
            "--strategy",
            "hotspot",
            "--knowledge",
            "learned",
            "--fleet",
            "60",
            "--end",
            "240",
        ],
    ));
    check_accounting(&first, &stdout, 60);
    let s = summary(&first);
    let extra = &s["settings"]["extra"];
    assert!(
        extra["demand.knowledge"]
            .as_str()
            .unwrap()
            .starts_with("learned (bins of 300 s"),
        "{s}"
    );
    let demand = extra["demand"].as_str().unwrap();
    assert!(
        demand.contains("ingolstadt-trips.csv: 569 rows") && demand.contains("outside the network"),
        "{demand}"
    );
    assert!(stdout.contains("requests from: "), "{stdout}");
    // Rows after 08:04 are after this run's end; every drop has its line.
    let rejected = read(&first.join("rejected-requests.csv"));
    assert!(rejected.lines().count() > 100, "{rejected}");
    assert!(rejected.contains(",after the end,"), "{rejected}");

    // Another seed, with the first run's requests as history.
    let sc = dir.path().join("history.wgc.toml");
    std::fs::write(
        &sc,
        format!(
            "[demand]\nplacement = \"kerb\"\nposition_margin = 10.0\nknowledge = \"history\"\n\
             history = {:?}\n[strategy.wgc]\nsearch = \"exhaustive\"\n",
            first.join("requests.csv").display().to_string()
        ),
    )
    .unwrap();
    let second = dir.path().join("history");
    let stdout = ok(&run(
        &second,
        &[
            "--scenario",
            sc.to_str().unwrap(),
            "--strategy",
            "greedy",
            "--seed",
            "2",
            "--fleet",
            "60",
            "--end",
            "240",
        ],
    ));
    check_accounting(&second, &stdout, 60);
    let k = summary(&second)["settings"]["extra"]["demand.knowledge"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        k.starts_with("history (") && k.contains("requests.csv"),
        "{k}"
    );
}
