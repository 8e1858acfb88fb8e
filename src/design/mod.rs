//! Design tools for the deployment laws: linear stability of the end state of law (24) (a*, b*), the
//! stability of the sampled length loop (`loop_stability`), the
//! constrained choice of (a, b), and the boundary-value choice of the relay parameters of law (27).

pub mod gains;
pub mod loop_stability;
pub mod relay;
pub mod stability;
pub mod tuning;
