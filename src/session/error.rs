//! What can go wrong when the user edits the session: a mistyped stop, a race that
//! breaks the limits, a scenario for a track the app does not have.

use crate::model::ModelError;
use crate::model::race::RaceError;

/// A session edit that was refused; the session is left as it was.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A stop distance that is not a number, numbered from 1 as the field shows them.
    #[error("stop {index}: expected a distance in m, found '{text}'")]
    StopNotANumber { index: usize, text: String },
    /// The race (laps, stops, dwell) breaks the limits or does not fit the track.
    #[error("{0}")]
    Race(#[from] RaceError),
    /// A built-in track that could not be read (a defect of the build).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// A scenario whose race cannot run on the app's strategy grid.
    #[error("its race does not fit the app: {0}")]
    RaceDoesNotFit(RaceError),
    /// A track name that is not built in.
    #[error("unknown track '{name}' (built in: {builtins})")]
    UnknownTrack { name: String, builtins: String },
}

/// The built-in track names, comma-separated, for messages.
pub(crate) fn builtin_list() -> String {
    crate::model::Track::builtin_names().join(", ")
}
