//! spmhd-subgrid: cooling, entropy floor, star formation and feedback models.
//!
//! Each model registers itself with `inventory` under its cargo feature; the run selects it
//! by name (`Schemes:cooling`, `Schemes:entropy_floor`, `Schemes:star_formation`,
//! `Schemes:feedback`). The EAGLE-like models of issue 6 (see `README.md` of this crate):
//! [`cooling::eagle`] (feature `cooling-eagle`), [`entropy_floor`], [`star_formation::eagle`]
//! and [`feedback::eagle_thermal`] (feature `subgrid-eagle`).

pub mod cooling;
pub mod entropy_floor;
pub mod feedback;
pub mod none;
pub mod star_formation;

#[cfg(test)]
pub(crate) mod test_support;
