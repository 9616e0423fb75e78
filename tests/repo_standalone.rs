//! The repository stands alone: a clone has no sibling folders, so no source, test,
//! bench, script or doc may point outside it, and the networks it ships carry their
//! licence notices.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with('.') || name == "target" || name == "out" {
            continue;
        }
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

#[test]
fn nothing_in_the_repository_reads_a_sibling_folder() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut all = Vec::new();
    files(root, &mut all);
    // Spelled in two pieces so that this file does not match itself.
    let needle = format!("../{}", "shared");
    let mut offenders = Vec::new();
    for path in &all {
        let Ok(text) = std::fs::read_to_string(path) else {
            continue; // binary (gzip networks, byte fixtures)
        };
        for (n, line) in text.lines().enumerate() {
            if line.contains(&needle) {
                offenders.push(format!("{}:{}: {line}", path.display(), n + 1));
            }
        }
    }
    assert!(offenders.len() < all.len(), "walked {} files", all.len());
    assert!(
        offenders.is_empty(),
        "these lines read outside the repository:\n{}",
        offenders.join("\n")
    );
}

#[test]
fn shipped_city_networks_carry_their_notice_and_licence() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("nets/ingolstadt");
    for f in [
        "NOTICE.md",
        "LICENSE-Apache-2.0.md",
        "ingolstadt_taxi.net.xml.gz",
        "ingolstadt.net.xml.gz",
    ] {
        assert!(dir.join(f).is_file(), "nets/ingolstadt/{f} is missing");
    }
    let notice = std::fs::read_to_string(dir.join("NOTICE.md")).unwrap();
    assert!(notice.contains("Apache License 2.0") && notice.contains("OpenStreetMap"));
    // The cities measured as published (DLR-TS, Eclipse Public License 2.0) and
    // LuST (MIT, built from its OSM file): their networks are not shipped (data a
    // developer fetched stays out of the repository), so each NOTICE names where
    // the file comes from (its SHA-256, or the command that builds it) and its
    // licence, and the sumocfg and scenario that use it are here.
    let nets = root.join("nets");
    let dlr = ["Eclipse Public License 2.0", "DLR-TS/sumo-", "SHA-256"];
    let lust = ["MIT", "lcodeca/LuSTScenario", "netconvert --osm-files"];
    for (city, says) in [
        ("luebeck", dlr),
        ("brunswick", dlr),
        ("badhersfeld", dlr),
        ("cologne", dlr),
        ("berlin-doerpfeldstr", dlr),
        ("lust", lust),
    ] {
        for f in [format!("{city}.sumocfg"), format!("{city}.wgc.toml")] {
            assert!(nets.join(&f).is_file(), "nets/{f} is missing");
        }
        let notice = std::fs::read_to_string(nets.join(city).join("NOTICE.md")).unwrap();
        for text in says.iter().chain(&["OpenStreetMap", "not shipped"]) {
            assert!(
                notice.contains(text),
                "nets/{city}/NOTICE.md lacks {text:?}"
            );
        }
    }
    // SUMO's own published cities, linked from the installed package by
    // scripts/setup-sumo and never committed: the NOTICE names each file in the
    // package with its SHA-256, and the licence.
    let from_sumo = std::fs::read_to_string(nets.join("from-sumo/NOTICE.md")).unwrap();
    for text in [
        "Eclipse Public License 2.0",
        "OpenStreetMap",
        "scripts/setup-sumo",
    ] {
        assert!(
            from_sumo.contains(text),
            "nets/from-sumo/NOTICE.md lacks {text:?}"
        );
    }
    for (city, in_package) in [
        ("berlin-drt", "tools/game/DRT/osm.net.xml"),
        ("braunschweig", "tools/game/bs3d/bs.net.xml"),
        ("koenigs-wusterhausen", "tools/game/A10KW/osm.net.xml"),
    ] {
        let cfg = std::fs::read_to_string(nets.join(format!("{city}.sumocfg"))).unwrap();
        assert!(
            cfg.contains(&format!("from-sumo/{city}.net.xml")),
            "nets/{city}.sumocfg"
        );
        assert!(
            from_sumo.contains(&format!("`{city}.net.xml` | `{in_package}`")),
            "nets/from-sumo/NOTICE.md does not name {city}'s file"
        );
        let setup = std::fs::read_to_string(root.join("scripts/setup-sumo")).unwrap();
        assert!(
            setup.contains(&format!("{city} {in_package}")),
            "scripts/setup-sumo does not link {city}"
        );
    }
    let ignored = std::fs::read_to_string(root.join(".gitignore")).unwrap();
    assert!(ignored.lines().any(|l| l == "/nets/from-sumo/*.net.xml"));
    // Every network directory is one of those: a new one needs its notice too.
    for entry in std::fs::read_dir(&nets).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            assert!(
                path.join("NOTICE.md").is_file(),
                "{} has no NOTICE.md",
                path.display()
            );
        }
    }
}
