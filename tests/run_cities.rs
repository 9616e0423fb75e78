//! Real city networks taken as published, none pruned by hand: Ingolstadt as
//! TUM-VT publish it (shipped, nets/ingolstadt/) and the three cities SUMO's own
//! package publishes (nets/from-sumo/, linked from the installed eclipse-sumo
//! wheel by scripts/setup-sumo). Each loads with its taxis' world, and a short run
//! of every strategy keeps every taxi in it, at most 1 % of its recommendation
//! attempts falling back. One `compare` per city, two runs at a time. These need
//! SUMO (scripts/test installs it and makes the links) and fail, never skip,
//! without it.

use std::path::{Path, PathBuf};
use std::process::Command;

use wgc_core::net::TaxiWorld;

const CITIES: [(&str, &str, usize); 4] = [
    // (sumocfg, its network, taxi edges in its world)
    (
        "ingolstadt-published",
        "ingolstadt/ingolstadt.net.xml.gz",
        1349,
    ),
    ("berlin-drt", "from-sumo/berlin-drt.net.xml", 696),
    ("braunschweig", "from-sumo/braunschweig.net.xml", 153),
    (
        "koenigs-wusterhausen",
        "from-sumo/koenigs-wusterhausen.net.xml",
        59,
    ),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn summary(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// The recommendation attempts that fell back, of all attempts.
fn fell_back(f: &serde_json::Value) -> (u64, u64) {
    let attempts = f["recommendation_attempts"].as_u64().unwrap();
    let failed: u64 = [
        "no_recommendation",
        "route_refused",
        "route_unreadable",
        "route_off_network",
        "route_index_unknown",
        "route_back",
    ]
    .iter()
    .map(|k| f[*k].as_u64().unwrap_or(0))
    .sum();
    (failed, attempts)
}

#[test]
fn every_city_loads_with_its_world_and_every_strategy_stays_in_it() {
    let tmp = tempfile::tempdir().unwrap();
    let strategies = "wgc,wgc-paper,random,greedy,hotspot,sumo";
    for (city, file, world_edges) in CITIES {
        let net = root().join("nets").join(file);
        assert!(
            net.is_file(),
            "{} is missing: scripts/setup-sumo links it (nets/from-sumo/NOTICE.md)",
            net.display()
        );
        let world = TaxiWorld::load(&net).unwrap();
        assert_eq!(world.net.num_edges(), world_edges, "{city}");
        assert!(
            world.closed().next().is_some(),
            "{city} has ways out of its world"
        );
        let out = tmp.path().join(city);
        let o = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
            .current_dir(root())
            .args(["compare", &format!("nets/{city}.sumocfg"), "--quiet"])
            .args(["--fleet", "30", "--seeds", "1", "--end", "120", "-j", "2"])
            .args(["--strategies", strategies, "--out"])
            .arg(&out)
            .output()
            .expect("the wgc-sumo binary runs");
        assert!(
            o.status.success(),
            "{city}: compare failed ({}):\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        for strategy in strategies.split(',') {
            let s = summary(&out.join(format!("runs/{strategy}-n30-s1/summary.json")));
            let f = &s["fallbacks"];
            let (failed, attempts) = fell_back(f);
            if strategy != "sumo" {
                assert!(attempts >= 30, "{city} {strategy}: {attempts} attempts");
            }
            assert!(
                failed * 100 <= attempts,
                "{city} {strategy}: {failed} of {attempts} fell back: {f}"
            );
            assert_eq!(f["taxi_off_network"], 0, "{city} {strategy}: {f}");
            // A stand on a lane that does not permit taxis (lane 0 is often a
            // sidewalk or a bus lane in these cities) is refused by SUMO.
            assert!(
                f.get("stand_refused").is_none(),
                "{city} {strategy}: SUMO refused stands: {f}"
            );
            assert!(
                s["entry"].get("removed").is_none(),
                "{city} {strategy}: {}",
                s["entry"]
            );
            assert!(
                s["passengers"]["served"].as_u64().unwrap() > 0,
                "{city} {strategy}: nobody served"
            );
            let w = s["settings"]["extra"]["taxi_world"].as_str().unwrap();
            assert!(w.starts_with(&format!("{world_edges} of ")), "{city}: {w}");
        }
    }
}
