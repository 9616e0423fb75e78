//! The city networks shipped as published (nets/<city>/, none pruned by hand): each
//! loads with its taxis' world, and a short run of every strategy with a small
//! fleet keeps every taxi in it, at most 1 % of its recommendation attempts falling
//! back. One `compare` per city, two runs at a time. These need SUMO (scripts/test
//! installs it) and fail, never skip, without it. LuST's network is not shipped
//! (nets/lust/NOTICE.md), so it has no test here.

use std::path::{Path, PathBuf};
use std::process::Command;

use wgc_core::net::TaxiWorld;

const CITIES: [(&str, usize); 5] = [
    // (city, taxi edges in its world)
    ("luebeck", 938),
    ("cologne", 1385),
    ("berlin-doerpfeldstr", 606),
    ("brunswick", 2093),
    ("badhersfeld", 3914),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn summary(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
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
    for (city, world_edges) in CITIES {
        let net = root().join(format!("nets/{city}/{city}.net.xml.gz"));
        let world = TaxiWorld::load(&net).unwrap();
        assert_eq!(world.net.num_edges(), world_edges, "{city}");
        assert!(world.closed().len() > 0, "{city} has ways out of its world");
        let out = tmp.path().join(city);
        let o = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
            .current_dir(root())
            .args(["compare", &format!("nets/{city}.sumocfg"), "--quiet"])
            .args(["--fleet", "20", "--seeds", "1", "--end", "60", "-j", "2"])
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
            let s = summary(&out.join(format!("runs/{strategy}-n20-s1/summary.json")));
            let f = &s["fallbacks"];
            let (failed, attempts) = fell_back(f);
            assert!(
                failed * 100 <= attempts,
                "{city} {strategy}: {failed} of {attempts} fell back: {f}"
            );
            assert_eq!(f["taxi_off_network"], 0, "{city} {strategy}: {f}");
            assert!(
                s["entry"].get("removed").is_none(),
                "{city} {strategy}: {}",
                s["entry"]
            );
            let w = s["settings"]["extra"]["taxi_world"].as_str().unwrap();
            assert!(w.starts_with(&format!("{world_edges} of ")), "{city}: {w}");
        }
    }
}
