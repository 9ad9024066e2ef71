//! Exponential collocation in the rotation-angle clock (docs/model.md section 9).

pub(crate) mod basis;
pub(crate) mod colloc;
pub(crate) mod dense;
pub(crate) mod integrals;
pub(crate) mod level;
pub(crate) mod modal;
pub(crate) mod run;
pub(crate) mod split;
mod stepping;

pub use run::{Expo, ExpoError, ExpoOptions, ExpoStats};

#[cfg(test)]
mod tests;
