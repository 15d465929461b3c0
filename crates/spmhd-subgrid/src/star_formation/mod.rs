//! Star formation models: [`eagle`] (feature `subgrid-eagle`).

pub mod eagle;
