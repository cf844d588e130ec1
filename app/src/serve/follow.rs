//! Follow mode: students watch the teacher's session live. Every session is on the board
//! under its number; a tab opened at `/?follow=N` receives session N's frames instead of
//! running its own, and a late joiner first gets the session's `hello`, the last
//! [`HISTORY`] frames (so its plots start full, as MeshCat replays its scene to a new
//! viewer), then every frame from then on. Followers send nothing that changes the session.

use std::collections::{HashMap, VecDeque};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};

/// Frames a late joiner gets first: ten seconds at 60 frames a second.
pub const HISTORY: usize = 600;
/// Frames queued for a follower that reads too slowly; past them it misses frames.
const QUEUE: usize = 120;

/// One session's broadcast: its hello, the latest of each kind of message that stands until
/// replaced (the teaching views' curves, the plots' history), its recent frames, its
/// followers.
#[derive(Default)]
struct Channel {
    hello: String,
    standing: Vec<(&'static str, String)>,
    recent: VecDeque<String>,
    followers: Vec<SyncSender<String>>,
}

impl Channel {
    /// To every follower; one gone is dropped, one too slow skips the message.
    fn send(&mut self, message: &str) {
        self.followers
            .retain(|f| match f.try_send(message.to_string()) {
                Ok(()) | Err(TrySendError::Full(_)) => true,
                Err(TrySendError::Disconnected(_)) => false,
            });
    }
}

/// The sessions being broadcast, by number.
#[derive(Default, Clone)]
pub struct Board {
    next: Arc<Mutex<u64>>,
    channels: Arc<Mutex<HashMap<u64, Channel>>>,
}

/// A session's place on the board; it leaves the board when dropped (its followers' channels
/// close).
pub struct Broadcast {
    board: Board,
    pub id: u64,
}

impl Board {
    /// Puts a new session on the board, with the hello a follower gets first.
    pub fn open(&self, hello: String) -> Broadcast {
        let id = {
            let mut next = self.next.lock().unwrap_or_else(|e| e.into_inner());
            *next += 1;
            *next
        };
        self.channels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(
                id,
                Channel {
                    hello,
                    ..Channel::default()
                },
            );
        Broadcast {
            board: self.clone(),
            id,
        }
    }

    /// Follows session `id`: its hello and recent frames, and a receiver of the frames to
    /// come; `None` if there is no such session.
    pub fn follow(&self, id: u64) -> Option<(Vec<String>, Receiver<String>)> {
        let mut channels = self.channels.lock().unwrap_or_else(|e| e.into_inner());
        let channel = channels.get_mut(&id)?;
        let (tx, rx) = sync_channel(QUEUE);
        channel.followers.push(tx);
        let mut first = vec![channel.hello.clone()];
        first.extend(channel.standing.iter().map(|(_, m)| m.clone()));
        first.extend(channel.recent.iter().cloned());
        Some((first, rx))
    }

    /// Sessions on the board.
    pub fn sessions(&self) -> usize {
        self.channels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }
}

impl Broadcast {
    /// Sends a frame to the followers (a follower gone or too slow is dropped or skips it)
    /// and keeps it for late joiners.
    pub fn publish(&self, frame: &str) {
        self.with_channel(|channel| {
            if channel.recent.len() == HISTORY {
                channel.recent.pop_front();
            }
            channel.recent.push_back(frame.to_string());
            channel.send(frame);
        });
    }

    /// Sends a message that stands until the next of its `kind` replaces it (the curves of
    /// the gait followed, the plots' history): a late joiner gets the latest of each kind
    /// after the hello, whenever it was sent.
    pub fn retain(&self, kind: &'static str, message: &str) {
        self.with_channel(|channel| {
            match channel.standing.iter_mut().find(|(k, _)| *k == kind) {
                Some((_, m)) => *m = message.to_string(),
                None => channel.standing.push((kind, message.to_string())),
            }
            channel.send(message);
        });
    }

    /// A new hello (the tab switched robots): the followers get it now, and late joiners
    /// first; what stood for the robot before (its curves, its history, its frames) goes.
    pub fn hello(&self, hello: &str) {
        self.with_channel(|channel| {
            channel.hello = hello.to_string();
            channel.standing.clear();
            channel.recent.clear();
            channel.send(hello);
        });
    }

    fn with_channel(&self, f: impl FnOnce(&mut Channel)) {
        let mut channels = self
            .board
            .channels
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some(channel) = channels.get_mut(&self.id) {
            f(channel);
        }
    }

    /// How many tabs follow this session.
    pub fn followers(&self) -> usize {
        self.board
            .channels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&self.id)
            .map_or(0, |c| c.followers.len())
    }
}

impl Drop for Broadcast {
    fn drop(&mut self) {
        self.board
            .channels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&self.id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_joiner_gets_the_hello_and_the_recent_frames_then_the_rest() {
        let board = Board::default();
        let session = board.open("hello".into());
        for i in 0..HISTORY + 5 {
            session.publish(&format!("frame {i}"));
        }
        session.retain("views", "old views");
        session.retain("history", "history");
        session.retain("views", "views");
        let (first, rx) = board.follow(session.id).unwrap();
        assert_eq!(first.len(), 3 + HISTORY);
        assert_eq!(
            (first[0].as_str(), first[1].as_str(), first[2].as_str()),
            ("hello", "views", "history")
        );
        assert_eq!(first[3], "frame 5");
        assert_eq!(session.followers(), 1);
        session.publish("next");
        assert_eq!(rx.recv().unwrap(), "next");
        // Another robot: a new hello for the followers now and for late joiners, and nothing
        // of the robot before.
        session.hello("hello 2");
        assert_eq!(rx.recv().unwrap(), "hello 2");
        assert_eq!(board.follow(session.id).unwrap().0, ["hello 2"]);
        // The session ends: it leaves the board, and the follower's channel closes.
        let id = session.id;
        drop(session);
        assert!(rx.recv().is_err());
        assert!(board.follow(id).is_none());
        assert_eq!(board.sessions(), 0);
    }
}
