//! The TraCI connection: a TCP socket to SUMO (a child this client started, or one
//! already running), the handshake, and one round trip per [`Batch`].

use std::io::{ErrorKind, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::time::{Duration, Instant};

use super::batch::{Batch, FromReply, Handle, Replies};
use super::constants::TRACI_VERSION;
use super::error::TraciError;
use super::process::SumoProcess;
use super::wire::{self, Version, WireError};
use crate::backend::SumoConfig;

/// A TraCI client.
#[derive(Debug)]
pub struct Client {
    stream: TcpStream,
    /// Declared after `stream` so the socket closes before the child is killed.
    child: Option<SumoProcess>,
    read_timeout: Duration,
    recv: Vec<u8>,
    scratch: Batch,
    version: Version,
    closed: bool,
}

/// A port nobody listens on now: bind port 0 on loopback, read it, let it go.
fn free_loopback_port() -> Result<u16, TraciError> {
    let l = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(|source| TraciError::Io {
        context: "finding a free port",
        source,
    })?;
    l.local_addr()
        .map(|a| a.port())
        .map_err(|source| TraciError::Io {
            context: "finding a free port",
            source,
        })
}

impl Client {
    /// Starts SUMO headless with `cfg` on a free loopback port, connects and
    /// checks the API version.
    pub fn launch(cfg: &SumoConfig) -> Result<Client, TraciError> {
        let located = cfg.locate_sumo()?;
        let port = free_loopback_port()?;
        let mut args = cfg.args();
        args.push("--remote-port".into());
        args.push(port.to_string().into());
        let mut child = SumoProcess::spawn(&located, &args)?;
        let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
        let started = Instant::now();
        let stream = loop {
            match TcpStream::connect_timeout(&addr, Duration::from_millis(500)) {
                Ok(s) => break s,
                Err(_) => {
                    if let Some(exit) = child.wait_exit(Duration::ZERO) {
                        return Err(TraciError::ExitedAtStart {
                            exit,
                            stderr_tail: child.stderr_tail(),
                        });
                    }
                    if started.elapsed() >= cfg.start_timeout {
                        return Err(TraciError::ConnectTimeout {
                            port,
                            waited: cfg.start_timeout,
                            stderr_tail: child.stderr_tail(),
                        });
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        };
        Client::handshake(stream, Some(child), cfg.read_timeout)
    }

    /// Connects to a SUMO already listening at `addr` (started with
    /// `--remote-port`).
    pub fn connect(addr: SocketAddr, read_timeout: Duration) -> Result<Client, TraciError> {
        let stream = TcpStream::connect(addr).map_err(|source| TraciError::Io {
            context: "connecting",
            source,
        })?;
        Client::handshake(stream, None, read_timeout)
    }

    fn handshake(
        stream: TcpStream,
        child: Option<SumoProcess>,
        read_timeout: Duration,
    ) -> Result<Client, TraciError> {
        let io = |source| TraciError::Io {
            context: "configuring the socket",
            source,
        };
        // Commands are small and each waits for its reply: Nagle would add delay.
        stream.set_nodelay(true).map_err(io)?;
        stream.set_read_timeout(Some(read_timeout)).map_err(io)?;
        let mut client = Client {
            stream,
            child,
            read_timeout,
            recv: Vec::with_capacity(64 * 1024),
            scratch: Batch::new(),
            version: Version {
                api: 0,
                software: String::new(),
            },
            closed: false,
        };
        let v = client.one(|b| b.get_version())?;
        if v.api != TRACI_VERSION {
            return Err(TraciError::Version {
                expected: TRACI_VERSION,
                got: v.api,
                software: v.software,
            });
        }
        client.version = v;
        client.one(|b| b.set_order(1))?;
        Ok(client)
    }

    /// SUMO's answer to getVersion.
    pub fn version(&self) -> &Version {
        &self.version
    }

    /// The SUMO child's process id, when this client started it.
    pub fn child_pid(&self) -> Option<u32> {
        self.child.as_ref().map(SumoProcess::pid)
    }

    /// Sends `batch` as one message and reads the one reply.
    pub fn execute(&mut self, batch: &mut Batch) -> Result<Replies, TraciError> {
        let mut out = self.execute_pipelined(&mut [batch])?;
        out.pop()
            .ok_or_else(|| TraciError::protocol("one reply", "none"))
    }

    /// Sends several messages at once and then reads their replies, in order.
    /// SUMO handles messages one after the other, so a second message waits in
    /// its socket while the first (say, a step) runs, and SUMO goes straight on to
    /// it: one hand-over between the processes instead of one per message, which
    /// matters most on a busy machine. A later batch cannot depend on an earlier
    /// one's reply.
    pub fn execute_pipelined(
        &mut self,
        batches: &mut [&mut Batch],
    ) -> Result<Vec<Replies>, TraciError> {
        if self.closed {
            return Err(TraciError::Closed);
        }
        for batch in batches.iter_mut().filter(|b| !b.is_empty()) {
            let msg = batch.finish();
            if let Err(source) = self.stream.write_all(msg) {
                return Err(self.dead_or(TraciError::Io {
                    context: "sending",
                    source,
                }));
            }
        }
        let mut out = Vec::with_capacity(batches.len());
        for batch in batches.iter() {
            if batch.is_empty() {
                out.push(batch.decode(&[])?);
                continue;
            }
            let len = self.read_message()?;
            let replies = batch.decode(&self.recv[4..len]);
            self.recv.drain(..len);
            match replies {
                Ok(r) => out.push(r),
                Err(e) => {
                    // A garbled reply leaves client and SUMO out of step for good.
                    self.closed = true;
                    return Err(e);
                }
            }
        }
        Ok(out)
    }

    /// Runs a one-command batch built by `f` and returns its result.
    pub fn one<T: FromReply>(
        &mut self,
        f: impl FnOnce(&mut Batch) -> Handle<T>,
    ) -> Result<T, TraciError> {
        let mut batch = std::mem::take(&mut self.scratch);
        batch.clear();
        let h = f(&mut batch);
        let result = self.execute(&mut batch).and_then(|mut r| r.take(h));
        self.scratch = batch;
        result
    }

    /// Reads until `recv` holds a whole message; returns its length.
    fn read_message(&mut self) -> Result<usize, TraciError> {
        let mut chunk = [0u8; 64 * 1024];
        loop {
            match wire::split_message(&self.recv) {
                Ok((_, used)) => return Ok(used),
                Err(WireError::Incomplete { .. }) => {}
                Err(e) => {
                    // Not TraCI: nothing after it can be read in step either.
                    self.closed = true;
                    return Err(TraciError::wire("a message length", e));
                }
            }
            match self.stream.read(&mut chunk) {
                Ok(0) => {
                    self.closed = true;
                    let e = TraciError::Io {
                        context: "reading",
                        source: std::io::Error::new(
                            ErrorKind::UnexpectedEof,
                            "SUMO closed the connection",
                        ),
                    };
                    return Err(self.dead_or(e));
                }
                Ok(n) => self.recv.extend_from_slice(&chunk[..n]),
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    self.closed = true;
                    let stderr_tail = self.stderr_tail();
                    let timeout = TraciError::Timeout {
                        after: self.read_timeout,
                        stderr_tail,
                    };
                    return Err(self.dead_or(timeout));
                }
                Err(source) => {
                    self.closed = true;
                    return Err(self.dead_or(TraciError::Io {
                        context: "reading",
                        source,
                    }));
                }
            }
        }
    }

    /// `SumoDied` with SUMO's stderr if the child has ended, else `other`.
    fn dead_or(&mut self, other: TraciError) -> TraciError {
        self.closed = true;
        match self.child.as_mut() {
            Some(child) => match child.wait_exit(Duration::from_millis(500)) {
                Some(exit) => TraciError::SumoDied {
                    exit,
                    stderr_tail: child.stderr_tail(),
                },
                None => other,
            },
            None => other,
        }
    }

    /// The kept end of the SUMO child's stderr (empty when not started here).
    pub fn stderr_tail(&self) -> String {
        self.child
            .as_ref()
            .map(SumoProcess::stderr_tail)
            .unwrap_or_default()
    }

    /// Sends close and waits briefly for the child to finish writing its outputs
    /// (tripinfo); the child is killed on drop if it does not.
    pub fn close(mut self) -> Result<(), TraciError> {
        let result = self.one(|b| b.close());
        self.closed = true;
        if let Some(child) = self.child.as_mut() {
            child.wait_exit(Duration::from_secs(10));
        }
        result
    }
}
