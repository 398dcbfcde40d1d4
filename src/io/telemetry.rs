//! Telemetry sources: lines of a logger's CSV as they come, from a file as it
//! grows (as `tail -f` reads it), standard input, or an MQTT topic (one line per
//! message; the client reconnects after a dropped connection and subscribes
//! again). Used by `race follow` and the app's Race tab.

use std::io::{BufRead, BufReader, Read};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::Duration;

/// How long a source waits for a line before saying it is idle.
const POLL: Duration = Duration::from_millis(200);
/// How long the MQTT source waits before reconnecting after a dropped connection.
const RECONNECT: Duration = Duration::from_secs(1);

/// What a source gives next.
pub enum Next {
    Line(String),
    /// Nothing for now.
    Idle,
    /// Nothing more will come.
    End,
    /// News of the connection (lost, back).
    Connection(String),
}

/// Lines from somewhere.
pub trait Source: Send {
    /// The next line, or why there is none now.
    fn next(&mut self) -> Next;
}

/// A file read to its end and then, with `tail`, watched for more (as `tail -f`).
pub struct FileSource<R> {
    reader: BufReader<R>,
    tail: bool,
    /// A line written in part (no newline yet).
    partial: String,
}

impl<R: Read> FileSource<R> {
    /// Lines of `reader`; with `tail`, its end is waited at for more.
    pub fn new(reader: R, tail: bool) -> Self {
        Self {
            reader: BufReader::new(reader),
            tail,
            partial: String::new(),
        }
    }
}

impl<R: Read + Send> Source for FileSource<R> {
    fn next(&mut self) -> Next {
        let mut buf = String::new();
        match self.reader.read_line(&mut buf) {
            Ok(0) if self.tail => {
                std::thread::sleep(POLL);
                Next::Idle
            }
            Ok(0) => {
                if self.partial.is_empty() {
                    Next::End
                } else {
                    Next::Line(std::mem::take(&mut self.partial))
                }
            }
            Ok(_) if !buf.ends_with('\n') && self.tail => {
                self.partial.push_str(&buf);
                Next::Idle
            }
            Ok(_) => {
                let mut line = std::mem::take(&mut self.partial);
                line.push_str(&buf);
                Next::Line(line)
            }
            Err(e) => Next::Connection(format!("read error: {e}")),
        }
    }
}

/// A broker address that is not HOST:PORT.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("expected HOST:PORT, found '{0}'")]
pub struct BrokerAddressError(pub String);

/// An MQTT subscription: one CSV line per message; the client reconnects after a
/// dropped connection and subscribes again.
pub struct MqttSource {
    lines: Receiver<Next>,
}

impl MqttSource {
    /// Subscribes to `topic` on `broker` (HOST:PORT).
    pub fn connect(broker: &str, topic: &str) -> Result<Self, BrokerAddressError> {
        let (host, port) = broker
            .rsplit_once(':')
            .and_then(|(h, p)| Some((h.to_string(), p.parse::<u16>().ok()?)))
            .ok_or_else(|| BrokerAddressError(broker.to_string()))?;
        let mut options =
            rumqttc::MqttOptions::new(format!("ecolap-follow-{}", std::process::id()), host, port);
        options.set_keep_alive(Duration::from_secs(5));
        let (client, mut connection) = rumqttc::Client::new(options, 256);
        let (tx, rx) = channel();
        let topic = topic.to_string();
        std::thread::spawn(move || {
            for notification in connection.iter() {
                let next = match notification {
                    // (A new connection has no subscription: subscribe on every one.)
                    Ok(rumqttc::Event::Incoming(rumqttc::Packet::ConnAck(_))) => {
                        match client.try_subscribe(&topic, rumqttc::QoS::AtLeastOnce) {
                            Err(e) => Next::Connection(format!("cannot subscribe to {topic}: {e}")),
                            Ok(()) => continue,
                        }
                    }
                    Ok(rumqttc::Event::Incoming(rumqttc::Packet::SubAck(_))) => {
                        Next::Connection(format!("connected, subscribed to {topic}"))
                    }
                    Ok(rumqttc::Event::Incoming(rumqttc::Packet::Publish(p))) => {
                        Next::Line(String::from_utf8_lossy(&p.payload).into_owned())
                    }
                    Ok(_) => continue,
                    Err(e) => {
                        std::thread::sleep(RECONNECT);
                        Next::Connection(format!("connection lost ({e}); reconnecting"))
                    }
                };
                if tx.send(next).is_err() {
                    return;
                }
            }
        });
        Ok(Self { lines: rx })
    }
}

impl Source for MqttSource {
    fn next(&mut self) -> Next {
        match self.lines.recv_timeout(POLL) {
            Ok(n) => n,
            Err(RecvTimeoutError::Timeout) => Next::Idle,
            Err(RecvTimeoutError::Disconnected) => Next::End,
        }
    }
}
