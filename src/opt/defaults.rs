//! The optimisers' defaults, defined once: the CLI's option defaults and the app's
//! jobs both read them (paper: population 260 × 10 attempts for the braking torque,
//! 580 × 100 generations for the strategy; the sensitivity sweep of Table 3).

/// Braking-torque GA: population, and attempts whose best is kept.
pub const BRAKING_POPULATION: usize = 260;
pub const BRAKING_ATTEMPTS: usize = 10;
/// Strategy GA: population and generations.
pub const STRATEGY_POPULATION: usize = 580;
pub const STRATEGY_GENERATIONS: usize = 100;
/// The GA's seed.
pub const SEED: u64 = 1;
/// Sensitivity sweep: mass ratios (resistance held at 1), resistance ratios (mass
/// held at 1), attempts per case.
pub const SWEEP_MASS_RATIOS: [f64; 5] = [1.0, 0.95, 0.9, 1.05, 2.0];
pub const SWEEP_RESISTANCE_RATIOS: [f64; 6] = [1.0, 0.9, 0.8, 0.5, 0.0, 2.0];
pub const SWEEP_ATTEMPTS: usize = 3;
