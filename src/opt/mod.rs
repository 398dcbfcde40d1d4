//! Optimisation: the GA engine, the braking-torque and strategy problems, their
//! exact / dynamic-programming references, and sweeps. No GPU or UI code here.

pub mod bands;
pub mod braking;
pub mod defaults;
pub mod dp;
pub mod exact;
pub mod expected;
pub mod ga;
pub mod heuristic;
pub mod plan;
pub mod polish;
pub mod price;
pub mod regen;
pub mod replan;
pub mod sensitivity;
pub mod solver;
pub mod strategy;
pub mod whatif;
