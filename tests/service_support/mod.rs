//! The real `wgc-sumo serve` binary, started on a free loopback port (the
//! service binds port 0 and names the port it got in its log), and a small
//! HTTP/1.1 client over a plain socket: tests see exactly the bytes the service
//! sends, and can send what no well-behaved client library would (a body
//! that never finishes, a wrong length).
#![allow(dead_code)]

#[path = "../signal_support/mod.rs"]
mod signal_support;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub const TOKEN: &str = "test-token-5f2c9a";

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn grid10() -> PathBuf {
    root().join("nets/grid10.net.xml")
}

pub fn ingolstadt() -> PathBuf {
    root().join("nets/ingolstadt/ingolstadt_taxi.net.xml.gz")
}

/// A running service; killed when dropped.
pub struct Server {
    child: Option<Child>,
    pub addr: SocketAddr,
    pub dir: tempfile::TempDir,
    log: Arc<Mutex<Vec<String>>>,
}

/// A file of one accepted token in `dir`.
pub fn token_file(dir: &Path) -> PathBuf {
    let f = dir.join("tokens");
    std::fs::write(&f, format!("# the tests' token\n{TOKEN}\n")).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
    f
}

impl Server {
    /// `wgc-sumo serve NET --listen 127.0.0.1:0 --token-file F ARGS...`.
    pub fn start(net: &Path, args: &[&str]) -> Server {
        let dir = tempfile::tempdir().unwrap();
        let tokens = token_file(dir.path());
        let mut all: Vec<String> = vec![
            "serve".into(),
            net.display().to_string(),
            "--listen".into(),
            "127.0.0.1:0".into(),
            "--token-file".into(),
            tokens.display().to_string(),
        ];
        all.extend(args.iter().map(|s| s.to_string()));
        Server::spawn(dir, &all)
    }

    /// `wgc-sumo` with exactly `args` (the caller names the port 0 listen).
    pub fn spawn(dir: tempfile::TempDir, args: &[String]) -> Server {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_wgc-sumo"));
        cmd.args(args)
            .current_dir(root())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        signal_support::default_stop_signals(&mut cmd);
        let mut child = cmd.spawn().expect("the wgc-sumo binary starts");
        let stderr = child.stderr.take().unwrap();
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        {
            let log = Arc::clone(&log);
            std::thread::spawn(move || {
                let mut tx = Some(tx);
                for line in BufReader::new(stderr).lines() {
                    let Ok(line) = line else { break };
                    if let Some(at) = line.find("listening on http://") {
                        let addr: SocketAddr = line[at + 20..].trim().parse().unwrap();
                        if let Some(tx) = tx.take() {
                            let _ = tx.send(addr);
                        }
                    }
                    log.lock().unwrap().push(line);
                }
            });
        }
        let addr = match rx.recv_timeout(Duration::from_secs(120)) {
            Ok(a) => a,
            Err(_) => {
                let _ = child.kill();
                let status = child.wait().unwrap();
                std::thread::sleep(Duration::from_millis(200));
                panic!(
                    "wgc-sumo {} did not start listening ({status}):\n{}",
                    args.join(" "),
                    log.lock().unwrap().join("\n")
                );
            }
        };
        Server {
            child: Some(child),
            addr,
            dir,
            log,
        }
    }

    pub fn log(&self) -> String {
        self.log.lock().unwrap().join("\n")
    }

    pub fn pid(&self) -> i32 {
        self.child.as_ref().unwrap().id() as i32
    }

    pub fn signal(&self, sig: i32) {
        // SAFETY: a signal to our own child process.
        assert_eq!(unsafe { libc::kill(self.pid(), sig) }, 0);
    }

    /// Waits for the process to end (at most `limit`).
    pub fn wait(&mut self, limit: Duration) -> ExitStatus {
        let child = self.child.as_mut().unwrap();
        let until = Instant::now() + limit;
        loop {
            if let Some(s) = child.try_wait().unwrap() {
                self.child = None;
                // The log thread reads what is left.
                std::thread::sleep(Duration::from_millis(100));
                return s;
            }
            if Instant::now() > until {
                let _ = child.kill();
                panic!("the service did not stop within {limit:?}:\n{}", self.log());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// SIGKILL, and wait for it: nothing is saved on the way out.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            c.kill().unwrap();
            c.wait().unwrap();
        }
    }

    /// A call with the token; `body` as JSON.
    pub fn call(&self, method: &str, path: &str, body: Option<&str>) -> Resp {
        let auth = format!("Bearer {TOKEN}");
        let mut headers = vec![("Authorization", auth.as_str())];
        if body.is_some() {
            headers.push(("Content-Type", "application/json"));
        }
        self.request(method, path, &headers, body.map(str::as_bytes))
    }

    /// A call with the token that must answer 200; its JSON.
    pub fn ok(&self, method: &str, path: &str, body: &serde_json::Value) -> serde_json::Value {
        let text = body.to_string();
        let b = if method == "GET" {
            None
        } else {
            Some(text.as_str())
        };
        let r = self.call(method, path, b);
        assert_eq!(r.status, 200, "{method} {path} {text}: {}", r.text());
        r.json()
    }

    pub fn request(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<&[u8]>,
    ) -> Resp {
        let mut req = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n",
            self.addr
        );
        for (k, v) in headers {
            req.push_str(&format!("{k}: {v}\r\n"));
        }
        let body = body.unwrap_or(b"");
        if !body.is_empty() || method == "POST" || method == "PUT" {
            req.push_str(&format!("Content-Length: {}\r\n", body.len()));
        }
        req.push_str("\r\n");
        let mut bytes = req.into_bytes();
        bytes.extend_from_slice(body);
        self.raw(&bytes)
    }

    /// Sends `bytes` as they are and reads the answer to the end.
    pub fn raw(&self, bytes: &[u8]) -> Resp {
        let mut s = self.connect();
        s.write_all(bytes).unwrap();
        read_response(&mut s)
    }

    pub fn connect(&self) -> TcpStream {
        let s = TcpStream::connect(self.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
        s
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[derive(Debug, Clone)]
pub struct Resp {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Resp {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }
}

/// One HTTP/1.1 response, read to the end of the connection (`Connection:
/// close`); a chunked body is decoded.
pub fn read_response(s: &mut TcpStream) -> Resp {
    let mut all = Vec::new();
    s.read_to_end(&mut all).unwrap();
    parse_response(&all)
}

pub fn parse_response(all: &[u8]) -> Resp {
    let end = all
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .unwrap_or_else(|| panic!("no header end in {:?}", String::from_utf8_lossy(all)));
    let head = String::from_utf8_lossy(&all[..end]).into_owned();
    let mut lines = head.split("\r\n");
    let status: u16 = lines
        .next()
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let mut body = all[end + 4..].to_vec();
    let chunked = headers
        .iter()
        .any(|(k, v)| k.eq_ignore_ascii_case("transfer-encoding") && v.contains("chunked"));
    if chunked {
        let mut out = Vec::new();
        let mut rest = &body[..];
        loop {
            let nl = rest.windows(2).position(|w| w == b"\r\n").unwrap();
            let n = usize::from_str_radix(std::str::from_utf8(&rest[..nl]).unwrap().trim(), 16)
                .unwrap();
            if n == 0 {
                break;
            }
            out.extend_from_slice(&rest[nl + 2..nl + 2 + n]);
            rest = &rest[nl + 4 + n..];
        }
        body = out;
    }
    Resp {
        status,
        headers,
        body,
    }
}

/// Every route the service documents, with its method: read from the served
/// OpenAPI document, so that a route added later is checked too.
pub fn documented_routes(s: &Server) -> Vec<(String, String)> {
    let doc = s.call("GET", "/openapi.json", None).json();
    let mut out = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in item.as_object().unwrap().keys() {
            out.push((method.to_uppercase(), path.clone()));
        }
    }
    out.sort();
    out
}
