//! Radiative cooling for the EAGLE-like (Wiersma, Schaye & Smith 2009) model of issue 6:
//! primordial H/He equilibrium rates ([`rates`]), a generator/reader for cooling tables in the
//! Wiersma et al. per-redshift HDF5 layout ([`tables`]) and the registered `Cooling` model
//! ([`eagle`], feature `cooling-eagle`).

pub mod eagle;
pub mod rates;
pub mod tables;
