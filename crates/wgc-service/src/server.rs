//! `wgc-sumo serve`: the network and scenario read, the state recovered, the
//! socket bound, then until SIGTERM or SIGINT: calls answered, forecasts
//! refreshed in the background (wall clock), the state saved every few seconds.
//!
//! Signals: SIGTERM and SIGINT stop the service gracefully (no new connection
//! is accepted, calls in flight finish within the grace period, the state is
//! saved) and it exits 0: stopping on request is a success, so that systemd or
//! a container runtime does not count it as a failure. SIGHUP re-reads the
//! token file (as daemons reload their configuration on a hangup), so tokens
//! can be rotated without a restart.

use std::sync::Arc;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::signal::unix::{signal, SignalKind};
use tracing::{error, info, warn};
use wgc_core::net::Network;

use crate::auth::Auth;
use crate::config::{ClockKind, ServeConfig, ServeError};
use crate::engine::{Engine, EngineOptions};
use crate::state::{unix_now, App, Clock};
use crate::store::{Identity, Store};

/// Logs to stderr, once per process (the binary's `serve` calls it first).
pub fn init_logging() {
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(false)
        .with_max_level(tracing::Level::INFO)
        .try_init();
}

/// Runs the service until a signal stops it.
pub fn serve(cfg: ServeConfig) -> Result<(), ServeError> {
    init_logging();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("wgc-service")
        .build()
        .map_err(|source| ServeError::Io {
            what: "the async runtime".into(),
            source,
        })?;
    rt.block_on(run(cfg))
}

/// A network's fingerprint: its edges' ids and lengths (FNV-1a), so that a
/// state directory is never read by a service of another network.
fn fingerprint(net: &Network) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for e in net.edges() {
        for b in
            e.id.bytes()
                .chain([0])
                .chain(e.length.to_bits().to_le_bytes())
        {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

fn setting(what: &str, message: impl Into<String>) -> ServeError {
    ServeError::Setting {
        what: what.into(),
        message: message.into(),
    }
}

/// Everything up to the socket: checked in an order that reports a mistake in
/// the command line before any slow work.
async fn run(cfg: ServeConfig) -> Result<(), ServeError> {
    let auth = match (&cfg.token_file, cfg.insecure_no_token) {
        (Some(_), true) => return Err(ServeError::TokenAndInsecure),
        (None, false) => return Err(ServeError::NoToken),
        (Some(f), false) => {
            let a = Auth::from_file(f)?;
            warn_if_readable(f);
            a
        }
        (None, true) => {
            warn!("--insecure-no-token: every call is accepted without a token");
            Auth::insecure()
        }
    };
    let l = cfg.limits;
    if l.max_in_flight == 0 {
        return Err(setting(
            "--max-in-flight",
            "0: at least one call must be let in",
        ));
    }
    if !(l.body_seconds.is_finite() && l.body_seconds > 0.0) {
        return Err(setting(
            "body timeout",
            "must be a positive number of seconds",
        ));
    }
    if cfg.save_every.is_zero() {
        return Err(setting("--save-every", "must be above zero"));
    }

    let started = std::time::Instant::now();
    let net = Network::load_for_taxis(&cfg.net).map_err(|source| ServeError::Network {
        path: cfg.net.clone(),
        source,
    })?;
    let net = Arc::new(net);
    let mut engine = Engine::new(
        Arc::clone(&net),
        &cfg.net,
        &cfg.scenario,
        EngineOptions {
            strategy: cfg.strategy,
            knowledge: cfg.knowledge,
            clock: cfg.clock.name().to_string(),
        },
    )?;
    engine.set_prediction_limit(cfg.keep_predictions);
    engine.set_forecast_limit(cfg.keep_forecasts);
    engine.set_stands_kept(cfg.stands == crate::StandsKept::Service);
    let network = cfg.net.display().to_string();

    let (store, epoch) = match &cfg.state {
        None => (None, unix_now()),
        Some(dir) => {
            let identity = Identity {
                format: 1,
                epoch_unix: unix_now(),
                clock: cfg.clock.name().into(),
                network: network.clone(),
                edges: net.num_edges(),
                fingerprint: fingerprint(&net),
            };
            let (store, got) = Store::open(dir, identity)?;
            let mut skipped = 0;
            if let Some(state) = got.state {
                let r = engine
                    .restore_state(state)
                    .map_err(|source| ServeError::Restore {
                        path: dir.clone(),
                        source,
                    })?;
                skipped += r.skipped;
                if r.recalibration_dropped {
                    warn!("the kept recalibration was made with other settings; it starts afresh");
                }
            }
            skipped += engine.restore(&got.entries);
            if got.torn > 0 {
                warn!(
                    "{}: {} torn line(s) at the end of the log ignored (a crash while writing; those calls were never answered)",
                    dir.display(),
                    got.torn
                );
            }
            if skipped > 0 {
                warn!("{skipped} kept request(s) name edges this network lacks; left out");
            }
            info!(
                "state {}: clock at {:.1} s, {} open request(s), {} log entries replayed",
                dir.display(),
                engine.clock(),
                engine.requests_open(),
                got.entries.len()
            );
            let epoch = store.identity().epoch_unix;
            (Some(Arc::new(store)), epoch)
        }
    };
    let clock = match cfg.clock {
        ClockKind::Wall => Clock::wall(epoch),
        ClockKind::External => Clock::external(),
    };
    let app = Arc::new(App::new(engine, clock, store, auth, cfg.limits, network));
    // Before the socket is announced, so that a signal right after is handled.
    let signalled = signals(Arc::clone(&app))?;

    let listener = TcpListener::bind(cfg.listen)
        .await
        .map_err(|source| ServeError::Bind {
            addr: cfg.listen,
            source,
        })?;
    let addr = listener.local_addr().map_err(|source| ServeError::Bind {
        addr: cfg.listen,
        source,
    })?;
    if !addr.ip().is_loopback() {
        warn!(
            "listening on {addr}, which is not a loopback address: other machines can call the service (keep the tokens secret, and put TLS in front of it)"
        );
    }
    let info = app.engine().info();
    info!(
        "{} edges, strategy {}, knowledge {}, clock {}, ready in {:.1} s",
        info.edges,
        info.strategy,
        info.knowledge,
        cfg.clock,
        started.elapsed().as_secs_f64()
    );
    info!("listening on http://{addr}");

    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut tasks = Vec::new();
    if cfg.clock == ClockKind::Wall {
        tasks.push(tokio::spawn(refresh(Arc::clone(&app), stop_rx.clone())));
    }
    if app.store.is_some() {
        tasks.push(tokio::spawn(saver(
            Arc::clone(&app),
            cfg.save_every,
            stop_rx.clone(),
        )));
    }
    let router = crate::http::app(Arc::clone(&app));
    let serve = axum::serve(listener, router).with_graceful_shutdown(async move {
        signalled.await;
        let _ = stop_tx.send(true);
    });
    let mut stopped = stop_rx.clone();
    let grace = cfg.shutdown_grace;
    let outcome = tokio::select! {
        r = serve => r.map_err(|source| ServeError::Io { what: "serving".into(), source }),
        () = async {
            // Stopping: calls in flight have the grace period to finish.
            let _ = stopped.wait_for(|s| *s).await;
            tokio::time::sleep(grace).await;
        } => {
            warn!("calls still in flight after {} s; stopping anyway", grace.as_secs_f64());
            Ok(())
        }
    };
    for t in tasks {
        let _ = t.await;
    }
    if app.store.is_some() {
        match app.save(true).await {
            Ok(_) => info!("state saved"),
            Err(e) => {
                error!("state not saved: {e}");
                return Err(e.into());
            }
        }
    }
    info!("stopped");
    outcome
}

/// Resolves on SIGTERM or SIGINT; SIGHUP re-reads the token file meanwhile.
fn signals(app: Arc<App>) -> Result<impl std::future::Future<Output = ()>, ServeError> {
    let install = |k: SignalKind, name: &str| {
        signal(k).map_err(|source| ServeError::Io {
            what: format!("the {name} handler"),
            source,
        })
    };
    let mut term = install(SignalKind::terminate(), "SIGTERM")?;
    let mut int = install(SignalKind::interrupt(), "SIGINT")?;
    let mut hup = install(SignalKind::hangup(), "SIGHUP")?;
    Ok(async move {
        loop {
            tokio::select! {
                _ = term.recv() => { info!("SIGTERM: stopping"); break; }
                _ = int.recv() => { info!("SIGINT: stopping"); break; }
                _ = hup.recv() => {
                    if app.auth.is_insecure() {
                        info!("SIGHUP: no token file to read (--insecure-no-token)");
                    } else {
                        match app.auth.reload() {
                            Ok(n) => info!("SIGHUP: token file read again, {n} token(s)"),
                            Err(e) => warn!("SIGHUP: {e}; the tokens in use are kept"),
                        }
                    }
                }
            }
        }
    })
}

/// Under the wall clock: a forecast whenever one is due, computed off the
/// engine's lock, so that recommendations never wait for it.
async fn refresh(app: Arc<App>, mut stop: tokio::sync::watch::Receiver<bool>) {
    loop {
        let now = app.clock.wall_now();
        let (due, next) = {
            let e = app.engine();
            (e.forecast_due(now), e.next_forecast_due())
        };
        let mut wait = Duration::from_millis(200);
        if due {
            match app.forecast(None).await {
                Some(m) if m.made => {
                    wait = Duration::from_secs_f64(
                        (m.next_due - app.clock.wall_now()).clamp(0.01, 1.0),
                    );
                }
                // A failed first forecast is due again at once: wait a second.
                _ => wait = Duration::from_secs(1),
            }
        } else if let Some(n) = next {
            wait = Duration::from_secs_f64((n - now).clamp(0.01, 1.0));
        }
        tokio::select! {
            () = tokio::time::sleep(wait) => {}
            _ = stop.wait_for(|s| *s) => return,
        }
    }
}

/// With `--state`: a snapshot every `every`, when anything changed.
async fn saver(app: Arc<App>, every: Duration, mut stop: tokio::sync::watch::Receiver<bool>) {
    loop {
        tokio::select! {
            () = tokio::time::sleep(every) => {}
            _ = stop.wait_for(|s| *s) => return,
        }
        if let Err(e) = app.save(false).await {
            error!(
                "state not saved: {e}; trying again in {} s",
                every.as_secs_f64()
            );
        }
    }
}

#[cfg(unix)]
fn warn_if_readable(path: &std::path::Path) {
    use std::os::unix::fs::PermissionsExt;
    if let Ok(m) = std::fs::metadata(path) {
        if m.permissions().mode() & 0o077 != 0 {
            warn!(
                "token file {} can be read by other users (chmod 600 it)",
                path.display()
            );
        }
    }
}

#[cfg(not(unix))]
fn warn_if_readable(_: &std::path::Path) {}
