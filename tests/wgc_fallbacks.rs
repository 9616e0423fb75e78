//! WGC's errors and fallbacks: a first forecast that fails ends the run (with no
//! forecast WGC could only leave taxis to SUMO); a later one that fails keeps the
//! previous forecast and says so, and recommendations go on from it.

mod demand_support;

use wgc_sumo::cosim::TaxiIdx;
use wgc_sumo::demand::Demand;
use wgc_sumo::net::{EdgeIdx, Network};
use wgc_sumo::scenario::Scenario;
use wgc_sumo::strategy::{
    IdleAt, Snapshot, SnapshotUse, Strategy, StrategyCtx, StrategyError, Wgc,
};

fn snapshot(net: &Network, time: f64, exit_after: f64) -> Snapshot {
    let ne = net.num_edges();
    let mut s = Snapshot {
        time,
        idle_on_edge: vec![0; ne],
        waiting_on_edge: vec![0; ne],
        occupied: Vec::new(),
        travel_time: net.edges().iter().map(|e| e.free_flow_time()).collect(),
        idle_exits: Vec::new(),
    };
    s.idle_on_edge[0] = 1;
    s.idle_exits.push(IdleAt {
        taxi: TaxiIdx(0),
        edge: EdgeIdx(0),
        exit_after,
    });
    s
}

#[test]
fn a_failed_first_forecast_is_an_error() {
    let net = demand_support::grid10();
    let s = Scenario::default();
    let demand = Demand::resolve(&s, &net, "grid10").unwrap();
    let tt: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
    let ctx = StrategyCtx {
        net: &net,
        demand: &demand,
        travel_time: &tt,
    };
    let mut p = s.strategy.wgc.clone();
    // Forward Euler is unstable at this step: the forecast refuses to run.
    p.dt = 5.0;
    let mut wgc = Wgc::new(&p, &net, &demand).unwrap();
    let e = wgc.observe(&ctx, &snapshot(&net, 1.0, 10.0)).unwrap_err();
    assert!(matches!(e, StrategyError::FirstForecast { .. }), "{e}");
    let r = wgc
        .recommend_one(&ctx, TaxiIdx(0), EdgeIdx(0), 1.0)
        .unwrap();
    assert!(r.path.is_empty());
    assert_eq!(r.none_because.as_deref(), Some("no forecast yet"));
}

#[test]
fn a_later_failed_forecast_keeps_the_previous_one() {
    let net = demand_support::grid10();
    let s = Scenario::default();
    let demand = Demand::resolve(&s, &net, "grid10").unwrap();
    let tt: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
    let ctx = StrategyCtx {
        net: &net,
        demand: &demand,
        travel_time: &tt,
    };
    let mut p = s.strategy.wgc.clone();
    p.horizon = 120.0;
    p.known_exits = true;
    let mut wgc = Wgc::new(&p, &net, &demand).unwrap();
    assert_eq!(
        wgc.observe(&ctx, &snapshot(&net, 1.0, 10.0)).unwrap(),
        SnapshotUse::Used
    );
    let before = wgc
        .recommend_one(&ctx, TaxiIdx(0), EdgeIdx(0), 5.0)
        .unwrap();
    assert!(!before.path.is_empty());
    // A taxi that leaves its edge at no known time: the forecast rejects it.
    match wgc.observe(&ctx, &snapshot(&net, 31.0, f64::NAN)).unwrap() {
        SnapshotUse::KeptPrevious { why } => assert!(why.contains("t = 31"), "{why}"),
        other => panic!("expected the previous forecast kept, got {other:?}"),
    }
    assert_eq!(wgc.cost().unwrap().forecasts, 1);
    let after = wgc
        .recommend_one(&ctx, TaxiIdx(1), EdgeIdx(0), 32.0)
        .unwrap();
    assert!(
        !after.path.is_empty(),
        "the previous forecast still answers"
    );
}
