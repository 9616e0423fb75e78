//! Forecast test models with analytic solutions, checked by one shared harness
//! (diffsol style): each case runs the forecast at three halving steps, compares an
//! observable with its exact value, and asserts that forward Euler's error is O(dt)
//! and halves with the step (first-order convergence).

use wgc_core::forecast::{
    ConstantRates, EdgeExit, Forecaster, InitialState, Model, Params, Rates, TripEnds,
};
use wgc_core::net::{Edge, EdgeIdx, Network, Node, NodeIdx};

struct Case {
    name: &'static str,
    /// Steps to try, each half the one before.
    dts: [f64; 3],
    /// Runs the forecast with step dt and returns the observable.
    run: fn(f64) -> f64,
    exact: f64,
    /// The error must stay below `slope * dt`.
    slope: f64,
}

fn check(case: &Case) {
    let errs: Vec<f64> = case
        .dts
        .iter()
        .map(|&dt| ((case.run)(dt) - case.exact).abs())
        .collect();
    eprintln!("{}: errors {errs:?}", case.name);
    for (dt, err) in case.dts.iter().zip(&errs) {
        assert!(
            *err <= case.slope * dt,
            "{}: error {err} at dt {dt} exceeds {} dt",
            case.name,
            case.slope
        );
    }
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (1.7..=2.3).contains(&ratio),
            "{}: error ratio {ratio} as dt halves (errors {errs:?}); first order needs ~2",
            case.name
        );
    }
}

/// Nodes a -> b joined by one edge of 2 s, plus an isolated node c where trips end
/// (unreachable, so allocated drivers stay occupied and never reach b).
fn line() -> Network {
    let node = |id: &str| Node {
        id: id.into(),
        x: 0.0,
        y: 0.0,
    };
    let edges = vec![Edge {
        id: "ab".into(),
        from: NodeIdx(0),
        to: NodeIdx(1),
        lanes: 1,
        taxi_lane: 0,
        length: 20.0,
        speed: 10.0,
    }];
    Network::from_parts(vec![node("a"), node("b"), node("c")], edges, &[]).unwrap()
}

fn line_model(net: &Network, mu: f64) -> Model {
    let trip_ends = TripEnds::new(net, vec![NodeIdx(2)], vec![1.0], vec![f64::INFINITY]).unwrap();
    Model::new(net, mu, trip_ends)
}

/// No drivers, constant lambda: Q(t) = lambda / mu (1 - exp(-mu t)).
fn queue_only(dt: f64) -> f64 {
    let net = Network::grid(2, 100.0, 10.0, false).unwrap();
    let dests = vec![NodeIdx(0)];
    let trip_ends = TripEnds::from_fn(&net, dests, vec![1.0], |_, _| 5.0).unwrap();
    let model = Model::new(&net, 0.2, trip_ends);
    let init = InitialState::empty(&net);
    let rates = ConstantRates(vec![0.3; net.num_edges()]);
    let mut f = Forecaster::new();
    let out = f
        .run(&net, &model, &init, &rates, Params { dt, horizon: 10.0 })
        .unwrap();
    out.q_at(out.steps(), EdgeIdx(3))
}
const QUEUE_EXACT: f64 = 0.3 / 0.2 * (1.0 - 0.135_335_283_236_612_7); // exp(-2)

/// A driver crosses a 2 s edge whose queue always exceeds its drivers, so h = 1:
/// the share reaching b idle is exp(-h tau) = exp(-2).
fn survival_full_hazard(dt: f64) -> f64 {
    let net = line();
    let mut model = line_model(&net, 0.0);
    model.node_rate = 1.0 / dt; // the whole cohort enters in the first step
    let mut init = InitialState::empty(&net);
    init.p[0] = 1.0;
    init.q[0] = 1e6;
    let rates = ConstantRates(vec![0.0]);
    let mut f = Forecaster::new();
    let out = f
        .run(&net, &model, &init, &rates, Params { dt, horizon: 3.0 })
        .unwrap();
    out.p_at(out.steps(), NodeIdx(1))
}

const C: f64 = 0.5;

/// A driver on the edge with 2 s to go and Q = c D held by lambda(t) =
/// c (1 - c) exp(-c t), so h = c = 0.5 throughout: survival exp(-c tau) = exp(-1).
fn survival_half_hazard(dt: f64) -> f64 {
    let net = line();
    let model = line_model(&net, 0.0);
    let mut init = InitialState::empty(&net);
    init.edge_exits.push(EdgeExit {
        edge: EdgeIdx(0),
        after: 2.0,
        count: 1.0,
    });
    init.q[0] = C;
    let rates = |t: f64, out: &mut [f64]| out[0] = C * (1.0 - C) * (-C * t).exp();
    let mut f = Forecaster::new();
    let out = f
        .run(&net, &model, &init, &rates, Params { dt, horizon: 3.0 })
        .unwrap();
    out.p_at(out.steps(), NodeIdx(1))
}

#[test]
fn analytic_models_converge_at_first_order() {
    let cases = [
        Case {
            name: "queue without drivers",
            dts: [0.1, 0.05, 0.025],
            run: queue_only,
            exact: QUEUE_EXACT,
            slope: 0.2,
        },
        Case {
            name: "survival under constant hazard 1",
            dts: [0.1, 0.05, 0.025],
            run: survival_full_hazard,
            exact: (-2.0f64).exp(),
            slope: 0.2,
        },
        Case {
            name: "survival under constant hazard 0.5",
            dts: [0.1, 0.05, 0.025],
            run: survival_half_hazard,
            exact: (-1.0f64).exp(),
            slope: 0.2,
        },
    ];
    for case in &cases {
        check(case);
    }
}

#[test]
fn rates_trait_objects_agree() {
    // A closure, a constant table and a per-edge adapter give the same forecast.
    let net = Network::grid(2, 100.0, 10.0, false).unwrap();
    let trip_ends = TripEnds::from_fn(&net, vec![NodeIdx(1)], vec![1.0], |_, _| 7.0).unwrap();
    let model = Model::new(&net, 0.1, trip_ends);
    let mut init = InitialState::empty(&net);
    init.p[0] = 4.0;
    let ne = net.num_edges();
    let table = ConstantRates((0..ne).map(|e| 0.01 * e as f64).collect());
    let per_edge = wgc_core::forecast::PerEdgeRates(|e: EdgeIdx, _t: f64| 0.01 * e.ix() as f64);
    let closure = |_t: f64, out: &mut [f64]| {
        for (e, x) in out.iter_mut().enumerate() {
            *x = 0.01 * e as f64;
        }
    };
    let params = Params {
        dt: 0.5,
        horizon: 30.0,
    };
    let runs: Vec<Vec<f64>> = [&table as &dyn Rates, &per_edge, &closure]
        .iter()
        .map(|r| {
            let mut f = Forecaster::new();
            let out = f.run(&net, &model, &init, *r, params).unwrap();
            out.q(out.steps()).to_vec()
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
    assert!(runs[0][ne - 1] > 0.0);
}

#[test]
fn survival_stays_exact_when_the_running_product_is_rescaled() {
    // A 400 s edge under h = 1 with dt = 0.5: the cohort keeps (1 - h dt)^800 =
    // 2^-800 (about 1.5e-241), far below where the running product is rescaled.
    let node = |id: &str| Node {
        id: id.into(),
        x: 0.0,
        y: 0.0,
    };
    let edges = vec![Edge {
        id: "ab".into(),
        from: NodeIdx(0),
        to: NodeIdx(1),
        lanes: 1,
        taxi_lane: 0,
        length: 4000.0,
        speed: 10.0,
    }];
    let net = Network::from_parts(vec![node("a"), node("b"), node("c")], edges, &[]).unwrap();
    let dt = 0.5;
    let mut model = line_model(&net, 0.0);
    model.node_rate = 1.0 / dt;
    let mut init = InitialState::empty(&net);
    init.p[0] = 1.0;
    init.q[0] = 1e6;
    let rates = ConstantRates(vec![0.0]);
    let mut f = Forecaster::new();
    let out = f
        .run(&net, &model, &init, &rates, Params { dt, horizon: 401.0 })
        .unwrap();
    let arrived = out.p_at(out.steps(), NodeIdx(1));
    let exact = 0.5f64.powi(800);
    assert!(
        ((arrived - exact) / exact).abs() < 1e-9,
        "{arrived:e} vs {exact:e}"
    );
}
