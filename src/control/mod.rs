//! Deployment control: the tension laws (24), (26), (27), the feedback law (23) and the nominal programs
//! they produce.

pub mod feedback;
pub mod laws;
pub mod program;
pub mod sampled;
