//! The baseline strategies: every path follows SUMO connections, draws are
//! reproducible from the seed, and each behaves as the paper describes.

mod demand_support;

use wgc_core::demand::Demand;
use wgc_core::net::{EdgeIdx, Network};
use wgc_core::scenario::{CruiseParams, EdgePick, Scenario};
use wgc_core::strategy::{
    build, is_u_turn, is_valid_path, Built, Greedy, HotspotGuided, RandomWalk, Strategy,
    StrategyCtx, StrategyKind,
};
use wgc_sumo::cosim::TaxiIdx;

const BASELINES: [StrategyKind; 3] = [
    StrategyKind::Random,
    StrategyKind::Greedy,
    StrategyKind::Hotspot,
];

fn baseline(kind: StrategyKind, s: &Scenario, net: &Network, d: &Demand) -> Built {
    build(kind, s, net, d)
        .unwrap()
        .expect("a cruising strategy")
}

fn setup(hotspots: EdgePick) -> (Network, Demand, Scenario) {
    let net = demand_support::grid10();
    let mut s = Scenario::default();
    s.demand.hotspots = hotspots;
    let d = Demand::resolve(&s, &net, "grid10").unwrap();
    (net, d, s)
}

fn free_flow(net: &Network) -> Vec<f64> {
    net.edges().iter().map(|e| e.free_flow_time()).collect()
}

fn e(net: &Network, id: &str) -> EdgeIdx {
    net.edge_by_id(id).unwrap()
}

#[test]
fn every_path_is_drivable_and_avoids_u_turns() {
    let (net, d, s) = setup(EdgePick::Count(8));
    let tt = free_flow(&net);
    let ctx = StrategyCtx {
        net: &net,
        demand: &d,
        travel_time: &tt,
        now: 0.0,
    };
    for name in BASELINES {
        let mut st = baseline(name, &s, &net, &d);
        assert_eq!(st.kind(), name);
        assert!(!st.wants_snapshot(0.0));
        for at in net.edge_indices() {
            let r = st.recommend_one(&ctx, TaxiIdx(0), at, 100.0).unwrap();
            assert_eq!(r.path.len(), 4, "{name} from {}", net.edge(at).id);
            assert!(
                is_valid_path(&net, at, &r.path),
                "{name} from {}",
                net.edge(at).id
            );
            assert_eq!(r.expected_alloc, None);
            let mut prev = at;
            for &x in &r.path {
                // grid10 has U-turns, but every junction offers another turn.
                assert!(
                    !is_u_turn(&net, prev, x),
                    "{name} U-turn {} -> {}",
                    net.edge(prev).id,
                    net.edge(x).id
                );
                prev = x;
            }
        }
    }
    assert!(
        build(StrategyKind::Sumo, &s, &net, &d).unwrap().is_none(),
        "under SUMO's dispatch nobody cruises"
    );
}

#[test]
fn same_seed_same_paths() {
    let (net, d, s) = setup(EdgePick::Count(8));
    let tt = free_flow(&net);
    let ctx = StrategyCtx {
        net: &net,
        demand: &d,
        travel_time: &tt,
        now: 0.0,
    };
    let run = |name: StrategyKind, seed: u64| {
        let mut sc = s.clone();
        sc.run.seed = seed;
        let mut st = baseline(name, &sc, &net, &d);
        net.edge_indices()
            .map(|at| {
                st.recommend_one(&ctx, TaxiIdx(at.0), at, at.ix() as f64)
                    .unwrap()
                    .path
            })
            .collect::<Vec<_>>()
    };
    for name in BASELINES {
        assert_eq!(run(name, 1), run(name, 1), "{name}");
    }
    assert_ne!(run(StrategyKind::Random, 1), run(StrategyKind::Random, 2));
}

#[test]
fn random_walk_uses_every_turn() {
    let (net, d, _) = setup(EdgePick::Count(8));
    let tt = free_flow(&net);
    let ctx = StrategyCtx {
        net: &net,
        demand: &d,
        travel_time: &tt,
        now: 0.0,
    };
    let p = CruiseParams {
        path_len: 1,
        u_turns: true,
    };
    let mut st = RandomWalk::new(&p, 3);
    let at = e(&net, "B1B2");
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..200 {
        seen.insert(st.recommend_one(&ctx, TaxiIdx(0), at, 0.0).unwrap().path[0]);
    }
    // Right, straight, left and the U-turn.
    assert_eq!(seen.len(), net.successors(at).len());
    assert_eq!(seen.len(), 4);
}

#[test]
fn greedy_takes_the_highest_rate() {
    let (net, d, _) = setup(EdgePick::Edges(vec!["B2C2".into()]));
    let tt = free_flow(&net);
    let ctx = StrategyCtx {
        net: &net,
        demand: &d,
        travel_time: &tt,
        now: 0.0,
    };
    let mut st = Greedy::new(&CruiseParams::default(), 1);
    let r = st
        .recommend_one(&ctx, TaxiIdx(0), e(&net, "B1B2"), 0.0)
        .unwrap();
    assert_eq!(net.edge(r.path[0]).id, "B2C2");
    // Each later edge is the best turn from the one before.
    let mut prev = r.path[0];
    for &x in &r.path[1..] {
        let best = net
            .successors(prev)
            .iter()
            .filter(|&&s| !is_u_turn(&net, prev, s))
            .map(|&s| d.base_rates()[s.ix()])
            .fold(0.0, f64::max);
        assert_eq!(d.base_rates()[x.ix()], best);
        prev = x;
    }
}

#[test]
fn hotspot_heads_for_the_hotspot_then_circles_it() {
    let (net, d, _) = setup(EdgePick::Edges(vec!["E4E5".into()]));
    let tt = free_flow(&net);
    let ctx = StrategyCtx {
        net: &net,
        demand: &d,
        travel_time: &tt,
        now: 0.0,
    };
    let mut st = HotspotGuided::new(&CruiseParams::default(), &net, &d, 1);
    let hot = e(&net, "E4E5");
    assert_eq!(st.cost_to_hotspot(hot), 0.0);
    // Follow the recommendations from a corner, as a taxi would.
    let mut at = e(&net, "A0A1");
    let mut trail: Vec<EdgeIdx> = Vec::new();
    while trail.len() < 60 {
        let r = st.recommend_one(&ctx, TaxiIdx(0), at, 0.0).unwrap();
        assert!(is_valid_path(&net, at, &r.path));
        trail.extend(&r.path);
        at = *r.path.last().unwrap();
    }
    let hits: Vec<usize> = trail
        .iter()
        .enumerate()
        .filter(|(_, &x)| x == hot)
        .map(|(i, _)| i)
        .collect();
    // From A0A1 (ending at A1) to E4 is 4 + 3 blocks: the 8th edge is the hotspot.
    assert_eq!(hits[0], 7, "first reached after {} edges", hits[0]);
    // Then round the block: back on it every 4 edges.
    assert!(hits.windows(2).all(|w| w[1] - w[0] == 4), "{hits:?}");
    // Without any reachable hotspot it still drives valid random paths.
    let mut s = Scenario::default();
    s.demand.hotspots = EdgePick::Count(0);
    let none = Demand::resolve(&s, &net, "grid10").unwrap();
    let mut st = HotspotGuided::new(&CruiseParams::default(), &net, &none, 1);
    let ctx = StrategyCtx {
        net: &net,
        demand: &none,
        travel_time: &tt,
        now: 0.0,
    };
    let r = st.recommend_one(&ctx, TaxiIdx(0), hot, 0.0).unwrap();
    assert_eq!(r.path.len(), 4);
    assert!(is_valid_path(&net, hot, &r.path));
}

#[test]
fn dead_end_gives_an_empty_path() {
    // A one-way line a -> b -> c: nothing follows the last edge.
    use wgc_core::net::{Edge, Node, NodeIdx};
    let nodes = (0..3)
        .map(|i| Node {
            id: format!("n{i}"),
            x: i as f64,
            y: 0.0,
        })
        .collect();
    let edge = |i: u32| Edge {
        id: format!("e{i}"),
        from: NodeIdx(i),
        to: NodeIdx(i + 1),
        lanes: 1,
        taxi_lane: 0,
        length: 100.0,
        speed: 10.0,
    };
    let net =
        Network::from_parts(nodes, vec![edge(0), edge(1)], &[(EdgeIdx(0), EdgeIdx(1))]).unwrap();
    let grid = Network::grid(3, 100.0, 10.0, false).unwrap();
    let d = Demand::resolve(&Scenario::default(), &grid, "g").unwrap();
    // A line has no strongly connected part to put demand on; the random walk
    // never reads the demand, so any will do.
    let tt = free_flow(&net);
    let ctx = StrategyCtx {
        net: &net,
        demand: &d,
        travel_time: &tt,
        now: 0.0,
    };
    let mut st = RandomWalk::new(&CruiseParams::default(), 1);
    let r = st.recommend_one(&ctx, TaxiIdx(0), EdgeIdx(0), 0.0).unwrap();
    assert_eq!(r.path, vec![EdgeIdx(1)]);
    assert!(st
        .recommend_one(&ctx, TaxiIdx(0), EdgeIdx(1), 0.0)
        .unwrap()
        .path
        .is_empty());
}
