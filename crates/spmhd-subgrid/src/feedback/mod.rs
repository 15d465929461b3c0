//! Stellar feedback models: [`eagle_thermal`] (feature `subgrid-eagle`).

pub mod eagle_thermal;
