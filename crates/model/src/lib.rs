//! The drillsweep model: a two-degree-of-freedom drill string with a regenerative,
//! self-interrupting cutting law, reduced by Galerkin projection to a switched ODE of
//! dimension N + 4 (see `docs/model.md`).
//!
//! The crate is organised as problem / solver / analysis:
//! - [`params`]: parameters, validation, derived quantities; [`parameter`]: one of them
//!   by name, as continuation and the Hopf points along it use it;
//! - [`galerkin`]: the projection matrices, one set per N;
//! - [`system`]: the switched vector field and its Jacobian;
//! - [`charmat`]: the exact characteristic matrix of the linearised delay equation;
//! - [`count`]: the certified number of its roots right of a line (argument principle);
//! - [`locate`]: every root right of a line, found by Newton and certified by the count;
//! - [`lobes`]: the exact lobe diagram, every Hopf curve in closed form; [`hopf`]: the
//!   Hopf points along any one parameter; [`hopf_curve`]: the Hopf curves in the plane of
//!   any two, traced by continuation;
//! - [`stability`]: Galerkin eigenvalues, their verification and the stability verdict;
//! - [`criticality`]: the first Lyapunov coefficient at a Hopf point of the Galerkin ODE,
//!   the verdict (super-, subcritical, degenerate) and the amplitude law of the cycle;
//! - [`orbit`]: periodic orbits by shooting, their Floquet multipliers, and the branch
//!   of cycles continued from a Hopf point with its special points;
//! - [`integrate`] and [`events`]: adaptive Dormand-Prince 8(5,3) and 5(4) integrators
//!   with dense output and events found exactly on it ([`bernstein`]: the certified root
//!   isolation).

pub mod automaton;
pub mod bernstein;
pub mod boundary;
pub mod charmat;
pub mod count;
pub mod criticality;
pub mod events;
pub mod expo;
pub mod galerkin;
pub mod hopf;
pub mod hopf_curve;
pub mod integrate;
pub mod lobes;
pub mod locate;
pub mod modeshape;
pub mod orbit;
pub mod parameter;
pub mod params;
pub mod simulate;
pub mod stability;
pub mod system;

pub use galerkin::Galerkin;
pub use parameter::Parameter;
pub use params::{Derived, ParamError, Params};
pub use system::{Model, Phase};
