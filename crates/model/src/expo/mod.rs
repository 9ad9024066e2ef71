//! Exponential collocation in the rotation-angle clock (docs/model.md section 9).

pub mod basis;
pub mod colloc;
pub mod dense;
pub mod integrals;
pub mod level;
pub mod modal;
pub mod run;
pub mod split;
mod stepping;

pub use run::{Expo, ExpoError, ExpoOptions, ExpoStats};

#[cfg(test)]
mod tests;
