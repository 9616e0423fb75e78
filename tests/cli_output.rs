//! What the binary prints, and how it ends when its reader goes away: a closed
//! stdout (`wgc-sumo ... | head`) ends it quietly with exit code 0, no panic.

use std::path::PathBuf;
use std::process::{Command, Stdio};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"));
    c.current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    c
}

#[test]
fn a_closed_stdout_ends_quietly_with_exit_code_zero() {
    let mut child = bin()
        .args([
            "recommend",
            "nets/grid10.net.xml",
            "--from",
            "E5",
            "--drivers",
            "100",
            "--horizon",
            "120",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the wgc-sumo binary runs");
    // The reader is gone before the program has anything to say.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "nothing to say on stderr either: {err}");
}

#[test]
fn recommend_prints_the_path_as_text_and_as_json() {
    let o = bin()
        .args(["recommend", "nets/grid10.net.xml", "--from", "E5"])
        .args(["--drivers", "100", "--horizon", "120", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["from"], "E5");
    let n = v["path"].as_array().map_or(0, Vec::len);
    assert!((1..=8).contains(&n), "a path of 1 to 8 edges: {v}");
    let o = bin()
        .args(["recommend", "nets/grid10.net.xml", "--from", "E5"])
        .args(["--drivers", "100", "--horizon", "120"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with(&format!("path from E5 ({n} edges): ")),
        "{text}"
    );
    assert_eq!(text.lines().count(), 3, "{text}");
}
