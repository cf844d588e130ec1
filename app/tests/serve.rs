//! `walker serve` through its protocol, without a browser: the real binary on the loopback
//! interface, a minimal WebSocket client (masked frames, RFC 6455), and what a class of
//! tabs does: sessions of their own up to the cap, a tab that closes freeing its place,
//! hostile messages refused without effect, a push until the walker falls, and the saved run
//! replayed by `walker simulate` to the same fall.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `walker serve` on a free port, killed when dropped.
struct Server {
    child: Child,
    addr: String,
    /// The server's output, kept open.
    _out: BufReader<std::process::ChildStdout>,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_walker"))
            .args(["serve", "--bind", "127.0.0.1:0"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("walker serve starts");
        let mut line = String::new();
        let mut out = BufReader::new(child.stdout.take().unwrap());
        out.read_line(&mut line).unwrap();
        let addr = line
            .split("http://")
            .nth(1)
            .and_then(|s| s.split('/').next())
            .unwrap_or_else(|| panic!("no URL in {line:?}"))
            .to_string();
        Server {
            child,
            addr,
            _out: out,
        }
    }

    fn get(&self, request: &str) -> String {
        let mut s = TcpStream::connect(&self.addr).unwrap();
        s.write_all(request.as_bytes()).unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).unwrap();
        out
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A WebSocket client, as a browser tab.
struct Tab {
    stream: TcpStream,
    pending: Vec<u8>,
}

impl Tab {
    fn open(server: &Server) -> Tab {
        Tab::open_at(server, "/ws")
    }

    fn open_at(server: &Server, path: &str) -> Tab {
        let mut stream = TcpStream::connect(&server.addr).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        write!(
            stream,
            "GET {path} HTTP/1.1\r\nHost: {}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
            server.addr
        )
        .unwrap();
        let mut head = Vec::new();
        let mut byte = [0u8];
        while !head.ends_with(b"\r\n\r\n") {
            stream.read_exact(&mut byte).unwrap();
            head.push(byte[0]);
        }
        let head = String::from_utf8(head).unwrap();
        assert!(head.starts_with("HTTP/1.1 101"), "{head}");
        assert!(
            head.contains("Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo="),
            "{head}"
        );
        Tab {
            stream,
            pending: Vec::new(),
        }
    }

    /// Sends one masked frame.
    fn send_frame(&mut self, opcode: u8, payload: &[u8]) {
        let mask = [0x37, 0xfa, 0x21, 0x3d];
        let mut f = vec![0x80 | opcode];
        match payload.len() {
            n if n < 126 => f.push(0x80 | n as u8),
            n if n < 65536 => {
                f.push(0x80 | 126);
                f.extend_from_slice(&(n as u16).to_be_bytes());
            }
            n => {
                f.push(0x80 | 127);
                f.extend_from_slice(&(n as u64).to_be_bytes());
            }
        }
        f.extend_from_slice(&mask);
        f.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        let _ = self.stream.write_all(&f);
    }

    fn send(&mut self, text: &str) {
        self.send_frame(0x1, text.as_bytes());
    }

    /// The next frame: its opcode and payload (None when the connection ended).
    fn frame(&mut self) -> Option<(u8, Vec<u8>)> {
        loop {
            let p = &self.pending;
            if p.len() >= 2 {
                let (len, head) = match p[1] & 0x7f {
                    126 if p.len() >= 4 => (u16::from_be_bytes([p[2], p[3]]) as usize, 4),
                    127 if p.len() >= 10 => (
                        u64::from_be_bytes(p[2..10].try_into().unwrap()) as usize,
                        10,
                    ),
                    126 | 127 => (usize::MAX, 0),
                    n => (n as usize, 2),
                };
                if len != usize::MAX && p.len() >= head + len {
                    let out = (p[0] & 0x0f, p[head..head + len].to_vec());
                    self.pending.drain(..head + len);
                    return Some(out);
                }
            }
            let mut buf = [0u8; 65536];
            match self.stream.read(&mut buf) {
                Ok(0) | Err(_) => return None,
                Ok(n) => self.pending.extend_from_slice(&buf[..n]),
            }
        }
    }

    /// The `message` of the next message of `kind`.
    fn said(&mut self, kind: &str) -> String {
        let v = self
            .next(kind)
            .unwrap_or_else(|code| panic!("closed ({code})"));
        v["message"].as_str().unwrap().to_string()
    }

    /// The next JSON message of `kind` (frames of other kinds are skipped), or the close code.
    fn next(&mut self, kind: &str) -> Result<serde_json::Value, u16> {
        loop {
            match self.frame() {
                Some((0x1, text)) => {
                    let v: serde_json::Value = serde_json::from_slice(&text).unwrap();
                    if v["type"] == kind {
                        return Ok(v);
                    }
                }
                Some((0x8, body)) => {
                    return Err(body
                        .get(..2)
                        .map_or(1005, |b| u16::from_be_bytes([b[0], b[1]])));
                }
                Some(_) => {}
                None => return Err(1006),
            }
        }
    }
}

#[test]
fn the_page_and_its_script_are_served_and_nothing_else() {
    let server = Server::start(&[]);
    let page = server.get("GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert!(page.starts_with("HTTP/1.1 200 OK"), "{page}");
    assert!(page.contains("<canvas id=\"scene\">") && page.contains("walker.js"));
    assert!(page.contains("Content-Security-Policy: default-src 'self'"));
    let script = server.get("GET /walker.js HTTP/1.1\r\n\r\n");
    assert!(script.contains("text/javascript") && script.contains("new WebSocket"));
    for (request, status) in [
        ("GET /../Cargo.toml HTTP/1.1\r\n\r\n", "404"),
        ("GET /etc/passwd HTTP/1.1\r\n\r\n", "404"),
        ("POST / HTTP/1.1\r\nContent-Length: 0\r\n\r\n", "405"),
        ("GET /ws HTTP/1.1\r\n\r\n", "400"),
        ("garbage\r\n\r\n", "400"),
    ] {
        let reply = server.get(request);
        assert!(
            reply.starts_with(&format!("HTTP/1.1 {status}")),
            "{request:?}: {reply}"
        );
    }
}

/// Each tab has its own session, up to `--max-sessions`; past the cap the tab is told so;
/// a tab that closes frees its place.
#[test]
fn sessions_are_one_per_tab_capped_and_freed() {
    let server = Server::start(&["--max-sessions", "2"]);
    let mut a = Tab::open(&server);
    let mut b = Tab::open(&server);
    let hello = a.next("hello").unwrap();
    assert_eq!(hello["controller"], "mpc");
    assert_eq!(hello["controllers"].as_array().unwrap().len(), 6);
    b.next("hello").unwrap();
    // Two sessions of their own: a paused one stops, the other walks on.
    a.send(r#"{"type":"pause","paused":true}"#);
    let t = |tab: &mut Tab| {
        let mut f = tab.next("frame").unwrap();
        for _ in 0..10 {
            f = tab.next("frame").unwrap();
        }
        f["t"].as_f64().unwrap()
    };
    let (a0, b0) = (t(&mut a), t(&mut b));
    std::thread::sleep(Duration::from_millis(300));
    let (a1, b1) = (t(&mut a), t(&mut b));
    assert_eq!(a0, a1, "the paused session stays");
    assert!(b1 > b0 + 0.1, "the other walks on: {b0} → {b1}");
    // The third tab is told, and closed.
    let mut c = Tab::open(&server);
    let full = c.next("full").unwrap();
    assert!(
        full["message"].as_str().unwrap().contains("all 2 sessions"),
        "{full}"
    );
    assert_eq!(c.next("hello"), Err(1013));
    // A tab closes: its place is free again.
    a.send_frame(0x8, &1000u16.to_be_bytes());
    drop(a);
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let mut d = Tab::open(&server);
        match d.next("hello") {
            Ok(_) => break,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(100)),
            Err(code) => panic!("no session freed: {code}"),
        }
    }
}

/// Hostile messages get an error reply and change nothing; an oversized one closes the
/// connection with 1009, a binary one with 1003.
#[test]
fn hostile_messages_are_refused() {
    let server = Server::start(&[]);
    let mut tab = Tab::open(&server);
    tab.next("hello").unwrap();
    for (message, needle) in [
        ("{", "bad message"),
        (r#"{"type":"mass","scale":1e308}"#, "torso mass scale"),
        (
            r#"{"type":"controller","name":"rm -rf"}"#,
            "unknown controller",
        ),
        (r#"{"type":"drag","x":0,"y":"x"}"#, "bad message"),
        (r#"{"type":"speed","speed":7}"#, "no library gait"),
        (
            r#"{"type":"gait","name":"../Cargo.toml"}"#,
            "no gait `../Cargo.toml`",
        ),
    ] {
        tab.send(message);
        let e = tab.next("error").unwrap();
        assert!(
            e["message"].as_str().unwrap().contains(needle),
            "{message}: {e}"
        );
    }
    // Nothing changed: the controller is the one it was, and the walker walks.
    let f = tab.next("frame").unwrap();
    assert_eq!(f["controller"], "mpc");
    assert!(f["fell"].is_null());
    // A gait of the library, by name, is taken (from the next impact).
    tab.send(r#"{"type":"gait","name":"hzd-0.8.json"}"#);
    while tab.next("frame").unwrap()["gait"] != "hzd-0.8.json" {}
    tab.send(&"x".repeat(20_000));
    assert_eq!(tab.next("frame").err(), Some(1009));
    let mut tab = Tab::open(&server);
    tab.next("hello").unwrap();
    tab.send_frame(0x2, b"\x00\x01");
    assert_eq!(tab.next("frame").err(), Some(1003));
}

/// Drag the torso back until the walker falls, read the banner's reason, save the run: the
/// CLI replays the saved scenario to the same fall.
#[test]
fn a_dragged_fall_saves_a_run_the_cli_replays_to_the_same_fall() {
    let server = Server::start(&[]);
    let mut tab = Tab::open(&server);
    tab.next("hello").unwrap();
    let f = tab.next("frame").unwrap();
    let grab = f["grab"].as_array().unwrap();
    let (x, y) = (grab[0].as_f64().unwrap(), grab[1].as_f64().unwrap());
    tab.send(&format!(r#"{{"type":"drag","x":{},"y":{y}}}"#, x - 2.0));
    let fell = loop {
        let f = tab.next("frame").unwrap();
        if !f["fell"].is_null() {
            break f["fell"].clone();
        }
    };
    tab.send(r#"{"type":"save"}"#);
    let recording = tab.next("recording").unwrap();
    let dir = std::env::temp_dir().join(format!("walker-serve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.toml");
    std::fs::write(&path, recording["toml"].as_str().unwrap()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_walker"))
        .args(["simulate", "--json", "--scenario"])
        .arg(&path)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let replay: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(replay["fall"]["reason"], fell["reason"]);
    assert_eq!(replay["fall"]["step"], fell["step"]);
    assert_eq!(
        replay["fall"]["time"].as_f64(),
        fell["t"].as_f64(),
        "the same tick"
    );
}

/// Follow mode: a student's tab at `?follow=N` gets the teacher's hello and recent frames
/// first (a late joiner's plots start full), then the teacher's frames as they come, the same
/// text; what it sends changes nothing; when the teacher's tab closes the student is told.
#[test]
fn students_follow_the_teachers_session_live() {
    let server = Server::start(&[]);
    let mut teacher = Tab::open(&server);
    let hello = teacher.next("hello").unwrap();
    let id = hello["session"].as_u64().unwrap();
    // The teacher walks a while before the student joins.
    let mut last = teacher.next("frame").unwrap();
    while last["t"].as_f64().unwrap() < 0.5 {
        last = teacher.next("frame").unwrap();
    }
    let mut student = Tab::open_at(&server, &format!("/ws?follow={id}"));
    assert_eq!(student.next("following").unwrap()["session"], id);
    assert_eq!(student.next("hello").unwrap()["controller"], "mpc");
    // The teaching views' curves, sent to the teacher at the start, before the frames.
    assert_eq!(student.next("views").unwrap()["gait"], "thesis");
    let first = student.next("frame").unwrap();
    assert!(
        first["t"].as_f64().unwrap() < 0.2,
        "the recent frames come first: {}",
        first["t"]
    );
    // The student's input changes nothing.
    student.send(r#"{"type":"pause","paused":true}"#);
    assert!(student.said("error").contains("follows session"));
    // The teacher pauses: the student sees it.
    teacher.send(r#"{"type":"pause","paused":true}"#);
    let paused = loop {
        let f = student.next("frame").unwrap();
        if f["paused"] == true {
            break f;
        }
    };
    let seen = loop {
        let f = teacher.next("frame").unwrap();
        if f["paused"] == true && f["followers"] == 1 {
            break f;
        }
    };
    assert_eq!(paused["t"], seen["t"], "the same session");
    // The teacher closes the tab.
    teacher.send_frame(0x8, &1000u16.to_be_bytes());
    drop(teacher);
    assert!(student.said("ended").contains("has ended"));
    // There is nothing to follow at a number no session has.
    let mut lost = Tab::open_at(&server, "/ws?follow=999");
    assert!(lost.said("full").contains("no session 999"));
}

/// The server's resident memory (kB), from /proc.
fn rss_kb(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap()
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

/// A class at once: 30 tabs for 60 s on the loopback interface, each moving its mass slider
/// every second. Every session runs at real time or says it cannot (its frames' `realtime`
/// factor), every tab gets frames all along, no input is refused, and the server's memory
/// stops growing once the sessions' 30 s timelines are full.
#[test]
fn a_class_of_thirty_tabs_for_a_minute() {
    const TABS: usize = 30;
    const SECONDS: f64 = 60.0;
    let server = Server::start(&["--max-sessions", "30"]);
    let pid = server.child.id();
    let start = Instant::now();
    let tabs: Vec<_> = (0..TABS)
        .map(|i| {
            let mut tab = Tab::open(&server);
            std::thread::spawn(move || {
                tab.next("hello").expect("a session for every tab");
                let (mut frames, mut gap, mut errors) = (0usize, 0.0f64, 0usize);
                let (mut first, mut last, mut slowest) = (None, 0.0f64, f64::INFINITY);
                let mut seen = Instant::now();
                let mut sent = Instant::now();
                while start.elapsed().as_secs_f64() < SECONDS {
                    if sent.elapsed() >= Duration::from_secs(1) {
                        let scale = 1.0 + 0.01 * (i % 10) as f64;
                        tab.send(&format!(r#"{{"type":"mass","scale":{scale}}}"#));
                        sent = Instant::now();
                    }
                    let Some((0x1, text)) = tab.frame() else {
                        panic!("tab {i}: the connection ended");
                    };
                    let v: serde_json::Value = serde_json::from_slice(&text).unwrap();
                    match v["type"].as_str() {
                        Some("frame") => {
                            frames += 1;
                            gap = gap.max(seen.elapsed().as_secs_f64());
                            seen = Instant::now();
                            let t = v["t"].as_f64().unwrap();
                            first.get_or_insert(t);
                            last = t;
                            if frames > 120 {
                                slowest = slowest.min(v["realtime"].as_f64().unwrap());
                            }
                        }
                        Some("error") => errors += 1,
                        _ => {}
                    }
                }
                (frames, gap, errors, last - first.unwrap(), slowest)
            })
        })
        .collect();
    // Memory once the timelines are full (30 s), and near the end, every session still open.
    std::thread::sleep(Duration::from_secs_f64(35.0));
    let mid = rss_kb(pid);
    std::thread::sleep(Duration::from_secs_f64(SECONDS - 38.0));
    let end = rss_kb(pid);
    let results: Vec<_> = tabs.into_iter().map(|t| t.join().unwrap()).collect();
    for (i, (frames, gap, errors, simulated, slowest)) in results.iter().enumerate() {
        assert_eq!(*errors, 0, "tab {i}");
        assert!(*gap < 1.0, "tab {i}: {gap} s without a frame");
        // 60 a second here; a slower machine that cannot keep up sends fewer, never none.
        assert!(*frames as f64 > 2.0 * SECONDS, "tab {i}: {frames} frames");
        // Real time, or the session says it is behind.
        let real = *simulated >= 0.9 * (SECONDS - 2.0);
        assert!(
            real || *slowest < 0.95,
            "tab {i}: {simulated} s simulated, slowest {slowest}"
        );
    }
    let simulated: Vec<f64> = results.iter().map(|r| r.3).collect();
    eprintln!(
        "30 tabs: simulated {:.1}–{:.1} s in {SECONDS} s; server memory {} MB at 35 s, {} MB at 57 s",
        simulated.iter().copied().fold(f64::INFINITY, f64::min),
        simulated.iter().copied().fold(0.0, f64::max),
        mid / 1024,
        end / 1024
    );
    assert!(end < 2 * 1024 * 1024, "{end} kB");
    assert!(end < mid + mid / 4, "memory grew from {mid} to {end} kB");
}

/// Review fixes: another site's page may not connect (browsers send its `Origin`); the
/// favicon has an empty answer; a garbled `?follow=` follows nothing instead of opening a
/// session; a control frame over 125 bytes breaks the protocol; a saved run names its gait
/// files by absolute path (it is saved wherever the browser puts it); a scenario that does
/// not build is refused at start, in one line.
#[test]
fn review_fixes_hold() {
    let server = Server::start(&[]);
    let foreign = server.get(
        "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nOrigin: http://evil.example\r\nUpgrade: websocket\r\n\
         Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n",
    );
    assert!(foreign.starts_with("HTTP/1.1 403"), "{foreign}");
    assert!(
        server
            .get("GET /favicon.ico HTTP/1.1\r\n\r\n")
            .starts_with("HTTP/1.1 204")
    );
    let mut garbled = Tab::open_at(&server, "/ws?follow=abc");
    assert!(garbled.said("full").contains("no session 0"));
    let mut tab = Tab::open(&server);
    tab.next("hello").unwrap();
    tab.send_frame(0x9, &[0u8; 200]);
    assert_eq!(tab.next("never").err(), Some(1002));
    let mut tab = Tab::open(&server);
    tab.next("hello").unwrap();
    tab.send(r#"{"type":"gait","name":"hzd-0.8.json"}"#);
    while tab.next("frame").unwrap()["gait"] != "hzd-0.8.json" {}
    tab.send(r#"{"type":"save"}"#);
    let saved = tab.next("recording").unwrap();
    let text = saved["toml"].as_str().unwrap();
    let gait = text
        .lines()
        .find(|l| l.starts_with("gait = ") && l.contains("hzd-0.8"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(gait.contains("\"/"), "{gait}");
    assert!(text.contains("`walker serve`"));
    // A scenario that does not build.
    let dir = std::env::temp_dir().join(format!("walker-serve-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "controller = \"zzz\"\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_walker"))
        .args(["serve", "--bind", "127.0.0.1:0", "--scenario"])
        .arg(&bad)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("zzz") && err.trim().lines().count() == 1,
        "{err}"
    );
}

/// `?at=T`: the session runs to T and waits there, paused, the page's plots filled by a
/// `history` message; the teaching views' curves come before the first frame and again when
/// the gait followed changes; each sample carries the outputs, the `(θ, ζ)` point and the
/// energies, each frame the stride map's steps and the last step's energy balance. A bad
/// `?at` is refused, naming it.
#[test]
fn a_tab_at_a_time_starts_there_paused_with_its_plots_and_teaching_views_filled() {
    let nominal = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/nominal.toml"
    );
    let server = Server::start(&["--scenario", nominal]);
    let mut tab = Tab::open_at(&server, "/ws?at=2.5");
    tab.next("hello").unwrap();
    let history = tab.next("history").unwrap();
    let samples = history["samples"].as_array().unwrap();
    let (first, last) = (&samples[0], samples.last().unwrap());
    assert!(first["t"].as_f64().unwrap() < 0.02, "{}", first["t"]);
    assert!(
        (last["t"].as_f64().unwrap() - 2.5).abs() < 0.02,
        "{}",
        last["t"]
    );
    // 60 a second, as the page draws.
    assert!((145..=155).contains(&samples.len()), "{}", samples.len());
    let views = tab.next("views").unwrap();
    assert_eq!(views["gait"], "thesis");
    let zeta_star = views["zeta_star"].as_f64().unwrap();
    let frame = tab.next("frame").unwrap();
    assert_eq!(frame["paused"], true);
    assert!(
        (frame["t"].as_f64().unwrap() - 2.5).abs() < 2e-3,
        "{}",
        frame["t"]
    );
    assert_eq!(
        frame["sample"], *last,
        "the frame shows the history's last sample"
    );
    let s = &frame["sample"];
    assert_eq!(s["y"].as_array().unwrap().len(), 4);
    assert!(
        s["y"]
            .as_array()
            .unwrap()
            .iter()
            .all(|y| y.as_f64().unwrap().abs() < 0.05),
        "{s}"
    );
    let phase = s["s"].as_f64().unwrap();
    assert!((-0.05..=1.05).contains(&phase), "{phase}");
    assert!(s["zd"][1].as_f64().unwrap() > 0.0 && s["kv"][0].as_f64().unwrap() > 0.0);
    // Four steps in 2.5 s under computed torque; they sit near ζ* (the thesis gait's rounded
    // coefficients settle 1.5 % below it), and each step's energy balances.
    let zeta = frame["steps"]["zeta"].as_array().unwrap();
    assert!(zeta.len() >= 3, "{zeta:?}");
    for z in zeta.iter().skip(1) {
        let z = z.as_f64().unwrap();
        assert!(
            (z - zeta_star).abs() < 0.03 * zeta_star,
            "{z} {zeta_star} {zeta:?}"
        );
    }
    let account = &frame["steps"]["account"];
    assert!(
        account["residual"].as_f64().unwrap().abs() < 1e-2,
        "{account}"
    );
    assert_eq!(account["step"].as_u64().unwrap() + 1, zeta.len() as u64);
    // Still paused a moment later.
    std::thread::sleep(Duration::from_millis(200));
    let later = tab.next("frame").unwrap();
    assert_eq!(
        (later["t"].clone(), later["paused"].clone()),
        (frame["t"].clone(), true.into())
    );
    // Another gait from the next impact: its curves come when it is followed.
    tab.send(r#"{"type":"gait","name":"hzd-0.8.json"}"#);
    tab.send(r#"{"type":"pause","paused":false}"#);
    let next = tab.next("views").unwrap();
    assert_ne!(next["gait"], "thesis");
    assert_ne!(next["zeta_star"], views["zeta_star"]);
    // At 0 the walker stands in its first state, its plots empty.
    let mut tab = Tab::open_at(&server, "/ws?at=0");
    let h = tab.next("history").unwrap();
    assert!(h["samples"].as_array().unwrap().is_empty(), "{h}");
    let f = tab.next("frame").unwrap();
    assert_eq!(f["links"].as_array().unwrap().len(), 5, "{f}");
    assert_eq!(
        (f["t"].as_f64(), f["paused"].as_bool()),
        (Some(0.0), Some(true))
    );
    // Scrubbing the timeline back: a history that ends at the tick shown.
    let mut tab = Tab::open_at(&server, "/ws?at=2.5");
    tab.next("history").unwrap();
    tab.send(r#"{"type":"seek","t":1.0}"#);
    let h = tab.next("history").unwrap();
    let end = h["samples"].as_array().unwrap().last().unwrap()["t"]
        .as_f64()
        .unwrap();
    // (the tick recorded nearest to 1 s)
    assert!((end - 1.0).abs() < 2e-3, "{end}");
    let f = loop {
        let f = tab.next("frame").unwrap();
        if f["live"] == false {
            break f;
        }
    };
    assert_eq!(f["sample"]["t"].as_f64(), Some(end));
    // After a reset, a late follower's history is the new run's, not the one before it.
    let mut teacher = Tab::open_at(&server, "/ws?at=2.0");
    let id = teacher.next("hello").unwrap()["session"].as_u64().unwrap();
    teacher.next("history").unwrap();
    teacher.send(r#"{"type":"reset"}"#);
    teacher.send(r#"{"type":"pause","paused":false}"#);
    while teacher.next("frame").unwrap()["t"].as_f64().unwrap() < 0.3 {}
    let mut student = Tab::open_at(&server, &format!("/ws?follow={id}"));
    let h = student.next("history").unwrap();
    let late = h["samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["t"].as_f64().unwrap());
    assert!(
        late.clone().all(|t| t < 0.5),
        "{:?}",
        late.collect::<Vec<_>>()
    );
    // Bad start times are refused, naming them.
    for bad in ["31", "-1", "NaN", "x"] {
        let mut tab = Tab::open_at(&server, &format!("/ws?at={bad}"));
        let e = tab.said("error");
        assert!(
            e.contains(&format!("?at={bad}")) && e.contains("[0, 30]"),
            "{e}"
        );
        assert_eq!(tab.next("hello").err(), Some(1008));
    }
}

/// The frames of a tab until simulated time `t`, each checked by `check`.
fn frames_until(
    tab: &mut Tab,
    t: f64,
    mut check: impl FnMut(&serde_json::Value),
) -> serde_json::Value {
    loop {
        let f = tab.next("frame").unwrap();
        check(&f);
        if f["t"].as_f64().unwrap() >= t {
            return f;
        }
    }
}

/// A walker with feet in the browser (`walker serve --robot feet7`, book ch. 10): the hello
/// names its gaits, the robots and the window's colours; every frame carries its seven bones
/// and the feet's markers, the centre of pressure inside the support interval, both phases
/// in a step; pause, speed ×, reset and the gait selector act; what is RABBIT's only is
/// refused in one line, naming it; the robot selector switches the tab (and its followers)
/// between RABBIT and the walkers with feet, and an unknown robot is an error.
#[test]
fn a_walker_with_feet_walks_in_the_page_and_the_robot_selector_switches_it() {
    let server = Server::start(&["--robot", "feet7"]);
    let mut tab = Tab::open(&server);
    let hello = tab.next("hello").unwrap();
    let id = hello["session"].as_u64().unwrap();
    assert_eq!(hello["robot"], "feet7");
    assert_eq!(
        hello["robots"],
        serde_json::json!(["feet7", "rabbit", "rabbit-feet"])
    );
    let gaits: Vec<&str> = hello["gaits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_str().unwrap())
        .collect();
    assert!(gaits.contains(&"feet7-0.8.json"), "{gaits:?}");
    assert!(gaits.iter().all(|g| g.starts_with("feet7-")), "{gaits:?}");
    // The window's colours of the support interval (walker_sim::picture::palette).
    let palette = &hello["feet"]["palette"];
    assert_eq!(
        (palette["flat"].as_str(), palette["roll"].as_str()),
        (Some("#ebad14"), Some("#9e38c7"))
    );
    assert!(
        hello["feet"]["not_yet"]
            .as_str()
            .unwrap()
            .contains("timeline")
    );
    assert!((hello["feet"]["sole"].as_f64().unwrap() - 0.16).abs() < 1e-9);

    let mut phases = std::collections::BTreeSet::new();
    let mut cops = 0;
    let f = frames_until(&mut tab, 1.6, |f| {
        assert_eq!(f["bones"].as_array().unwrap().len(), 7, "{f}");
        assert_eq!(f["robot"], "feet7");
        let ft = &f["feet"];
        phases.insert(ft["phase"].as_str().unwrap().to_string());
        let (x0, x1) = (
            ft["support"][0].as_f64().unwrap(),
            ft["support"][1].as_f64().unwrap(),
        );
        assert!(x1 - x0 > 0.05 && x1 - x0 < 0.161, "{ft}");
        if let Some(cop) = ft["cop"].as_f64() {
            cops += 1;
            assert!(cop >= x0 - 1e-9 && cop <= x1 + 1e-9, "{ft}");
            assert!(ft["force"][1].as_f64().unwrap() > 100.0, "{ft}");
            assert!(ft["fri"].as_f64().unwrap().is_finite());
            let s = &f["sample"];
            assert_eq!(
                (
                    s["q"].as_array().unwrap().len(),
                    s["u"].as_array().unwrap().len()
                ),
                (7, 6)
            );
        }
    });
    assert_eq!(phases.into_iter().collect::<Vec<_>>(), ["flat", "roll"]);
    assert!(cops > 50, "{cops}");
    // The 1.0 m/s gait: a step of it.
    let ft = &f["feet"];
    assert!(ft["step"].as_u64().unwrap() >= 2, "{ft}");
    assert!((ft["speed"].as_f64().unwrap() - 1.0).abs() < 0.05, "{ft}");

    // What a walker with feet cannot do yet: refused, naming it; checked first as ever.
    for (message, needle) in [
        (
            r#"{"type":"mass","scale":2}"#,
            "the torso mass: not yet for a robot with feet (robot `feet7`)",
        ),
        (
            r#"{"type":"controller","name":"mpc"}"#,
            "another controller: not yet",
        ),
        (r#"{"type":"seek","t":0.5}"#, "the timeline: not yet"),
        (r#"{"type":"save"}"#, "save run: not yet"),
        (
            r#"{"type":"mass","scale":9}"#,
            "torso mass scale must be in [0.5, 3]",
        ),
        (
            r#"{"type":"gait","name":"hzd-0.8.json"}"#,
            "no gait `hzd-0.8.json`",
        ),
        (
            r#"{"type":"robot","name":"atlas"}"#,
            "no robot `atlas` the simulator runs (robots: feet7, rabbit, rabbit-feet)",
        ),
    ] {
        tab.send(message);
        let e = tab.said("error");
        assert!(e.contains(needle) && !e.contains('\n'), "{message}: {e}");
    }
    // Pause: the clock stays. Speed ×: a quarter of real time.
    tab.send(r#"{"type":"pause","paused":true}"#);
    let t0 = frames_until(&mut tab, 0.0, |_| {})["t"].as_f64().unwrap();
    let paused = frames_until(&mut tab, 0.0, |_| {});
    assert_eq!(paused["paused"], true);
    std::thread::sleep(Duration::from_millis(200));
    let later = frames_until(&mut tab, 0.0, |_| {});
    assert_eq!(later["t"], paused["t"]);
    assert!(later["t"].as_f64().unwrap() - t0 < 0.05);
    tab.send(r#"{"type":"rate","scale":0.25}"#);
    tab.send(r#"{"type":"pause","paused":false}"#);
    let a = loop {
        let f = tab.next("frame").unwrap();
        if f["paused"] == false && f["rate"] == 0.25 {
            break f;
        }
    };
    // Frames as they come for 1.2 s (read as they come, none queued).
    let wall = Instant::now();
    let mut b = a.clone();
    while wall.elapsed() < Duration::from_millis(1200) {
        b = tab.next("frame").unwrap();
    }
    let ratio =
        (b["t"].as_f64().unwrap() - a["t"].as_f64().unwrap()) / wall.elapsed().as_secs_f64();
    // At most a quarter of real time (a loaded machine may run slower, never faster).
    assert!(ratio > 0.0 && ratio < 0.35, "simulated/wall {ratio}");
    assert!(b["realtime"].as_f64().unwrap() < 1.2, "{}", b["realtime"]);
    tab.send(r#"{"type":"rate","scale":1}"#);
    // The push button: 40 N forward on the torso's centre of mass for 0.2 s; the mouse
    // spring: a pull toward the anchor, drawn from it.
    tab.send(r#"{"type":"push"}"#);
    let pushed = loop {
        let f = tab.next("frame").unwrap();
        if f["push"]["torso"][0].as_f64().unwrap() > 0.0 {
            break f;
        }
    };
    assert_eq!(pushed["push"]["torso"][0].as_f64().unwrap(), 40.0);
    let grab = pushed["grab"].clone();
    let (gx, gy) = (grab[0].as_f64().unwrap(), grab[1].as_f64().unwrap());
    tab.send(&format!(r#"{{"type":"drag","x":{},"y":{gy}}}"#, gx - 0.5));
    let pulled = loop {
        let f = tab.next("frame").unwrap();
        if f["push"]["torso"][0].as_f64().unwrap() < 0.0 {
            break f;
        }
    };
    assert!((pulled["push"]["anchor"][0].as_f64().unwrap() - (gx - 0.5)).abs() < 1e-9);
    tab.send(r#"{"type":"release"}"#);
    let released = loop {
        let f = tab.next("frame").unwrap();
        if f["push"]["anchor"].is_null() {
            break f;
        }
    };
    assert!(released["push"]["anchor"].is_null());
    // Another gait restarts the run on it.
    tab.send(r#"{"type":"gait","name":"feet7-0.8.json"}"#);
    let f = loop {
        let f = tab.next("frame").unwrap();
        if f["gait"] == "feet7-0.8" {
            break f;
        }
    };
    assert!(f["t"].as_f64().unwrap() < 0.1, "{}", f["t"]);
    frames_until(&mut tab, 0.3, |_| {});
    tab.send(r#"{"type":"reset"}"#);
    let f = loop {
        let f = tab.next("frame").unwrap();
        if f["t"].as_f64().unwrap() < 0.2 {
            break f;
        }
    };
    assert_eq!(f["gait"], "feet7-0.8", "a reset keeps the gait");

    // The robot selector: RABBIT, then rabbit-feet (its ankle 8 cm above its sole: four struts
    // more), then feet7 again; a follower sees each switch.
    let mut student = Tab::open_at(&server, &format!("/ws?follow={id}"));
    assert_eq!(student.next("hello").unwrap()["robot"], "feet7");
    tab.send(r#"{"type":"robot","name":"rabbit"}"#);
    let h = tab.next("hello").unwrap();
    assert_eq!(
        (h["robot"].as_str(), h["session"].as_u64()),
        (Some("rabbit"), Some(id))
    );
    assert_eq!(h["controllers"].as_array().unwrap().len(), 6);
    assert!(h["feet"].is_null());
    let f = tab.next("frame").unwrap();
    assert_eq!(f["links"].as_array().unwrap().len(), 5);
    assert!(f["feet"].is_null() && f["robot"] == "rabbit", "{f}");
    assert_eq!(student.next("hello").unwrap()["robot"], "rabbit");
    tab.send(r#"{"type":"mass","scale":2}"#);
    while tab.next("frame").unwrap()["mass"] != 2.0 {}
    tab.send(r#"{"type":"robot","name":"rabbit-feet"}"#);
    assert_eq!(tab.next("hello").unwrap()["robot"], "rabbit-feet");
    let f = tab.next("frame").unwrap();
    assert_eq!(f["bones"].as_array().unwrap().len(), 11, "{f}");
    assert_eq!(student.next("hello").unwrap()["robot"], "rabbit-feet");
    tab.send(r#"{"type":"robot","name":"feet7"}"#);
    assert_eq!(tab.next("hello").unwrap()["robot"], "feet7");
    assert_eq!(
        tab.next("frame").unwrap()["bones"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
}

/// The same messages give the same frames: two tabs at `?at=T` of a walker with feet get
/// the same paused frame and the same history; a scenario whose robot is `feet7` pushes
/// every run (`assets/scenarios/feet7-push.toml`: 100 N from mid-step of its second step); a
/// scenario of RABBIT's given with `--robot feet7` is refused, naming its fields.
#[test]
fn a_walker_with_feet_is_deterministic_and_takes_its_scenario() {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/feet7-push.toml"
    );
    let server = Server::start(&["--scenario", scenario]);
    let open = || {
        let mut tab = Tab::open_at(&server, "/ws?at=0.85");
        assert_eq!(tab.next("hello").unwrap()["robot"], "feet7");
        let history = tab.next("history").unwrap();
        let frame = tab.next("frame").unwrap();
        (history, frame)
    };
    let (history, frame) = open();
    assert_eq!(open(), (history.clone(), frame.clone()), "the same frame");
    assert_eq!(frame["paused"], true);
    assert!(
        (frame["t"].as_f64().unwrap() - 0.85).abs() < 2e-3,
        "{}",
        frame["t"]
    );
    let samples = history["samples"].as_array().unwrap();
    // 60 a second, ending at the frame's sample.
    assert!((48..=53).contains(&samples.len()), "{}", samples.len());
    assert_eq!(samples.last(), Some(&frame["sample"]));
    // The push, 100 N forward on the torso, drawn where it acts.
    assert_eq!(
        frame["push"]["torso"],
        serde_json::json!([100.0, 0.0]),
        "{frame}"
    );
    assert_eq!(frame["feet"]["step"], 1);

    let heavy = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/heavy-torso.toml"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_walker"))
        .args([
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--robot",
            "feet7",
            "--scenario",
            heavy,
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("torso_mass_scale")
            && err.contains("not yet for a robot with feet")
            && err.trim().lines().count() == 1,
        "{err}"
    );
}

/// A walker with feet's teaching views on the page (book ch. 10): the `views` message carries
/// its gait's orbit in both phases, finite, and the restricted Poincaré map's fixed point and
/// slope, the `Orbit`'s; each sample carries the robot's `(θ, ζ)` on its phase's zero
/// dynamics, `zero_dynamics_point` of its state (the same run simulated here); each frame the
/// stride map's steps, which sit near the fixed point, and the cobweb of the map from the
/// first. Two tabs at the same `?at=T` get the same views and frame.
#[test]
fn a_walker_with_feet_has_its_zero_dynamics_and_stride_map_on_the_page() {
    use walker_sim::control::feet::orbit::zero_dynamics_point;
    use walker_sim::physics::feet::hybrid::split;
    let server = Server::start(&["--robot", "feet7"]);
    let open = || {
        let mut tab = Tab::open_at(&server, "/ws?at=2.5");
        assert_eq!(tab.next("hello").unwrap()["robot"], "feet7");
        let views = tab.next("views").unwrap();
        let frame = tab.next("frame").unwrap();
        (views, frame)
    };
    let (views, frame) = open();
    assert_eq!(open(), (views.clone(), frame.clone()), "deterministic");

    // The same run here: the session's (feet7 on its shipped gait, no push) to the same time.
    let robot = walker_sim::physics::robot::find("feet7");
    let mut here = walker_app::serve::feet::FeetSession::start(
        &robot,
        &walker_sim::control::Scenario::default(),
    )
    .unwrap();
    here.live.run_for(2.5);
    let orbit = &here.live.orbit;

    let v = &views["feet"];
    let f64s = |p: &serde_json::Value| -> Vec<[f64; 2]> {
        p.as_array()
            .unwrap()
            .iter()
            .map(|x| [x[0].as_f64().unwrap(), x[1].as_f64().unwrap()])
            .collect()
    };
    let (flat, roll) = (f64s(&v["flat"]), f64s(&v["roll"]));
    assert!(
        flat.len() > 10 && roll.len() > 10,
        "{} {}",
        flat.len(),
        roll.len()
    );
    for p in flat.iter().chain(&roll) {
        assert!(p[0].is_finite() && p[1].is_finite() && p[1] >= 0.0, "{p:?}");
    }
    assert_eq!(v["rolls"], true);
    let star = v["zeta_star"].as_f64().unwrap();
    assert_eq!(star, orbit.zeta_a_minus);
    assert_eq!(v["slope"].as_f64().unwrap(), orbit.slope);
    assert!(orbit.slope.abs() < 1.0, "{}", orbit.slope);
    // The switch leaves the flat phase at its ζ_a-, the fixed point, and lands on the roll's
    // first point at (δ_a^u)² ζ_a- (10.49); the impact ends on the flat phase's first.
    let switch = f64s(&v["switch"]);
    assert!(
        (switch[0][1] / star - 1.0).abs() < 1e-3,
        "{switch:?} {star}"
    );
    assert!(
        (switch[1][1] - orbit.delta_au.powi(2) * switch[0][1]).abs() < 1e-6 * star,
        "{switch:?}"
    );
    assert_eq!(switch[1], roll[0]);
    assert_eq!(f64s(&v["impact"])[1], flat[0]);

    // The robot's point now: zero_dynamics_point of the state, on the phase it is in.
    let s = here.live.sample().unwrap();
    let sample = &frame["sample"];
    assert_eq!(sample["t"].as_f64().unwrap(), s.t);
    assert_eq!(sample["phase"], s.phase.as_str());
    let (q, dq) = split(&s.x);
    let (theta, zeta) = zero_dynamics_point(&here.live.model, s.phase, &q, &dq);
    assert_eq!(sample["zd"], serde_json::json!([theta, zeta]));
    // Walking on its orbit, the robot's ζ is the orbit's scale (within the orbit's range).
    let top = flat.iter().chain(&roll).map(|p| p[1]).fold(0.0, f64::max);
    assert!(zeta > 0.0 && zeta < 1.2 * top, "{zeta} {top}");

    // The stride map: at least a step, each near ζ_a-; the cobweb starts on the identity at
    // the first and goes up to the map ρ(z) = ζ* + slope (z − ζ*) (10.85).
    let st = &frame["steps"];
    let zeta_steps: Vec<f64> = st["zeta"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| z.as_f64().unwrap())
        .collect();
    assert!(zeta_steps.len() >= 2, "{zeta_steps:?}");
    for z in &zeta_steps {
        assert!((z / star - 1.0).abs() < 0.01, "{z} {star}");
    }
    let web = f64s(&st["web"]);
    let z0 = zeta_steps[0];
    assert_eq!(web[0], [z0, z0]);
    let rho = star + orbit.slope * (z0 - star);
    assert!((web[1][1] - rho).abs() < 1e-9 * star, "{web:?}");
    let range = f64s(&serde_json::json!([st["range"]]))[0];
    assert!(
        range[0] < star.min(z0) && range[1] > star.max(z0),
        "{range:?}"
    );
}
