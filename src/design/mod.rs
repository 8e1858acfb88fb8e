//! Design tools for the deployment laws: linear stability of the end state of law (24) (a*, b*), the
//! constrained choice of (a, b), and the boundary-value choice of the relay parameters of law (27).

pub mod relay;
pub mod stability;
pub mod tuning;
