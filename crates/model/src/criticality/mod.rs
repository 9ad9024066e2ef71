//! Criticality of the Hopf bifurcations of the steady cutting state (MODEL.md
//! section 8).

pub mod lyapunov;
