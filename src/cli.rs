//! Arguments -> configuration -> the library. `anyhow` lives here and in `main`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};

use wgc_sumo::backend::Backend;
use wgc_sumo::cosim::{self, RunConfig, RunReport};
use wgc_sumo::demand::scenario::{Knowledge, Search, STRATEGIES};
use wgc_sumo::demand::{Demand, Scenario};
use wgc_sumo::metrics::Spread;
use wgc_sumo::net::Network;
use wgc_sumo::offline::{self, Offline, SearchSpec};
use wgc_sumo::path::Start;
use wgc_sumo::plot::{EdgeMap, LineChart, MapLayer, Series};
use wgc_sumo::sweep;

#[derive(Parser, Debug)]
#[command(
    name = "wgc-sumo",
    version,
    about = "Wise Goose Chase cruising for idle ride-hailing taxis, co-simulated with Eclipse SUMO"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Co-simulate one strategy on a SUMO network: `wgc-sumo run nets/grid10.sumocfg`.
    Run(RunArgs),
    /// The best cruising path from a junction, by the WGC forecast (no SUMO).
    Recommend(RecommendArgs),
    /// Write the WGC forecast's trajectories (CSV) and two pictures (SVG).
    Forecast(ForecastArgs),
    /// Every strategy at one fleet size on the same demand per seed, with 95% CIs.
    Compare(CompareArgs),
    /// The paper's Table I protocol: strategies x fleet sizes x seeds, in parallel.
    Sweep(SweepArgs),
    /// Run one run spec (JSON, as a sweep writes them) and write its result.json.
    RunSpec(RunSpecArgs),
}

#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML). Default: the sumocfg's companion `<stem>.wgc.toml`, if
    /// any, else the built-in default.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario instead of a file: `default` or `paper`.
    #[arg(long, conflicts_with = "scenario")]
    pub preset: Option<String>,
    /// Seed for every random draw.
    #[arg(long)]
    pub seed: Option<u64>,
    /// What the strategies know of the arrival rates: oracle, learned or history
    /// (`[demand] knowledge`).
    #[arg(long)]
    pub knowledge: Option<Knowledge>,
    /// Background vehicles per hour added by the run (`[background]
    /// vehicles_per_hour`; 0 for none).
    #[arg(long)]
    pub background: Option<f64>,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The SUMO configuration naming the network.
    pub sumocfg: PathBuf,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Number of taxis.
    #[arg(long)]
    pub fleet: Option<usize>,
    /// wgc, random, greedy, hotspot, or sumo (SUMO's own dispatch).
    #[arg(long)]
    pub strategy: Option<String>,
    /// Simulated seconds.
    #[arg(long)]
    pub end: Option<f64>,
    /// Output directory. Default: out/<stem>-<strategy>-n<fleet>-s<seed>.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With `--strategy sumo`: SUMO's dispatch algorithm (default greedy).
    #[arg(long)]
    pub sumo_dispatch: Option<String>,
    /// With `--strategy sumo`: seconds between SUMO's dispatches (default 60).
    #[arg(long)]
    pub sumo_dispatch_period: Option<f64>,
    /// With `--strategy sumo`: SUMO's idle algorithm (default stop).
    #[arg(long)]
    pub sumo_idle: Option<String>,
    /// The sumo binary (else WGC_SUMO_BIN, SUMO_HOME, the project's .venv, PATH).
    #[arg(long)]
    pub sumo_bin: Option<PathBuf>,
    /// Seconds SUMO may take to answer one step before it counts as hung (default
    /// 60, or 3600 with `--strategy sumo`: SUMO's own dispatcher can spend minutes
    /// in one dispatch step with thousands of taxis).
    #[arg(long)]
    pub timeout: Option<f64>,
    /// traci (SUMO as a child process) or libsumo (in this process; needs a build
    /// with `--features libsumo`).
    #[arg(long, default_value_t = Backend::Traci)]
    pub backend: Backend,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug, Clone)]
pub struct ForecastInputs {
    /// A SUMO network (.net.xml or .net.xml.gz) or a .sumocfg naming one.
    pub net: PathBuf,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Idle drivers at t = 0, spread over junctions by multinomial sampling.
    #[arg(long, default_value_t = 1000)]
    pub drivers: usize,
    /// Forecast horizon T, seconds.
    #[arg(long, default_value_t = 600.0)]
    pub horizon: f64,
    /// Euler step dt, seconds (forward Euler needs dt (mu + 1) <= 1).
    #[arg(long, default_value_t = 0.9)]
    pub dt: f64,
}

#[derive(Args, Debug)]
pub struct RecommendArgs {
    #[command(flatten)]
    pub inputs: ForecastInputs,
    /// The junction the driver is at (SUMO junction id).
    #[arg(long)]
    pub from: String,
    /// Maximum path length L, edges.
    #[arg(long, default_value_t = 8)]
    pub depth: usize,
    /// Beam search of width K (the default, K = 16).
    #[arg(long, conflicts_with = "exhaustive")]
    pub beam: Option<usize>,
    /// Exhaustive search over all simple paths of up to L edges.
    #[arg(long)]
    pub exhaustive: bool,
    /// Let every prefix compete, as the paper's Algorithm 1 (favours one-edge paths).
    #[arg(long)]
    pub all_prefixes: bool,
    /// Add the expected time after the path's end (the paper stops at the end).
    #[arg(long)]
    pub tail: bool,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ForecastArgs {
    #[command(flatten)]
    pub inputs: ForecastInputs,
    /// The CSV of aggregate trajectories; per-edge ones go beside it (`-edges.csv`).
    #[arg(long, default_value = "forecast.csv")]
    pub out: PathBuf,
    /// Seconds between rows of the per-edge CSV.
    #[arg(long, default_value_t = 10.0)]
    pub every: f64,
    /// Time of the map picture, seconds (default: half the horizon).
    #[arg(long)]
    pub map_time: Option<f64>,
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Recommend(a) => recommend_cmd(a),
        Command::Forecast(a) => forecast_cmd(a),
        Command::Compare(a) => compare_cmd(a),
        Command::Sweep(a) => sweep_cmd(a),
        Command::RunSpec(a) => run_spec_cmd(a),
    }
}

/// The scenario: `--preset`, `--scenario`, the companion file, or the default.
fn load_scenario(args: &ScenarioArgs, companion: Option<&Path>) -> Result<Scenario> {
    let mut s = if let Some(p) = &args.preset {
        Scenario::preset(p)?
    } else if let Some(path) = &args.scenario {
        Scenario::load(path)?
    } else if let Some(c) = companion.filter(|c| c.exists()) {
        Scenario::load(c)?
    } else {
        Scenario::default()
    };
    if let Some(seed) = args.seed {
        s.run.seed = seed;
    }
    if let Some(k) = args.knowledge {
        s.demand.knowledge = k;
    }
    if let Some(b) = args.background {
        s.background.vehicles_per_hour = b;
    }
    s.validate()?;
    Ok(s)
}

fn run_cmd(a: RunArgs) -> Result<()> {
    let cfg_file = cosim::sumocfg::SumoCfg::read(&a.sumocfg)?;
    let mut s = load_scenario(&a.scenario, Some(&cfg_file.companion_scenario()))?;
    if let Some(f) = a.fleet {
        s.fleet.size = f;
    }
    if let Some(e) = a.end {
        s.run.end = e;
    }
    if let Some(d) = a.sumo_dispatch {
        s.sumo.dispatch_algorithm = d;
    }
    if let Some(p) = a.sumo_dispatch_period {
        s.sumo.dispatch_period = p;
    }
    if let Some(i) = a.sumo_idle {
        s.sumo.idle_algorithm = i;
    }
    let strategy = a.strategy.unwrap_or_else(|| s.strategy.name.clone());
    if !STRATEGIES.contains(&strategy.as_str()) {
        bail!(
            "unknown strategy {strategy:?}; choose one of {}",
            STRATEGIES.join(", ")
        );
    }
    s.validate()?;
    let stem = a
        .sumocfg
        .file_stem()
        .and_then(|x| x.to_str())
        .unwrap_or("run")
        .to_string();
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("out").join(format!(
            "{stem}-{strategy}-n{}-s{}",
            s.fleet.size, s.run.seed
        ))
    });
    let timeout = a
        .timeout
        .unwrap_or(if strategy == "sumo" { 3600.0 } else { 60.0 });
    if !(timeout.is_finite() && timeout > 0.0) {
        bail!("--timeout must be a positive number of seconds, not {timeout}");
    }
    if a.backend == Backend::Libsumo && !wgc_sumo::libsumo::AVAILABLE {
        return Err(wgc_sumo::libsumo::LibsumoError::NotBuilt.into());
    }
    let cfg = RunConfig {
        sumocfg: a.sumocfg.clone(),
        scenario: s,
        strategy,
        out_dir: out.clone(),
        sumo_bin: a.sumo_bin,
        progress: !a.quiet,
        read_timeout: Duration::from_secs_f64(timeout),
        backend: a.backend,
    };
    let report = cosim::run(&cfg).with_context(|| {
        format!(
            "run of {} failed; what was measured so far is in {}",
            a.sumocfg.display(),
            out.display()
        )
    })?;
    if a.json {
        println!("{}", report.summary.to_json());
    } else {
        print_report(&report);
    }
    Ok(())
}

fn secs(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.1}"))
}

fn spread_row(name: &str, s: &Spread) -> String {
    format!(
        "  {name:<28} {:>8} {:>8} {:>8} {:>8}   (n = {})",
        secs(s.mean),
        secs(s.p50),
        secs(s.p95),
        secs(s.worst),
        s.count
    )
}

fn print_report(r: &RunReport) {
    let s = &r.summary;
    let st = &s.settings;
    println!(
        "wgc-sumo run: strategy {}, {} taxis, seed {}, {} s simulated in {:.1} s",
        st.strategy, st.fleet, st.seed, st.end, r.wall_seconds
    );
    if st.strategy == "sumo" {
        println!(
            "  SUMO dispatch: {} every {} s, idle taxis: {}",
            st.sumo_dispatch, st.sumo_dispatch_period, st.sumo_idle
        );
    }
    for (key, label) in [
        ("demand", "requests from"),
        ("demand.knowledge", "rates known"),
        ("background", "background"),
        ("sumocfg.route_files", "sumocfg routes"),
        ("sumocfg.overridden", "sumocfg options overridden"),
    ] {
        if let Some(v) = st.extra.get(key) {
            println!("  {label}: {v}");
        }
    }
    println!(
        "  {:<28} {:>8} {:>8} {:>8} {:>8}",
        "seconds", "mean", "p50", "p95", "worst"
    );
    println!(
        "{}",
        spread_row("driver time to allocation", &s.drivers.time_to_allocation)
    );
    println!(
        "{}",
        spread_row("  still idle at the end", &s.drivers.censored)
    );
    println!(
        "{}",
        spread_row("passenger wait (to pickup)", &s.passengers.wait)
    );
    let p = &s.passengers;
    println!(
        "  requests {}: served {} ({} delivered), abandoned {}, still waiting {}",
        p.requests, p.served, p.delivered, p.abandoned, p.still_waiting
    );
    println!(
        "  empty km per served trip: {}   (empty {:.1} km of {:.1} km driven)",
        s.distance
            .empty_km_per_served
            .map_or("-".into(), |v| format!("{v:.2}")),
        s.distance.empty_km,
        s.distance.total_km
    );
    if let Some(c) = &r.strategy_cost {
        println!(
            "  WGC: {} forecasts ({:.1} ms each), {} path queries ({:.2} ms each)",
            c.forecasts,
            1e3 * c.forecast_seconds / c.forecasts.max(1) as f64,
            c.queries,
            1e3 * c.query_seconds / c.queries.max(1) as f64
        );
    }
    if let Some(c) = &r.crosscheck {
        // SUMO's ride `depart` is when the taxi pulls away with the passenger, which
        // in traffic can be a minute after boarding: only who and how many must agree.
        let ok = if c.agrees(f64::INFINITY) {
            "agrees"
        } else {
            "DISAGREES"
        };
        println!(
            "  tripinfo cross-check: {ok} (served: events {}, tripinfo {}; rides depart up to {} s after pickup)",
            c.served_events,
            c.served_tripinfo,
            c.max_pickup_time_diff.map_or("-".into(), |d| format!("{d:.0}"))
        );
    }
    let f = &r.files;
    println!("  outputs in {}:", f.dir.display());
    for p in [
        &f.events,
        &f.summary,
        &f.tripinfo,
        &f.timeline_svg,
        &f.routes.replay,
    ] {
        println!("    {}", p.display());
    }
}

/// A network, from a .net.xml(.gz) or from the net-file of a .sumocfg.
fn load_net(path: &Path) -> Result<(Network, PathBuf)> {
    let net_file = if path.extension().is_some_and(|e| e == "sumocfg") {
        cosim::sumocfg::SumoCfg::read(path)?.net_file
    } else {
        path.to_path_buf()
    };
    let net = Network::load_for_taxis(&net_file)?;
    Ok((net, net_file))
}

fn offline_forecast(i: &ForecastInputs) -> Result<(Network, Scenario, Offline)> {
    let (net, net_file) = load_net(&i.net)?;
    let companion = net_file
        .to_str()
        .and_then(|s| s.strip_suffix(".net.xml"))
        .map(|s| PathBuf::from(format!("{s}.wgc.toml")));
    let s = load_scenario(&i.scenario, companion.as_deref())?;
    let demand = Demand::resolve(&s, &net, &net_file.display().to_string())?;
    let off = Offline::run(&net, &s, &demand, i.drivers, i.horizon, i.dt)?;
    Ok((net, s, off))
}

fn recommend_cmd(a: RecommendArgs) -> Result<()> {
    let (net, s, off) = offline_forecast(&a.inputs)?;
    let from = net.node_by_id(&a.from)?;
    let w = &s.strategy.wgc;
    let spec = SearchSpec {
        depth: a.depth,
        search: if a.exhaustive {
            Search::Exhaustive
        } else {
            Search::Beam(a.beam.unwrap_or(16))
        },
        epsilon: w.epsilon,
        tail: a.tail,
        all_prefixes: a.all_prefixes,
        hazard: w.hazard,
    };
    let (rec, secs) = offline::recommend(
        &net,
        off.forecast(),
        Start::Node(from),
        &spec,
        a.inputs.horizon,
    )?;
    let ids: Vec<&str> = rec.edges.iter().map(|e| net.edge(*e).id.as_str()).collect();
    let search = match spec.search {
        Search::Exhaustive => "exhaustive".to_string(),
        Search::Beam(k) => format!("beam {k}"),
    };
    if a.json {
        let v = serde_json::json!({
            "from": a.from, "path": ids, "expected_time_to_allocation": rec.expected_time,
            "survival_at_end": rec.survival, "search": search, "depth": a.depth,
            "paths_compared": rec.candidates, "prefixes_evaluated": rec.evaluated,
            "query_ms": secs * 1e3, "forecast_ms": off.seconds * 1e3,
        });
        println!("{v}");
    } else {
        println!(
            "path from {} ({} edges): {}",
            a.from,
            ids.len(),
            ids.join(" ")
        );
        println!(
            "E[T_alloc] = {:.2} s, survival at the path's end {:.3}",
            rec.expected_time, rec.survival
        );
        println!(
            "{search}, L = {}: {} paths compared, query {:.3} ms (forecast {:.2} ms)",
            a.depth,
            rec.candidates,
            secs * 1e3,
            off.seconds * 1e3
        );
    }
    Ok(())
}

fn forecast_cmd(a: ForecastArgs) -> Result<()> {
    let (net, _s, off) = offline_forecast(&a.inputs)?;
    let f = off.forecast();
    let write = |p: &Path, text: String| -> Result<()> {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))
    };
    let mut csv =
        String::from("time,occupied,idle_on_edges,idle_at_nodes,total,waiting_passengers\n");
    for k in 0..=f.steps() {
        let waiting: f64 = f.q(k).iter().sum();
        csv.push_str(&format!(
            "{},{:.6},{:.6},{:.6},{:.6},{:.6}\n",
            f.time(k),
            f.occupied()[k],
            f.idle_on_edges()[k],
            f.idle_at_nodes()[k],
            f.total(k),
            waiting
        ));
    }
    write(&a.out, csv)?;
    let stem = a.out.with_extension("");
    let side = |suffix: &str| PathBuf::from(format!("{}{suffix}", stem.display()));
    let every = ((a.every / f.dt()).round() as usize).max(1);
    let mut edges = String::from("time,edge,waiting_passengers,idle_drivers,allocation_rate\n");
    for k in (0..=f.steps()).step_by(every) {
        for e in net.edge_indices() {
            edges.push_str(&format!(
                "{},{},{:.6},{:.6},{:.6}\n",
                f.time(k),
                net.edge(e).id,
                f.q_at(k, e),
                f.d_at(k, e),
                f.a_at(k, e)
            ));
        }
    }
    write(&side("-edges.csv"), edges)?;
    let series = |name: &str, ys: &[f64]| {
        Series::new(name, (0..=f.steps()).map(|k| (f.time(k), ys[k])).collect())
    };
    let mut chart = LineChart::new(
        &format!(
            "WGC forecast: {} drivers over {} s",
            off.drivers, a.inputs.horizon
        ),
        "time (s)",
        "drivers",
    );
    chart.series.push(series("occupied", f.occupied()));
    chart
        .series
        .push(series("idle on edges", f.idle_on_edges()));
    chart
        .series
        .push(series("idle at nodes", f.idle_at_nodes()));
    let total: Vec<f64> = (0..=f.steps()).map(|k| f.total(k)).collect();
    let mut t = series("total", &total);
    t.dashed = true;
    chart.series.push(t);
    write(&side(".svg"), chart.to_svg())?;
    let when = a.map_time.unwrap_or(a.inputs.horizon / 2.0);
    let k = ((when / f.dt()).round() as usize).min(f.steps());
    let mut map = EdgeMap::new(&net, &format!("Forecast at t = {} s", f.time(k)));
    map.layers.push(MapLayer {
        title: "waiting passengers Q_e".into(),
        values: f.q(k).to_vec(),
    });
    map.layers.push(MapLayer {
        title: "idle drivers D_e".into(),
        values: f.d(k).to_vec(),
    });
    write(&side("-map.svg"), map.to_svg())?;
    println!(
        "forecast of {} drivers over {} s (dt {} s) in {:.2} ms: {}, {}, {}, {}",
        off.drivers,
        a.inputs.horizon,
        a.inputs.dt,
        off.seconds * 1e3,
        a.out.display(),
        side("-edges.csv").display(),
        side(".svg").display(),
        side("-map.svg").display()
    );
    Ok(())
}

// ---- compare, sweep and run-spec -------------------------------------------------

#[derive(Args, Debug)]
pub struct SweepCommon {
    /// The SUMO configuration naming the network.
    pub sumocfg: PathBuf,
    /// traci or libsumo (one SUMO per run either way: each run is its own process).
    #[arg(long, default_value_t = Backend::Traci)]
    pub backend: Backend,
    /// The scenario; `--seed` is the first seed (seeds are consecutive from it).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Strategies, comma-separated, in the order of the table's columns.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "wgc,greedy,random,hotspot,sumo"
    )]
    pub strategies: Vec<String>,
    /// Runs at the same time (each one controller process and one SUMO).
    #[arg(short = 'j', long, default_value_t = 2)]
    pub jobs: usize,
    /// Skip runs whose result.json is complete (an interrupted sweep continues).
    #[arg(long)]
    pub resume: bool,
    /// Run nothing: tabulate the runs already finished (of a sweep still going, or
    /// cut short).
    #[arg(long)]
    pub table_only: bool,
    /// Simulated seconds per run (default: the scenario's, 600).
    #[arg(long)]
    pub end: Option<f64>,
    /// The sweep's directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// SUMO's own dispatch is slow with many taxis: at fleets of at least this size,
    /// the `sumo` strategy runs only `--sumo-large-seeds` seeds (said in the table).
    #[arg(long, default_value_t = 2000)]
    pub sumo_large_fleet: usize,
    /// Seeds of `sumo` at those fleets (docs/BENCHMARKS.md has the costs).
    #[arg(long, default_value_t = 2)]
    pub sumo_large_seeds: u64,
    /// The sumo binary (else WGC_SUMO_BIN, SUMO_HOME, the project's .venv, PATH).
    #[arg(long)]
    pub sumo_bin: Option<PathBuf>,
    /// Seconds SUMO may take to answer one step before it counts as hung.
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// The same for the `sumo` strategy: one step of SUMO's greedy dispatch takes
    /// minutes with thousands of taxis.
    #[arg(long, default_value_t = 3600.0)]
    pub sumo_timeout: f64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    #[command(flatten)]
    pub common: SweepCommon,
    /// Number of taxis.
    #[arg(long, default_value_t = 1000)]
    pub fleet: usize,
    /// Seeds per strategy.
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub common: SweepCommon,
    /// Fleet sizes, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "100,500,1000,2000,4000,5000"
    )]
    pub fleet: Vec<usize>,
    /// Seeds per strategy and fleet.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
}

#[derive(Args, Debug)]
pub struct RunSpecArgs {
    /// A run spec (JSON), e.g. `<sweep>/specs/wgc-n1000-s1.json`.
    pub file: PathBuf,
    /// The sumo binary (else WGC_SUMO_BIN, SUMO_HOME, the project's .venv, PATH).
    #[arg(long)]
    pub sumo_bin: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Stop when stdin closes (the sweep holds it open; its death ends the run).
    #[arg(long, hide = true)]
    pub exit_with_parent: bool,
}

fn run_spec_cmd(a: RunSpecArgs) -> Result<()> {
    if a.exit_with_parent {
        std::thread::spawn(|| {
            let _ = std::io::copy(&mut std::io::stdin(), &mut std::io::sink());
            eprintln!("wgc-sumo run-spec: the sweep is gone; stopping this run");
            std::process::exit(3);
        });
    }
    let spec = sweep::RunSpec::load(&a.file)?;
    let report = cosim::run(&spec.run_config(a.sumo_bin, !a.quiet)).with_context(|| {
        format!(
            "run {} failed; what was measured so far is in {}",
            spec.id(),
            spec.out_dir.display()
        )
    })?;
    let path = sweep::RunRecord::new(&spec, &report).save()?;
    print_report(&report);
    println!("    {}", path.display());
    Ok(())
}

/// One spec per (fleet, seed, strategy), all on the same scenario.
fn plan_sweep(c: &SweepCommon, fleets: &[usize], seeds: u64, dir: &Path) -> Result<SweepPlan> {
    let cfg_file = cosim::sumocfg::SumoCfg::read(&c.sumocfg)?;
    let base = load_scenario(&c.scenario, Some(&cfg_file.companion_scenario()))?;
    let end = c.end.unwrap_or(base.run.end);
    if fleets.is_empty() || fleets.contains(&0) {
        bail!("--fleet needs one or more fleet sizes above zero");
    }
    if seeds == 0 || c.jobs == 0 {
        bail!("--seeds and -j must be at least 1");
    }
    for st in &c.strategies {
        if !STRATEGIES.contains(&st.as_str()) {
            bail!(
                "unknown strategy {st:?}; choose from {}",
                STRATEGIES.join(", ")
            );
        }
    }
    if c.backend == Backend::Libsumo && !wgc_sumo::libsumo::AVAILABLE {
        return Err(wgc_sumo::libsumo::LibsumoError::NotBuilt.into());
    }
    let sumocfg = std::path::absolute(&c.sumocfg)
        .with_context(|| format!("cannot resolve {}", c.sumocfg.display()))?;
    let first = base.run.seed;
    let mut specs = Vec::new();
    for &fleet in fleets {
        for k in 0..seeds {
            for st in &c.strategies {
                if st == "sumo" && fleet >= c.sumo_large_fleet && k >= c.sumo_large_seeds {
                    continue;
                }
                let mut s = base.clone();
                s.strategy.name = st.clone();
                let mut spec = sweep::RunSpec {
                    sumocfg: sumocfg.clone(),
                    strategy: st.clone(),
                    fleet,
                    seed: first + k,
                    end,
                    backend: c.backend,
                    out_dir: PathBuf::new(),
                    timeout: if st == "sumo" {
                        c.sumo_timeout
                    } else {
                        c.timeout
                    },
                    scenario: s,
                };
                spec.scenario = spec.scenario();
                spec.out_dir = dir.join("runs").join(spec.id());
                specs.push(spec);
            }
        }
    }
    Ok(SweepPlan { specs, end, seeds })
}

struct SweepPlan {
    specs: Vec<sweep::RunSpec>,
    end: f64,
    seeds: u64,
}

/// Runs the planned specs; returns the aggregated rows (and the outcome).
fn execute_sweep(
    c: &SweepCommon,
    plan: &SweepPlan,
    dir: &Path,
) -> Result<(Vec<sweep::Row>, sweep::SweepOutcome)> {
    let exe = std::env::current_exe().context("cannot find this program to run each spec")?;
    let mut child_args = Vec::new();
    if let Some(b) = &c.sumo_bin {
        child_args.push("--sumo-bin".into());
        child_args.push(b.clone().into_os_string());
    }
    let cfg = sweep::SweepConfig {
        dir: dir.to_path_buf(),
        specs: plan.specs.clone(),
        jobs: c.jobs,
        resume: c.resume,
        collect_only: c.table_only,
        exe,
        child_args,
        progress: !c.quiet,
    };
    eprintln!(
        "wgc-sumo: {} runs, {} at a time, in {}",
        plan.specs.len(),
        c.jobs,
        dir.display()
    );
    let outcome = sweep::run_sweep(&cfg)?;
    let rows = sweep::aggregate(&outcome.records, &c.strategies);
    let mut times = String::from("id,strategy,fleet,seed,wall_seconds\n");
    for r in &outcome.records {
        times.push_str(&format!(
            "{},{},{},{},{:.3}\n",
            r.id, r.spec.strategy, r.spec.fleet, r.spec.seed, r.wall_seconds
        ));
    }
    write_file(&dir.join("times.csv"), &times)?;
    write_file(&dir.join("table.csv"), &sweep::table::csv(&rows))?;
    Ok((rows, outcome))
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Says what ran, what was skipped and what failed; fails when a run failed.
fn finish_sweep(outcome: &sweep::SweepOutcome, dir: &Path, files: &[&str]) -> Result<()> {
    let busy: f64 = outcome.records.iter().map(|r| r.wall_seconds).sum();
    println!(
        "{} runs now, {} already finished (skipped), {} failed; {:.0} s wall ({:.0} s of run time)",
        outcome.ran.len(),
        outcome.skipped.len(),
        outcome.failed.len(),
        outcome.wall_seconds,
        busy
    );
    if !outcome.pending.is_empty() {
        println!(
            "{} runs not finished yet (--table-only): {}",
            outcome.pending.len(),
            outcome.pending.join(", ")
        );
    }
    println!("outputs in {}:", dir.display());
    for f in files
        .iter()
        .chain(["table.csv", "times.csv", sweep::INDEX_FILE].iter())
    {
        println!("    {}", dir.join(f).display());
    }
    if !outcome.failed.is_empty() {
        for f in &outcome.failed {
            eprintln!(
                "  {} failed: {} (log: {})",
                f.id,
                f.message,
                f.log.display()
            );
        }
        bail!(
            "{} of the runs failed; the table has the others; rerun with --resume to retry them",
            outcome.failed.len()
        );
    }
    Ok(())
}

fn sumo_cap_note(c: &SweepCommon, seeds: u64, fleets: &[usize]) -> String {
    let capped = c.strategies.iter().any(|s| s == "sumo")
        && c.sumo_large_seeds < seeds
        && fleets.iter().any(|&f| f >= c.sumo_large_fleet);
    if capped {
        format!(
            "SUMO's own dispatch (`sumo`) is slow with many taxis, so at fleets of {} \
and more it ran only {} of the {seeds} seeds (`--sumo-large-fleet`, \
`--sumo-large-seeds`).\n",
            c.sumo_large_fleet, c.sumo_large_seeds
        )
    } else {
        String::new()
    }
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .and_then(|x| x.to_str())
        .unwrap_or("run")
        .to_string()
}

fn sweep_cmd(a: SweepArgs) -> Result<()> {
    let c = &a.common;
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("sweep-{}", stem(&c.sumocfg))));
    let dir = std::path::absolute(&dir).with_context(|| format!("bad --out {}", dir.display()))?;
    let plan = plan_sweep(c, &a.fleet, a.seeds, &dir)?;
    let (rows, outcome) = execute_sweep(c, &plan, &dir)?;
    let t1 = sweep::table::table_i_markdown(&rows, &c.strategies);
    let pass = sweep::table::passengers_markdown(&rows, &c.strategies);
    let md = format!(
        "# Sweep: {}, {} s per run, {} seeds\n\n\
## Driver time to allocation (seconds), shaped like the paper's Table I\n\n{t1}\n\
## Passengers\n\n{pass}\n## Notes\n\n{}{}",
        stem(&c.sumocfg),
        plan.end,
        plan.seeds,
        sweep::table::notes(plan.end, plan.seeds as usize),
        sumo_cap_note(c, plan.seeds, &a.fleet)
    );
    write_file(&dir.join("table.md"), &md)?;
    let mut files = vec!["table.md".to_string()];
    for (name, svg) in sweep::plots::fleet_charts(&rows, &c.strategies) {
        write_file(&dir.join(&name), &svg)?;
        files.push(name);
    }
    println!("{t1}\n{pass}");
    let names: Vec<&str> = files.iter().map(String::as_str).collect();
    finish_sweep(&outcome, &dir, &names)
}

fn compare_cmd(a: CompareArgs) -> Result<()> {
    let c = &a.common;
    let dir = c.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("compare-{}-n{}", stem(&c.sumocfg), a.fleet))
    });
    let dir = std::path::absolute(&dir).with_context(|| format!("bad --out {}", dir.display()))?;
    let plan = plan_sweep(c, &[a.fleet], a.seeds, &dir)?;
    let (rows, outcome) = execute_sweep(c, &plan, &dir)?;
    let table = sweep::table::compare_markdown(&rows);
    let md = format!(
        "# Compare: {}, {} taxis, {} s per run, {} seeds\n\n{table}\n## Notes\n\n{}{}",
        stem(&c.sumocfg),
        a.fleet,
        plan.end,
        plan.seeds,
        sweep::table::notes(plan.end, plan.seeds as usize),
        sumo_cap_note(c, plan.seeds, &[a.fleet])
    );
    write_file(&dir.join("table.md"), &md)?;
    write_file(
        &dir.join("compare.svg"),
        &sweep::plots::compare_chart(&rows, &c.strategies, a.fleet),
    )?;
    println!("{table}");
    finish_sweep(&outcome, &dir, &["table.md", "compare.svg"])
}
