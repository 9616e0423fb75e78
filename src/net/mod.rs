//! The road network as the WGC model sees it: SUMO junctions become nodes, the
//! non-internal edges a taxi may use become edges, and SUMO's connections become the
//! allowed turns. SUMO's string ids live only here, at the boundary; everything
//! else works with the dense indices below.

mod error;
mod graph;
mod grid;

pub use error::NetError;
pub use graph::{Edge, EdgeIdx, Network, Node, NodeIdx};
