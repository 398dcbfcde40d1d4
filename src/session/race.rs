//! The Race tab's state with no UI in it: a race followed from telemetry (a log
//! file, replayed or as it grows, or an MQTT topic) on a thread of its own, its
//! events collected into what the pit wall shows ([`RaceView`]).

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::Duration;

use crate::io::log_csv::ColumnMap;
use crate::io::telemetry::{FileSource, MqttSource, Next, Source};
use crate::live::feed::{LineFeed, Said};
use crate::live::follow::{Event, Finished, LapDone, Position, Replanned};
use crate::model::Scenario;
use crate::sim::BrakeMode;

/// The notices kept (newest first).
const NOTICES: usize = 50;

/// What the feed thread tells.
enum FeedMsg {
    Event(Event),
    Notice(String),
    Ended(String),
}

/// A race followed on its own thread.
struct Feed {
    rx: Receiver<FeedMsg>,
    stop: Arc<AtomicBool>,
    replan: Arc<AtomicBool>,
}

/// Where the telemetry comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum RaceSource {
    /// A log file: replayed at a multiple of real time (0: as fast as it can), or
    /// followed as it grows (`None`).
    File {
        path: String,
        replay_speed: Option<f64>,
    },
    Mqtt {
        broker: String,
        topic: String,
    },
}

/// What the Race tab's fields hold.
#[derive(Debug, Clone, PartialEq)]
pub struct RaceForm {
    pub path: String,
    /// Follow the file as it grows (else replay it at `replay_speed`).
    pub as_it_grows: bool,
    pub replay_speed: f64,
    pub broker: String,
    pub topic: String,
    /// The logger's column map (`time=1,distance_m=2,…`) for a logger that
    /// writes no header; empty: the first line is the header.
    pub columns: String,
}

impl Default for RaceForm {
    fn default() -> Self {
        Self {
            path: String::new(),
            as_it_grows: true,
            replay_speed: 0.0,
            broker: "127.0.0.1:1883".into(),
            topic: "car/log".into(),
            columns: String::new(),
        }
    }
}

/// Why a race cannot be followed.
#[derive(Debug, thiserror::Error)]
pub enum FollowError {
    #[error("type the path of the logger's CSV first")]
    NoPath,
    #[error("cannot open the log {path}: {source}")]
    Open {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Broker(#[from] crate::io::telemetry::BrokerAddressError),
    #[error(transparent)]
    Columns(#[from] crate::model::ModelError),
}

/// The pit wall: the race as the telemetry says so far.
#[derive(Default)]
pub struct RaceView {
    pub form: RaceForm,
    feed: Option<Feed>,
    /// What is followed, for the panel.
    pub following: Option<String>,
    pub position: Option<Position>,
    pub laps: Vec<LapDone>,
    pub replan: Option<Replanned>,
    pub finish: Option<Finished>,
    /// Connection news and skipped lines, newest first.
    pub notices: VecDeque<String>,
    /// The race-time limit of the race followed, s.
    pub limit_s: f64,
    pub laps_in_race: usize,
}

impl RaceView {
    /// Starts following `source` for the race of `scenario` (anything followed
    /// before is stopped); `wake` is called when there is news.
    pub fn start(
        &mut self,
        source: RaceSource,
        scenario: &Scenario,
        regen: bool,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> Result<(), FollowError> {
        self.stop();
        let map = match self.form.columns.trim() {
            "" => None,
            spec => Some(ColumnMap::parse(spec)?),
        };
        let (name, src): (String, Box<dyn Source>) = match &source {
            RaceSource::File { path, .. } if path.trim().is_empty() => {
                return Err(FollowError::NoPath);
            }
            RaceSource::File { path, replay_speed } => {
                let file = std::fs::File::open(path).map_err(|source| FollowError::Open {
                    path: path.clone(),
                    source,
                })?;
                (
                    path.clone(),
                    Box::new(FileSource::new(file, replay_speed.is_none())),
                )
            }
            RaceSource::Mqtt { broker, topic } => (
                format!("mqtt://{broker}/{topic}"),
                Box::new(MqttSource::connect(broker, topic)?),
            ),
        };
        let replay_speed = match source {
            RaceSource::File { replay_speed, .. } => replay_speed,
            RaceSource::Mqtt { .. } => None,
        };
        *self = Self {
            form: std::mem::take(&mut self.form),
            following: Some(name.clone()),
            limit_s: scenario.race_time_max_s(),
            laps_in_race: scenario.race.laps,
            ..Self::default()
        };
        let (tx, rx) = channel();
        let stop = Arc::new(AtomicBool::new(false));
        let replan = Arc::new(AtomicBool::new(false));
        let feed = FeedThread {
            name,
            scenario: scenario.clone(),
            brake: BrakeMode::with_regen(regen),
            map,
            replay_speed,
            stop: stop.clone(),
            replan: replan.clone(),
        };
        std::thread::spawn(move || {
            let send = |m: FeedMsg| {
                let ok = tx.send(m).is_ok();
                wake();
                ok
            };
            feed.run(src, &send);
        });
        self.feed = Some(Feed { rx, stop, replan });
        Ok(())
    }

    /// Stops following (what was seen stays on screen).
    pub fn stop(&mut self) {
        if let Some(f) = self.feed.take() {
            f.stop.store(true, Ordering::Relaxed);
        }
    }

    /// Whether a race is being followed.
    pub fn active(&self) -> bool {
        self.feed.is_some()
    }

    /// Asks for a re-plan of the rest of the race from the last sample.
    pub fn replan_now(&mut self) {
        if let Some(f) = &self.feed {
            f.replan.store(true, Ordering::Relaxed);
        }
    }

    /// Collects the feed's news; how soon to look again while it runs.
    pub fn tick(&mut self) -> Option<Duration> {
        loop {
            let got = self.feed.as_ref()?.rx.try_recv();
            match got {
                Ok(FeedMsg::Event(e)) => match e {
                    Event::Position(p) => self.position = Some(p),
                    Event::Lap(l) => self.laps.push(l),
                    Event::Replan(r) => self.replan = Some(r),
                    Event::Finish(f) => self.finish = Some(f),
                },
                Ok(FeedMsg::Notice(n)) => self.notice(n),
                Ok(FeedMsg::Ended(n)) => {
                    self.notice(n);
                    self.feed = None;
                    return None;
                }
                Err(TryRecvError::Empty) => return Some(Duration::from_millis(200)),
                Err(TryRecvError::Disconnected) => {
                    self.feed = None;
                    return None;
                }
            }
        }
    }

    fn notice(&mut self, n: String) {
        self.notices.push_front(n);
        self.notices.truncate(NOTICES);
    }
}

/// The thread's side: the source read, the follower fed.
struct FeedThread {
    name: String,
    scenario: Scenario,
    brake: BrakeMode,
    /// The columns of a logger without a header.
    map: Option<ColumnMap>,
    replay_speed: Option<f64>,
    stop: Arc<AtomicBool>,
    replan: Arc<AtomicBool>,
}

impl FeedThread {
    fn run(self, mut src: Box<dyn Source>, send: &dyn Fn(FeedMsg) -> bool) {
        let mut feed = match LineFeed::new(
            &self.name,
            &self.scenario,
            self.brake,
            self.map.as_ref(),
            self.replay_speed,
        ) {
            Ok(f) => f,
            Err(e) => {
                send(FeedMsg::Ended(e.to_string()));
                return;
            }
        };
        while !self.stop.load(Ordering::Relaxed) {
            if self.replan.swap(false, Ordering::Relaxed)
                && let Some(r) = feed.replan_now()
                && !send(FeedMsg::Event(Event::Replan(r)))
            {
                return;
            }
            let line = match src.next() {
                Next::Line(l) => l,
                Next::Idle => continue,
                Next::End => {
                    send(FeedMsg::Ended("the telemetry ended".into()));
                    return;
                }
                Next::Connection(m) => {
                    if !send(FeedMsg::Notice(m)) {
                        return;
                    }
                    continue;
                }
            };
            for said in feed.line(&line) {
                let msg = match said {
                    Said::Event(e) => FeedMsg::Event(e),
                    Said::Skipped { line, message } => {
                        FeedMsg::Notice(format!("skipped line {line}: {message}"))
                    }
                };
                if !send(msg) {
                    return;
                }
            }
            if feed.finished() {
                send(FeedMsg::Ended("the race is over".into()));
                return;
            }
        }
    }
}
