//! A race followed line by line: the logger's lines (the header first, or a
//! column map), each read, paced when a finished log is replayed, and fed to the
//! [`Follower`]; what a line brings is said as [`Said`]. The front ends (the
//! command line, the app's Race day tab) only move lines and print.

use std::time::{Duration, Instant};

use crate::io::log_csv::{ColumnMap, LogLineReader};
use crate::live::follow::{Event, Follower, Replanned};
use crate::model::{ModelError, Scenario};
use crate::opt::dp::DpSettings;
use crate::sim::BrakeMode;

/// What a line brings.
#[derive(Debug, Clone, PartialEq)]
pub enum Said {
    Event(Event),
    /// A line that could not be used, and why (the feed goes on).
    Skipped {
        line: u64,
        message: String,
    },
}

/// The race's feed of lines.
pub struct LineFeed {
    name: String,
    scenario: Scenario,
    brake: BrakeMode,
    reader: Option<LogLineReader>,
    follower: Option<Follower>,
    line_no: u64,
    /// A finished log played at this multiple of real time (0: at once).
    replay_speed: Option<f64>,
    /// Wall time and log time of the first sample played.
    pace: Option<(Instant, f64)>,
}

impl LineFeed {
    /// A feed for the race of `scenario` from the source called `name`; with
    /// `map`, the columns are known before the first line (a logger without a
    /// header), else the first line is the header.
    pub fn new(
        name: &str,
        scenario: &Scenario,
        brake: BrakeMode,
        map: Option<&ColumnMap>,
        replay_speed: Option<f64>,
    ) -> Result<Self, ModelError> {
        let mut feed = Self {
            name: name.to_string(),
            scenario: scenario.clone(),
            brake,
            reader: None,
            follower: None,
            line_no: 0,
            replay_speed,
            pace: None,
        };
        if let Some(m) = map {
            feed.start(LogLineReader::mapped(name, m)?);
        }
        Ok(feed)
    }

    /// The reader's columns are known: the plan to follow is solved.
    fn start(&mut self, reader: LogLineReader) {
        let power = reader.power();
        self.reader = Some(reader);
        self.follower = Some(Follower::new(
            &self.scenario,
            self.brake,
            DpSettings::default(),
            power,
        ));
    }

    /// Whether the race is over.
    pub fn finished(&self) -> bool {
        self.follower.as_ref().is_some_and(Follower::finished)
    }

    /// A re-plan of the rest of the race from the last sample.
    pub fn replan_now(&mut self) -> Option<Replanned> {
        self.follower.as_mut().and_then(Follower::replan_now)
    }

    /// The next line.
    pub fn line(&mut self, line: &str) -> Vec<Said> {
        self.line_no += 1;
        let skipped = |line: u64, message: String| vec![Said::Skipped { line, message }];
        let Some(reader) = self.reader.as_mut() else {
            if line.trim().is_empty() || line.trim_start().starts_with('#') {
                return Vec::new();
            }
            return match LogLineReader::new(&self.name, line) {
                Ok(r) => {
                    self.start(r);
                    Vec::new()
                }
                Err(e) => skipped(self.line_no, format!("{e} (waiting for the header line)")),
            };
        };
        let sample = match reader.read(line) {
            Ok(Some(s)) => s,
            Ok(None) => return Vec::new(),
            Err(e) => return skipped(self.line_no, e.to_string()),
        };
        if let Some(x) = self.replay_speed.filter(|&x| x > 0.0) {
            let (wall0, t0) = *self.pace.get_or_insert((Instant::now(), sample.t_s));
            let due = Duration::from_secs_f64(((sample.t_s - t0) / x).max(0.0));
            if let Some(wait) = due.checked_sub(wall0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        let Some(f) = self.follower.as_mut() else {
            return Vec::new();
        };
        match f.feed(&sample) {
            Ok(events) => events.into_iter().map(Said::Event).collect(),
            Err(e) => skipped(self.line_no, e.to_string()),
        }
    }
}
