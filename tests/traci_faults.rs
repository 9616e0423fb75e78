//! Faults on a real socket: a TraCI proxy on 127.0.0.1 sits between `wgc-sumo
//! run` and a real SUMO (the run's hidden `--traci-port`/`--traci-via` options put
//! it there) and, after a chosen number of SUMO's replies, truncates one, flips
//! bytes in one, stalls past the run's timeout, or closes the connection. Each
//! run must end within its timeout with an error that says what happened, keep
//! the events so far and an `aborted` summary, and leave no SUMO behind (its
//! process id, taken while it ran, is gone).

use std::io::{Read, Write};
use std::net::{Ipv4Addr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    /// Half of the reply, then the connection closes.
    Truncate,
    /// The reply's first bytes (the status of its first command) inverted.
    Flip,
    /// Nothing more is forwarded; the connection stays open.
    Stall,
    /// The connection closes between two replies.
    Close,
}

/// What the proxy saw.
struct Seen {
    /// SUMO's process id, read when the fault was injected.
    sumo_pid: Option<u32>,
    /// When the fault was injected.
    at: Option<Instant>,
    /// Replies forwarded before the fault.
    forwarded: usize,
}

/// A proxy for one connection: client <-> 127.0.0.1:`upstream`.
struct Proxy {
    addr: SocketAddr,
    done: mpsc::Receiver<Seen>,
    thread: JoinHandle<()>,
}

fn free_port() -> u16 {
    TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The process whose command line says `--remote-port PORT`.
fn pid_listening_on(port: u16) -> Option<u32> {
    let want = format!("--remote-port\0{port}\0");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
        String::from_utf8_lossy(&cmd).contains(&want).then_some(pid)
    })
}

/// Reads one TraCI message (length included) from `s`; `None` at EOF.
fn read_message(s: &mut TcpStream) -> Option<Vec<u8>> {
    let mut len = [0u8; 4];
    s.read_exact(&mut len).ok()?;
    let n = i32::from_be_bytes(len) as usize;
    let mut msg = len.to_vec();
    msg.resize(n.max(4), 0);
    s.read_exact(&mut msg[4..]).ok()?;
    Some(msg)
}

impl Proxy {
    /// Forwards everything, and injects `fault` into SUMO's reply number `after`
    /// (counted from 0: the handshake's two replies, the setup, then two a step).
    fn start(upstream: u16, after: usize, fault: Fault) -> Proxy {
        let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).unwrap();
        let addr = listener.local_addr().unwrap();
        let (tx, done) = mpsc::channel();
        let thread = std::thread::spawn(move || {
            let (mut client, _) = listener.accept().unwrap();
            // SUMO starts listening a moment after the run connects here.
            let started = Instant::now();
            let mut sumo = loop {
                match TcpStream::connect((Ipv4Addr::LOCALHOST, upstream)) {
                    Ok(s) => break s,
                    Err(_) if started.elapsed() < Duration::from_secs(60) => {
                        std::thread::sleep(Duration::from_millis(5))
                    }
                    Err(e) => panic!("SUMO never listened on {upstream}: {e}"),
                }
            };
            sumo.set_nodelay(true).unwrap();
            client.set_nodelay(true).unwrap();
            // Requests go straight through.
            let (mut c_in, mut s_out) = (client.try_clone().unwrap(), sumo.try_clone().unwrap());
            let up = std::thread::spawn(move || {
                let _ = std::io::copy(&mut c_in, &mut s_out);
                let _ = s_out.shutdown(Shutdown::Write);
            });
            let mut seen = Seen {
                sumo_pid: None,
                at: None,
                forwarded: 0,
            };
            while let Some(mut msg) = read_message(&mut sumo) {
                if seen.forwarded < after {
                    if client.write_all(&msg).is_err() {
                        break;
                    }
                    seen.forwarded += 1;
                    continue;
                }
                seen.sumo_pid = pid_listening_on(upstream);
                seen.at = Some(Instant::now());
                match fault {
                    Fault::Truncate => {
                        let _ = client.write_all(&msg[..msg.len() / 2]);
                        let _ = client.shutdown(Shutdown::Both);
                        let _ = sumo.shutdown(Shutdown::Both);
                    }
                    Fault::Flip => {
                        let end = 8.min(msg.len());
                        for b in &mut msg[4..end] {
                            *b ^= 0xff;
                        }
                        let _ = client.write_all(&msg);
                        // Whatever follows is forwarded until someone closes.
                        while let Some(m) = read_message(&mut sumo) {
                            if client.write_all(&m).is_err() {
                                break;
                            }
                        }
                    }
                    Fault::Stall => {
                        // Hold both ends open until the client gives up.
                        let mut probe = [0u8; 1];
                        let _ = client.set_read_timeout(Some(Duration::from_secs(120)));
                        let _ = client.peek(&mut probe);
                    }
                    Fault::Close => {
                        let _ = client.shutdown(Shutdown::Both);
                        let _ = sumo.shutdown(Shutdown::Both);
                    }
                }
                break;
            }
            let _ = client.shutdown(Shutdown::Both);
            let _ = sumo.shutdown(Shutdown::Both);
            let _ = up.join();
            let _ = tx.send(seen);
        });
        Proxy { addr, done, thread }
    }
}

fn write_sumocfg(dir: &Path) -> PathBuf {
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("nets/grid10.net.xml");
    let cfg = dir.join("g.sumocfg");
    std::fs::write(
        &cfg,
        format!(
            r#"<configuration><input><net-file value="{}"/></input></configuration>"#,
            net.display()
        ),
    )
    .unwrap();
    cfg
}

/// Runs WGC through a proxy injecting `fault` after `after` replies; checks
/// everything the issue asks of a faulty connection and returns the error text.
fn run_with(fault: Fault, after: usize) -> String {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_sumocfg(dir.path());
    let out = dir.path().join("out");
    let port = free_port();
    let proxy = Proxy::start(port, after, fault);
    let timeout = 3.0;
    let o = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
        .args(["run"])
        .arg(&cfg)
        .args([
            "--fleet",
            "30",
            "--end",
            "600",
            "--quiet",
            "--strategy",
            "wgc",
        ])
        .args(["--timeout", &timeout.to_string()])
        .args(["--traci-port", &port.to_string()])
        .args(["--traci-via", &proxy.addr.to_string()])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("the wgc-sumo binary runs");
    let ended = Instant::now();
    let seen = proxy
        .done
        .recv_timeout(Duration::from_secs(30))
        .expect("the proxy ends");
    proxy.thread.join().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{fault:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        seen.forwarded, after,
        "{fault:?}: the run stopped early: {err}"
    );
    let at = seen.at.expect("the fault was injected");
    let took = ended.duration_since(at);
    assert!(
        took < Duration::from_secs_f64(timeout + 3.0),
        "{fault:?}: the run took {took:?} after the fault, with a {timeout} s timeout"
    );
    // What was measured so far is kept.
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    assert!(
        events.lines().count() > 10,
        "{fault:?}: events.csv:\n{events}"
    );
    // Rows come a step at a time: the file ends with a whole row, and the rows
    // logged after the fault (each taxi's odometer at the end) reached it too.
    assert!(events.ends_with('\n'), "{fault:?}: a row cut short");
    let ends = events.lines().filter(|l| l.contains(",end,taxi")).count();
    assert!(
        ends > 0,
        "{fault:?}: no end rows after the fault:\n{events}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let status = summary["settings"]["extra"]["status"]
        .as_str()
        .unwrap_or("");
    assert!(status.starts_with("aborted at t = "), "{fault:?}: {status}");
    assert!(
        !status.starts_with("aborted at t = 0:"),
        "{fault:?}: {status}"
    );
    // SUMO was reaped: not even a zombie left.
    let pid = seen.sumo_pid.expect("SUMO was running at the fault");
    let gone = (0..50).any(|_| {
        let alive = Path::new(&format!("/proc/{pid}")).exists();
        if alive {
            std::thread::sleep(Duration::from_millis(20));
        }
        !alive
    });
    assert!(gone, "{fault:?}: SUMO (pid {pid}) outlived the run");
    eprintln!("{fault:?} after {after} replies, {took:?} to the error: {err}");
    err
}

// 40 replies: the handshake, the setup and about 18 steps into the run.
const AFTER: usize = 40;

#[test]
fn a_truncated_reply_ends_the_run_and_says_where() {
    let err = run_with(Fault::Truncate, AFTER);
    assert!(
        err.contains("closed from SUMO's side in the middle of a reply"),
        "{err}"
    );
    // SUMO quits when its side closes too; its own words say why.
    assert!(
        err.contains("peer shutdown") || err.contains("still running"),
        "{err}"
    );
}

#[test]
fn flipped_bytes_end_the_run_as_a_garbled_reply() {
    let err = run_with(Fault::Flip, AFTER);
    assert!(err.contains("garbled TraCI reply"), "{err}");
}

#[test]
fn a_stalled_connection_ends_the_run_at_the_timeout() {
    let err = run_with(Fault::Stall, AFTER);
    assert!(err.contains("SUMO did not answer within 3s"), "{err}");
}

#[test]
fn a_closed_connection_ends_the_run_and_says_so() {
    let err = run_with(Fault::Close, AFTER);
    assert!(
        err.contains("closed from SUMO's side between replies"),
        "{err}"
    );
}

#[test]
fn a_fault_in_the_handshake_ends_the_run_before_any_step() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_sumocfg(dir.path());
    let out = dir.path().join("out");
    let port = free_port();
    let proxy = Proxy::start(port, 0, Fault::Flip);
    let o = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"))
        .arg("run")
        .arg(&cfg)
        .args(["--fleet", "5", "--quiet", "--timeout", "3"])
        .args(["--traci-port", &port.to_string()])
        .args(["--traci-via", &proxy.addr.to_string()])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let seen = proxy.done.recv_timeout(Duration::from_secs(30)).unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("garbled TraCI reply"), "{err}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("aborted at t = 0"), "{summary}");
    let pid = seen.sumo_pid.unwrap();
    std::thread::sleep(Duration::from_millis(200));
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists(),
        "SUMO {pid} left behind"
    );
}
