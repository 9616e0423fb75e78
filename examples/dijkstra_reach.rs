//! Times reach-bounded backward searches, as the snapshot runs them per drop-off
//! junction: 3000 searches, each for two edges, stopped at 390 s (WGC's horizon and
//! a minute), at free-flow times. Prints the wall time and a checksum of the times
//! found (the same for every build that finds the same times).
//!
//!     cargo run --release --example dijkstra_reach -- nets/lust/lust.net.xml.gz

use std::time::Instant;

use wgc_core::net::paths::{free_flow, Dijkstra};
use wgc_core::net::{EdgeIdx, Network, NodeIdx};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: dijkstra_reach NET.net.xml[.gz]")?;
    let net = Network::load_for_taxis(std::path::Path::new(&path))?;
    let mut d = Dijkstra::new(&net);
    let (n, ne) = (net.num_nodes(), net.num_edges());
    let started = Instant::now();
    let mut sum = 0.0;
    for i in 0..3000usize {
        let u = NodeIdx(((i * 7919) % n) as u32);
        let from: Vec<EdgeIdx> = (0..2)
            .map(|j| EdgeIdx((((i + j) * 104_729) % ne) as u32))
            .collect();
        let times = d.to_node_for(&net, u, &from, 390.0, free_flow(&net));
        sum += from.iter().map(|e| times[e.ix()].min(1e6)).sum::<f64>();
    }
    println!(
        "3000 searches in {:.1} ms (checksum {sum})",
        started.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
