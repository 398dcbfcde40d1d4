//! Race day: following a race from the car's telemetry ([`follow`]) and
//! re-planning the laps left ([`crate::opt::replan`]). No I/O here: the sources
//! (a growing file, standard input, MQTT) are the command line's.

pub mod feed;
pub mod follow;
