#![doc = include_str!("../README.md")]
//!
//! # Equation index (paper equation -> item)
//!
//! | paper | item |
//! |---|---|
//! | (1) Lagrange equations | [`nominal::lagrangian::accelerations_lagrange`] |
//! | (2), (3) centre of mass, body positions | [`nominal::coefficients::delta1`], [`nominal::coefficients::delta2`], [`nominal::lagrangian::relative_positions`] |
//! | (4)-(8), (14), (15) kinetic energy | [`nominal::lagrangian::kinetic_energy`], [`nominal::lagrangian::kinetic_energy_inertial`] |
//! | (5), (6) inertial coordinates | [`nominal::lagrangian::relative_positions`], [`nominal::lagrangian::centre_of_mass`] |
//! | (11) angular velocities | [`nominal::lagrangian::angular_velocity_eq11`] |
//! | (12) Delta | [`nominal::coefficients::delta`] |
//! | (13) rates of Delta_1, Delta_2 | [`nominal::coefficients::delta_rates`] |
//! | (16)-(18) potential | [`nominal::lagrangian::potential`] |
//! | (19) v_e, J_e, generalized forces | [`nominal::coefficients::v_e`], [`nominal::coefficients::j_e`] |
//! | (20)-(22) closed form | [`nominal::equations::accelerations`] |
//! | M_e, R_e (after 22) | [`nominal::coefficients::m_e`], [`nominal::coefficients::r_e`] |
//! | Jacobi integral (derived) | [`nominal::invariants`] |
//!
//! Where the printed (OCR) equations and the derivation differ, the code follows the derivation, says so at
//! the line with a `NOTE:`, and `validation/ERRATA.md` gives the evidence.
#![warn(missing_docs)]

// Core numerics: know nothing of scenario files, output files or figures.
pub mod chain;
pub mod control;
pub mod design;
pub mod nominal;
pub mod numerics;
pub mod params;
pub mod solver;

// The scenario layer: TOML files -> validated, typed values of the core.
pub mod scenario;

// The application layer: commands, output files, figures, studies, the report.
pub mod app;
