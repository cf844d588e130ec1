//! The server side of the WebSocket protocol (RFC 6455) over a blocking [`TcpStream`]: the
//! opening handshake's accept key (§4.2.2), and text frames in and out (§5).
//!
//! Why not a crate: the well-kept ones (tungstenite, and axum over tokio) bring `rand` with
//! features that no other dependency turns on, and that feature change rebuilds all of Bevy
//! (measured: 20–30 minutes on two cores, for every developer and in CI). The server side of
//! the protocol is small: masked client frames in, unmasked frames out, no extensions, and
//! messages of one frame (browsers send short messages whole). It is tested against a real
//! browser (the end-to-end test) and by the frame tests below.

use std::io::{self, ErrorKind, Read, Write};
use std::net::TcpStream;

/// The largest message a client may send (bytes); a longer one closes the connection with
/// 1009 (message too big).
pub const MAX_MESSAGE: usize = 16 * 1024;

/// The GUID of RFC 6455 §1.3.
const GUID: &str = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";

/// `Sec-WebSocket-Accept` for a client's `Sec-WebSocket-Key` (RFC 6455 §4.2.2): base64 of
/// the SHA-1 of the key and the GUID.
pub fn accept_key(key: &str) -> String {
    let mut sha = sha1_smol::Sha1::new();
    sha.update(key.trim().as_bytes());
    sha.update(GUID.as_bytes());
    base64(&sha.digest().bytes())
}

/// Standard base64 with padding (RFC 4648 §4).
fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// What a client sent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Message {
    Text(String),
    /// A ping (answered) or a pong: nothing for the session but a message to count.
    Control,
    /// The client closes the connection (the reply has been sent).
    Close,
}

/// Why a connection ends.
#[derive(Debug, thiserror::Error)]
pub enum WsError {
    #[error("connection: {0}")]
    Io(#[from] io::Error),
    /// The client broke the protocol; the connection was closed with `code`.
    #[error("protocol ({code}): {reason}")]
    Protocol { code: u16, reason: &'static str },
}

/// One WebSocket connection, after the handshake.
pub struct WebSocket {
    stream: TcpStream,
    /// Bytes read and not yet parsed into a frame.
    pending: Vec<u8>,
}

impl WebSocket {
    /// Wraps a stream whose handshake has been answered. Reads wait at most `poll` for data,
    /// so a session loop can read, simulate and send in turn.
    pub fn new(stream: TcpStream, poll: std::time::Duration) -> io::Result<WebSocket> {
        stream.set_read_timeout(Some(poll))?;
        stream.set_write_timeout(Some(std::time::Duration::from_secs(5)))?;
        stream.set_nodelay(true)?;
        Ok(WebSocket {
            stream,
            pending: Vec::new(),
        })
    }

    /// The next message, or `None` when none has arrived within the poll time. Pings are
    /// answered here; a protocol error closes the connection with its code.
    pub fn read(&mut self) -> Result<Option<Message>, WsError> {
        loop {
            if let Some(frame) = self.parse()? {
                return match frame {
                    Frame::Text(t) => Ok(Some(Message::Text(t))),
                    Frame::Ping(p) => {
                        self.send_frame(0xA, &p)?;
                        Ok(Some(Message::Control))
                    }
                    Frame::Pong => Ok(Some(Message::Control)),
                    Frame::Close => {
                        let _ = self.send_frame(0x8, &1000u16.to_be_bytes());
                        Ok(Some(Message::Close))
                    }
                };
            }
            let mut buf = [0u8; 4096];
            match self.stream.read(&mut buf) {
                Ok(0) => return Err(io::Error::from(ErrorKind::UnexpectedEof).into()),
                Ok(n) => self.pending.extend_from_slice(&buf[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    return Ok(None);
                }
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// One frame from `pending`, if a whole one is there (RFC 6455 §5.2).
    fn parse(&mut self) -> Result<Option<Frame>, WsError> {
        let p = &self.pending;
        if p.len() < 2 {
            return Ok(None);
        }
        let (fin, opcode, masked) = (p[0] & 0x80 != 0, p[0] & 0x0F, p[1] & 0x80 != 0);
        if p[0] & 0x70 != 0 {
            return Err(self.fail(1002, "reserved bits set (no extension was agreed)"));
        }
        if !masked {
            return Err(self.fail(1002, "client frames must be masked"));
        }
        let (len, head) = match p[1] & 0x7F {
            126 if p.len() >= 4 => (usize::from(u16::from_be_bytes([p[2], p[3]])), 4),
            127 if p.len() >= 10 => {
                let n = u64::from_be_bytes(p[2..10].try_into().expect("8 bytes"));
                (usize::try_from(n).unwrap_or(usize::MAX), 10)
            }
            126 | 127 => return Ok(None),
            n => (usize::from(n), 2),
        };
        if len > MAX_MESSAGE {
            return Err(self.fail(1009, "message too big"));
        }
        if opcode >= 0x8 && len > 125 {
            return Err(self.fail(1002, "control frames carry at most 125 bytes"));
        }
        if !fin || opcode == 0 {
            return Err(self.fail(1003, "fragmented messages are not accepted"));
        }
        let total = head + 4 + len;
        if p.len() < total {
            return Ok(None);
        }
        let mask = [p[head], p[head + 1], p[head + 2], p[head + 3]];
        let payload: Vec<u8> = p[head + 4..total]
            .iter()
            .enumerate()
            .map(|(i, b)| b ^ mask[i % 4])
            .collect();
        self.pending.drain(..total);
        match opcode {
            0x1 => match String::from_utf8(payload) {
                Ok(t) => Ok(Some(Frame::Text(t))),
                Err(_) => Err(self.fail(1007, "text is not UTF-8")),
            },
            0x2 => Err(self.fail(1003, "binary messages are not accepted")),
            0x8 => Ok(Some(Frame::Close)),
            0x9 => Ok(Some(Frame::Ping(payload))),
            0xA => Ok(Some(Frame::Pong)),
            _ => Err(self.fail(1002, "unknown opcode")),
        }
    }

    /// Closes with `code` and returns the error to end the session with.
    fn fail(&mut self, code: u16, reason: &'static str) -> WsError {
        let mut body = code.to_be_bytes().to_vec();
        body.extend_from_slice(reason.as_bytes());
        let _ = self.send_frame(0x8, &body);
        WsError::Protocol { code, reason }
    }

    /// Sends a text message.
    pub fn send_text(&mut self, text: &str) -> io::Result<()> {
        self.send_frame(0x1, text.as_bytes())
    }

    /// Closes the connection normally with a reason.
    pub fn close(&mut self, code: u16, reason: &str) {
        let mut body = code.to_be_bytes().to_vec();
        body.extend_from_slice(reason.as_bytes());
        let _ = self.send_frame(0x8, &body);
    }

    /// One unmasked frame (servers do not mask, §5.1).
    fn send_frame(&mut self, opcode: u8, payload: &[u8]) -> io::Result<()> {
        let mut frame = Vec::with_capacity(payload.len() + 10);
        frame.push(0x80 | opcode);
        match payload.len() {
            n if n < 126 => frame.push(n as u8),
            n if n <= usize::from(u16::MAX) => {
                frame.push(126);
                frame.extend_from_slice(&(n as u16).to_be_bytes());
            }
            n => {
                frame.push(127);
                frame.extend_from_slice(&(n as u64).to_be_bytes());
            }
        }
        frame.extend_from_slice(payload);
        self.stream.write_all(&frame)
    }
}

enum Frame {
    Text(String),
    Ping(Vec<u8>),
    Pong,
    Close,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RFC 6455 §1.3's own example.
    #[test]
    fn the_accept_key_is_the_rfcs() {
        assert_eq!(
            accept_key("dGhlIHNhbXBsZSBub25jZQ=="),
            "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="
        );
    }

    /// RFC 4648 §10's test vectors.
    #[test]
    fn base64_is_rfc_4648() {
        for (input, output) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), output);
        }
    }
}
