//! `walker serve`: the walker in a browser. The binary serves one page (plain HTML and
//! JavaScript drawing with Canvas2D, nothing fetched from elsewhere) and runs one simulation
//! per browser tab in the server, each a [`crate::viewer::live::Live`], the model behind the
//! window: the same mouse spring, push button, sliders, selectors, pause and timeline. The
//! page talks to its session over a WebSocket ([`websocket`], [`protocol`]).
//!
//! Safe by default: it binds to 127.0.0.1 unless told otherwise, and says when it is reachable
//! from the network; it serves three fixed paths and reads no file a message names; every
//! message is validated, the size of one is capped and a flood is rate-limited
//! ([`protocol`]); the sessions are capped by `--max-sessions`, and so are the connections
//! waiting for their request.

pub mod feet;
pub mod follow;
pub mod page;
pub mod places;
pub mod protocol;
pub mod session;
pub mod views;
pub mod websocket;

use anyhow::{Context, Result};
use page::{INDEX_HTML, WALKER_JS};
use places::{Counter, Slot};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::time::Duration;
use walker_sim::control::Scenario;

/// The largest request head read (bytes), and how long a client has to send it.
const MAX_REQUEST: usize = 8 * 1024;
const REQUEST_DEADLINE: Duration = Duration::from_secs(10);

/// What `walker serve` was asked for.
#[derive(Debug, Clone)]
pub struct Options {
    pub bind: SocketAddr,
    pub scenario: Scenario,
    pub max_sessions: usize,
}

/// Binds, prints the URL, and serves until killed.
pub fn serve(options: Options, out: &mut dyn Write) -> Result<()> {
    let listener = TcpListener::bind(options.bind)
        .with_context(|| format!("--bind {}: cannot listen", options.bind))?;
    serve_on(listener, options, out)
}

/// Serves on a bound listener until killed (the page's goldens bind their own port).
pub fn serve_on(listener: TcpListener, options: Options, out: &mut dyn Write) -> Result<()> {
    let addr = listener.local_addr()?;
    writeln!(out, "walker serve: open http://{addr}/ in a browser")?;
    if addr.ip().is_loopback() {
        writeln!(
            out,
            "only this machine can connect (--bind 0.0.0.0:{} for a class on the network)",
            addr.port()
        )?;
    } else {
        writeln!(
            out,
            "reachable from the network: anyone who can reach this machine at port {} can open a session",
            addr.port()
        )?;
    }
    writeln!(out, "at most {} sessions at once", options.max_sessions)?;
    // Serving goes on if nobody reads the output any more.
    let _ = out.flush();
    let sessions = Arc::new(Counter::default());
    let connections = Arc::new(Counter::default());
    let options = Arc::new(options);
    let board = follow::Board::default();
    let followers = Arc::new(Counter::default());
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        // Connections still sending their request: bounded, so slow clients cannot pile up.
        let Some(waiting) = connections.take(4 * options.max_sessions + 8) else {
            continue;
        };
        let places = Places {
            sessions: sessions.clone(),
            followers: followers.clone(),
            board: board.clone(),
        };
        let options = options.clone();
        std::thread::spawn(move || handle(stream, waiting, &options, &places));
    }
    Ok(())
}

/// What the connections share: the sessions' and followers' places, and the board of
/// sessions to follow.
struct Places {
    sessions: Arc<Counter>,
    followers: Arc<Counter>,
    board: follow::Board,
}

/// One connection: the page, its script, or a session's (or a follower's) WebSocket.
fn handle(mut stream: TcpStream, waiting: Slot, options: &Options, places: &Places) {
    let _ = stream.set_read_timeout(Some(Duration::from_secs(2)));
    let _ = stream.set_write_timeout(Some(Duration::from_secs(10)));
    let Some(request) = read_request(&mut stream) else {
        return;
    };
    match (request.method.as_str(), request.path.as_str()) {
        ("GET", "/" | "/index.html") => {
            respond(&mut stream, 200, "text/html; charset=utf-8", INDEX_HTML)
        }
        ("GET", "/walker.js") => respond(
            &mut stream,
            200,
            "text/javascript; charset=utf-8",
            WALKER_JS,
        ),
        ("GET", "/favicon.ico") => respond(&mut stream, 204, "image/x-icon", ""),
        // Another site's page may not open sessions here (browsers always send Origin).
        ("GET", "/ws") if !request.same_origin => respond(
            &mut stream,
            403,
            "text/plain",
            "only this server's page may connect\n",
        ),
        ("GET", "/ws") => match request.websocket_key {
            Some(key) => {
                drop(waiting);
                let reply = format!(
                    "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
                     Sec-WebSocket-Accept: {}\r\n\r\n",
                    websocket::accept_key(&key)
                );
                if stream.write_all(reply.as_bytes()).is_err() {
                    return;
                }
                // A follower only forwards frames: it can wait longer for its page.
                let poll = match request.follow {
                    Some(_) => session::FOLLOWER_POLL,
                    None => session::POLL,
                };
                let Ok(ws) = websocket::WebSocket::new(stream, poll) else {
                    return;
                };
                match request.follow {
                    Some(id) => session::follow(
                        ws,
                        &places.board,
                        id,
                        places.followers.take(8 * options.max_sessions),
                    ),
                    None => session::run(
                        ws,
                        &options.scenario,
                        places.sessions.take(options.max_sessions),
                        options.max_sessions,
                        &places.board,
                        request.at.as_deref(),
                    ),
                }
            }
            None => respond(
                &mut stream,
                400,
                "text/plain",
                "a WebSocket upgrade is expected here\n",
            ),
        },
        ("GET", _) => respond(&mut stream, 404, "text/plain", "not found\n"),
        _ => respond(&mut stream, 405, "text/plain", "only GET\n"),
    }
}

/// What a request asked for.
struct Request {
    method: String,
    path: String,
    /// `Sec-WebSocket-Key` of an upgrade request.
    websocket_key: Option<String>,
    /// `?follow=N`: the session to watch.
    follow: Option<u64>,
    /// `?at=T`: start paused at simulated time T (checked by the session).
    at: Option<String>,
    /// No `Origin`, or `http://` and the request's own `Host`.
    same_origin: bool,
}

/// Reads and parses a request head (httparse), at most [`MAX_REQUEST`] bytes.
fn read_request(stream: &mut TcpStream) -> Option<Request> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 1024];
    // The whole head within the deadline: a client that trickles bytes cannot hold its
    // place (each read waits at most the stream's read timeout).
    let deadline = std::time::Instant::now() + REQUEST_DEADLINE;
    loop {
        if std::time::Instant::now() > deadline {
            return None;
        }
        let n = stream.read(&mut chunk).ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
        let mut headers = [httparse::EMPTY_HEADER; 32];
        let mut req = httparse::Request::new(&mut headers);
        match req.parse(&buf) {
            Ok(httparse::Status::Complete(_)) => {
                let header = |name: &str| {
                    req.headers
                        .iter()
                        .find(|h| h.name.eq_ignore_ascii_case(name))
                        .and_then(|h| std::str::from_utf8(h.value).ok())
                        .map(str::to_string)
                };
                let upgrade =
                    header("upgrade").is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
                let (path, query) = req.path?.split_once('?').unwrap_or((req.path?, ""));
                let follow = query
                    .split('&')
                    .find_map(|kv| kv.strip_prefix("follow="))
                    // No session has number 0: a garbled number follows nothing.
                    .map(|n| n.parse().unwrap_or(0));
                let at = query
                    .split('&')
                    .find_map(|kv| kv.strip_prefix("at="))
                    .map(str::to_string);
                let same_origin = match (header("origin"), header("host")) {
                    (None, _) => true,
                    (Some(origin), Some(host)) => origin == format!("http://{host}"),
                    (Some(_), None) => false,
                };
                return Some(Request {
                    method: req.method?.to_string(),
                    path: path.to_string(),
                    websocket_key: header("sec-websocket-key").filter(|_| upgrade),
                    follow,
                    at,
                    same_origin,
                });
            }
            Ok(httparse::Status::Partial) if buf.len() < MAX_REQUEST => continue,
            _ => {
                respond(stream, 400, "text/plain", "bad request\n");
                return None;
            }
        }
    }
}

/// A whole response; the page may load only what this server serves.
fn respond(stream: &mut TcpStream, status: u16, content_type: &str, body: &str) {
    let reason = match status {
        200 => "OK",
        204 => "No Content",
        403 => "Forbidden",
        400 => "Bad Request",
        404 => "Not Found",
        _ => "Method Not Allowed",
    };
    let head = format!(
        "HTTP/1.1 {status} {reason}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
         Content-Security-Policy: default-src 'self'; connect-src 'self'; style-src 'self' 'unsafe-inline'\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body.as_bytes());
}
