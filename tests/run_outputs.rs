//! What a real run leaves for people to look at: drivers.csv and requests.csv
//! agree with summary.json, report.html carries summary.json's numbers, the idle
//! samples add up, `--fcd` writes SUMO's FCD with the taxis' states, and all of it
//! is the same for the same seed. Needs SUMO (fails, never skips, without it).

mod report_support;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(out: &Path, extra: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
        .current_dir(root())
        .args([
            "run",
            "nets/grid10.sumocfg",
            "--quiet",
            "--fleet",
            "80",
            "--end",
            "240",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .expect("the wgc-sumo binary runs");
    assert!(
        o.status.success(),
        "wgc-sumo run failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CSV as rows of (column -> value).
fn table(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            assert_eq!(v.len(), header.len(), "{l}");
            header
                .iter()
                .cloned()
                .zip(v.iter().map(|x| x.to_string()))
                .collect()
        })
        .collect()
}

fn f(x: &str) -> f64 {
    x.parse().unwrap_or_else(|_| panic!("not a number: {x:?}"))
}

#[test]
fn tables_and_report_agree_with_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a");
    run(&dir, &["--strategy", "greedy"]);
    let sum: serde_json::Value = serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
    let num = |p: &str| {
        sum.pointer(p)
            .and_then(|v| v.as_f64())
            .unwrap_or_else(|| panic!("{p}"))
    };

    let drivers = table(&read(&dir.join("drivers.csv")));
    assert_eq!(drivers.len() as f64, num("/settings/fleet"));
    let total = |k: &str| drivers.iter().map(|r| f(&r[k])).sum::<f64>();
    // Rounded per row in the CSV (metres, hundredths of seconds).
    assert!((total("total_km") - num("/distance/total_km")).abs() < 0.002 * drivers.len() as f64);
    assert!(
        (total("occupied_km") - num("/distance/occupied_km")).abs() < 0.002 * drivers.len() as f64
    );
    assert!((total("idle_s") - num("/drivers/idle_total_s")).abs() < 0.01 * drivers.len() as f64);
    assert!(
        (total("idle_still_s") - num("/drivers/idle_still_s")).abs() < 0.01 * drivers.len() as f64
    );
    let open = drivers
        .iter()
        .filter(|r| r["idle_at_end"] == "true")
        .count() as f64;
    assert_eq!(
        total("idle_spells") - open,
        num("/drivers/time_to_allocation/count")
    );
    assert_eq!(open, num("/drivers/censored/count"));
    assert!(
        num("/drivers/idle_still_s") > 0.0,
        "idle taxis never stood still at traffic lights?"
    );

    let requests = table(&read(&dir.join("requests.csv")));
    let count = |fate: &str| requests.iter().filter(|r| r["fate"] == fate).count() as f64;
    assert_eq!(count("delivered"), num("/passengers/delivered"));
    assert_eq!(count("in_vehicle"), num("/passengers/in_vehicle"));
    assert_eq!(count("abandoned"), num("/passengers/abandoned"));
    assert_eq!(count("assigned"), num("/passengers/assigned"));
    assert_eq!(count("waiting"), num("/passengers/waiting"));
    assert_eq!(
        requests.len() as f64 - count("not_requested"),
        num("/passengers/requests")
    );
    let waits: Vec<f64> = requests
        .iter()
        .filter(|r| !r["wait_s"].is_empty())
        .map(|r| f(&r["wait_s"]))
        .collect();
    let mean = waits.iter().sum::<f64>() / waits.len() as f64;
    assert!((mean - num("/passengers/wait/mean")).abs() < 0.01);

    // The per-edge idle samples: no more standing still than the taxis reported.
    let events = read(&dir.join("events.csv"));
    let (mut edge_still, mut taxi_still, mut edge_idle) = (0.0, 0.0, 0.0);
    for r in table(&events) {
        match r["event"].as_str() {
            "idle_edge" => {
                edge_idle += f(&r["value"]);
                edge_still += f(&r["still"]);
            }
            "idle_still" => taxi_still += f(&r["still"]),
            _ => {}
        }
    }
    assert!(
        edge_still <= taxi_still + 1.0,
        "{edge_still} > {taxi_still}"
    );
    assert!(edge_idle > 0.0 && edge_idle <= num("/drivers/idle_total_s") + 1.0);

    let html = read(&dir.join("report.html"));
    let n = report_support::check_against_summary(&html, &sum);
    assert!(n >= 60, "{n}");
    // Small: per-edge aggregates, not per event.
    assert!(html.len() < 400_000, "report.html is {} bytes", html.len());
}

#[test]
fn fcd_on_request_and_the_same_seed_gives_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    run(&a, &["--fcd"]);
    run(&b, &["--fcd"]);
    run(&c, &[]);
    let fcd = read(&a.join("fcd.xml"));
    assert!(fcd.contains("<fcd-export"), "not an FCD file");
    assert!(
        fcd.contains("device.taxi.state=\""),
        "no taxi states in the FCD"
    );
    assert!(read(&a.join("report.html")).contains("href=\"fcd.xml\""));
    assert!(!c.join("fcd.xml").exists(), "FCD written without --fcd");
    for file in [
        "events.csv",
        "summary.json",
        "drivers.csv",
        "requests.csv",
        "report.html",
    ] {
        assert!(read(&a.join(file)) == read(&b.join(file)), "{file} differs");
    }
    // SUMO stamps the FCD's header with the time it was written; the data agree.
    let body = |p: &Path| read(p).split_once("<fcd-export").map(|x| x.1.to_string());
    assert!(
        body(&a.join("fcd.xml")) == body(&b.join("fcd.xml")),
        "fcd.xml differs"
    );
    // FCD output changes nothing the run measures.
    assert!(read(&a.join("events.csv")) == read(&c.join("events.csv")));
}
