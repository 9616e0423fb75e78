//! Shared fixtures for the forecast and path tests and benchmarks: a paper-like
//! scenario (hotspots, cold edges, uniform base rates with one sinusoidal
//! perturbation, mu = 0.1, drivers placed by multinomial sampling) and small random
//! networks. Everything is seeded.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wgc_core::forecast::{
    ConstantRates, Forecast, Forecaster, InitialState, Model, Params, Rates, TripEnds,
};
use wgc_core::net::{Edge, EdgeIdx, Network, Node, NodeIdx};

/// lambda_e(t) = base_e (1 + amp sin(2 pi t / period)).
pub struct PaperRates {
    pub base: Vec<f64>,
    pub amp: f64,
    pub period: f64,
}

impl Rates for PaperRates {
    fn fill(&self, t: f64, out: &mut [f64]) {
        let s = 1.0 + self.amp * (std::f64::consts::TAU * t / self.period).sin();
        for (o, b) in out.iter_mut().zip(&self.base) {
            *o = b * s;
        }
    }
}

pub struct Scenario {
    pub model: Model,
    pub init: InitialState,
    pub rates: PaperRates,
}

/// The paper's synthetic setup on `net` with `drivers` idle drivers at nodes and
/// `dests` popular trip destinations.
pub fn paper_like(net: &Network, drivers: usize, dests: usize, seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ne, nv) = (net.num_edges(), net.num_nodes());
    let base: Vec<f64> = (0..ne)
        .map(|_| {
            let r: f64 = rng.random();
            if r < 0.05 {
                rng.random_range(0.1..0.3) // hotspot
            } else if r < 0.25 {
                0.0 // cold
            } else {
                rng.random_range(0.0..0.02)
            }
        })
        .collect();
    let mut p = vec![0.0; nv];
    for _ in 0..drivers {
        p[rng.random_range(0..nv)] += 1.0;
    }
    let mut chosen: Vec<NodeIdx> = Vec::new();
    while chosen.len() < dests.min(nv) {
        let u = NodeIdx(rng.random_range(0..nv) as u32);
        if !chosen.contains(&u) {
            chosen.push(u);
        }
    }
    let w: Vec<f64> = chosen.iter().map(|_| rng.random_range(0.5..2.0)).collect();
    let sum: f64 = w.iter().sum();
    let probs: Vec<f64> = w.iter().map(|x| x / sum).collect();
    let tau: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
    let trip_ends = TripEnds::shortest_paths(net, &tau, chosen, probs).expect("valid trip ends");
    let model = Model::new(net, 0.1, trip_ends);
    let mut init = InitialState::empty(net);
    init.p = p;
    Scenario {
        model,
        init,
        rates: PaperRates {
            base,
            amp: 0.3,
            period: 300.0,
        },
    }
}

/// A random strongly-unstructured small network: `n` nodes, each ordered pair an
/// edge with probability `p_edge`, each turn a connection with probability `p_conn`
/// (U-turns included), lengths 20..200 m at 10 m/s.
pub fn random_network(seed: u64, n: usize, p_edge: f64, p_conn: f64) -> Network {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nodes: Vec<Node> = (0..n)
        .map(|i| Node {
            id: format!("n{i}"),
            x: i as f64,
            y: 0.0,
        })
        .collect();
    let mut edges = Vec::new();
    for a in 0..n {
        for b in 0..n {
            if a != b && rng.random_bool(p_edge) {
                edges.push(Edge {
                    id: format!("e{a}-{b}"),
                    from: NodeIdx(a as u32),
                    to: NodeIdx(b as u32),
                    lanes: 1,
                    taxi_lane: 0,
                    length: rng.random_range(20.0..200.0),
                    speed: 10.0,
                });
            }
        }
    }
    let mut conns = Vec::new();
    for (i, e) in edges.iter().enumerate() {
        for (j, f) in edges.iter().enumerate() {
            if e.to == f.from && rng.random_bool(p_conn) {
                conns.push((EdgeIdx(i as u32), EdgeIdx(j as u32)));
            }
        }
    }
    Network::from_parts(nodes, edges, &conns).expect("valid random network")
}

/// A random scenario on any network: random queues, drivers on edges and nodes,
/// known returns, rates, and trip ends to a few nodes.
pub fn random_scenario(net: &Network, seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ne, nv) = (net.num_edges(), net.num_nodes());
    let mut init = InitialState::empty(net);
    for e in 0..ne {
        init.q[e] = rng.random_range(0.0..3.0);
        init.d[e] = rng.random_range(0.0..3.0);
    }
    for u in 0..nv {
        init.p[u] = rng.random_range(0.0..5.0);
    }
    for _ in 0..3 {
        init.returns.push(wgc_core::forecast::KnownReturn {
            node: NodeIdx(rng.random_range(0..nv) as u32),
            time: rng.random_range(0.0..100.0),
            count: rng.random_range(0.0..4.0),
        });
    }
    if ne > 0 {
        init.edge_exits.push(wgc_core::forecast::EdgeExit {
            edge: EdgeIdx(rng.random_range(0..ne) as u32),
            after: rng.random_range(0.0..30.0),
            count: 2.0,
        });
    }
    let nd = rng.random_range(1..=nv.min(4));
    let dests: Vec<NodeIdx> = (0..nd).map(|j| NodeIdx(j as u32)).collect();
    let probs = vec![1.0 / nd as f64; nd];
    let tau: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
    let trip_ends = TripEnds::shortest_paths(net, &tau, dests, probs).expect("valid trip ends");
    let mut model = Model::new(net, rng.random_range(0.0..0.5), trip_ends);
    model.node_rate = rng.random_range(0.1..1.0);
    let base = (0..ne).map(|_| rng.random_range(0.0..0.5)).collect();
    Scenario {
        model,
        init,
        rates: PaperRates {
            base,
            amp: 0.9,
            period: 50.0,
        },
    }
}

/// The claims' and queues' test bed: a 3x3 grid of 100 m edges at 10 m/s (tau =
/// 10 s), no drivers, mu = 0.1, one trip end; demand `rates[i]` on the centre
/// junction's i-th out-edge and none elsewhere, forecast over 100 s at step `dt`.
/// The network, the forecaster holding the forecast, and the centre's out-edges.
pub fn centre_demand(rates: &[f64], dt: f64) -> (Network, Forecaster, Vec<EdgeIdx>) {
    let net = Network::grid(3, 100.0, 10.0, false).unwrap();
    let out = net.out_edges(NodeIdx(4)).to_vec();
    let trip_ends = TripEnds::from_fn(&net, vec![NodeIdx(0)], vec![1.0], |_, _| 5.0).unwrap();
    let model = Model::new(&net, 0.1, trip_ends);
    let mut lambda = vec![0.0; net.num_edges()];
    for (e, &r) in out.iter().zip(rates) {
        lambda[e.ix()] = r;
    }
    let mut fc = Forecaster::new();
    let horizon = 100.0;
    let params = Params { dt, horizon };
    let state = InitialState::empty(&net);
    fc.run(&net, &model, &state, &ConstantRates(lambda), params)
        .unwrap();
    (net, fc, out)
}

/// One forecast of `model` from `init` over `horizon` s at step `dt`, owned (the
/// tests that need no workspace of their own).
pub fn forecast(
    net: &Network,
    model: &Model,
    init: &InitialState,
    rates: &dyn Rates,
    dt: f64,
    horizon: f64,
) -> Forecast {
    let mut fc = Forecaster::new();
    fc.run(net, model, init, rates, Params { dt, horizon })
        .expect("the forecast runs")
        .clone()
}
