//! The libsumo backend imports SUMO from the project's `.venv` only: modules of
//! the same names lying in the working directory (`libsumo.py`; `traci.py` and
//! `sumolib.py`, which libsumo's package imports; `typing.py`, a standard module
//! libsumo imports) are never imported. With `PYTHONPATH` naming another folder
//! that holds such fakes, the venv's SUMO still wins; with `PYTHONPATH` putting
//! the working directory itself on Python's path, SUMO's modules still come from
//! the venv (the entry is dropped before libsumo is imported), though Python's
//! own start-up has by then read that path (docs/security.md). Each fake module
//! would leave a file behind if it ran. Needs SUMO and libsumo from
//! scripts/setup-sumo; fails, never skips, without them.
#![cfg(feature = "libsumo")]

use std::path::{Path, PathBuf};
use std::process::Command;

const SUMO_MODULES: [&str; 3] = ["libsumo", "traci", "sumolib"];

fn plant(dir: &Path, modules: &[&str]) {
    for m in modules {
        let marker = dir.join(format!("{m}-was-imported"));
        std::fs::write(
            dir.join(format!("{m}.py")),
            format!(
                "open({:?}, 'w').close()\nraise ImportError('the fake {m}')\n",
                marker.display().to_string()
            ),
        )
        .unwrap();
    }
}

fn ran(dir: &Path, modules: &[&str]) -> Vec<String> {
    modules
        .iter()
        .filter(|m| dir.join(format!("{m}-was-imported")).exists())
        .map(|m| m.to_string())
        .collect()
}

/// A short libsumo run in `cwd` with `PYTHONPATH` as given.
fn run(cwd: &Path, pythonpath: Option<&str>) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut c = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"));
    c.current_dir(cwd)
        .arg("run")
        .arg(root.join("nets/grid10.sumocfg"))
        .args(["--backend", "libsumo", "--fleet", "5", "--end", "10"])
        .args(["--strategy", "random", "--quiet", "--out", "out"])
        .env("WGC_SUMO_VENV", root.join(".venv"));
    match pythonpath {
        Some(p) => c.env("PYTHONPATH", p),
        None => c.env_remove("PYTHONPATH"),
    };
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "PYTHONPATH={pythonpath:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(cwd.join("out/summary.json").is_file());
}

#[test]
fn modules_in_the_working_directory_are_never_imported() {
    let dir = tempfile::tempdir().unwrap();
    let all = ["libsumo", "traci", "sumolib", "typing"];
    plant(dir.path(), &all);
    run(dir.path(), None);
    assert_eq!(ran(dir.path(), &all), Vec::<String>::new());
}

#[test]
fn the_venvs_sumo_wins_over_fakes_on_pythonpath() {
    let dir = tempfile::tempdir().unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    plant(elsewhere.path(), &SUMO_MODULES);
    run(dir.path(), Some(&elsewhere.path().display().to_string()));
    assert_eq!(ran(elsewhere.path(), &SUMO_MODULES), Vec::<String>::new());
}

#[test]
fn a_working_directory_on_pythonpath_does_not_supply_sumo() {
    for pythonpath in [":", "."] {
        let dir = tempfile::tempdir().unwrap();
        plant(dir.path(), &SUMO_MODULES);
        run(dir.path(), Some(pythonpath));
        assert_eq!(
            ran(dir.path(), &SUMO_MODULES),
            Vec::<String>::new(),
            "PYTHONPATH={pythonpath:?}"
        );
    }
}
