//! A small W3C WebDriver client: Debian's Chromium driven through its `chromedriver`, enough
//! to open a page at an exact size, wait until a script says it is ready, and take a
//! screenshot. The page's goldens are rendered with it (`walker golden add --page`).
//!
//! Written on `std::net` and `httparse` rather than a crate: the Rust WebDriver clients
//! (`fantoccini`, `thirtyfour`) bring an async runtime and an HTTP stack for what is here six
//! kinds of request, each a JSON body on one connection.

use anyhow::{Context, Result, bail};
use base64::Engine;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long a request may take (a page load included).
const REQUEST_TIMEOUT: Duration = Duration::from_secs(60);
/// How long chromedriver may take to start.
const DRIVER_START: Duration = Duration::from_secs(20);

/// A headless Chromium window, closed (with its driver) when dropped.
pub struct Browser {
    /// The watchdog shell that runs chromedriver, leader of their process group.
    driver: Child,
    port: u16,
    session: String,
}

/// Where Chromium and its driver are: on `PATH` (Debian's `chromium`, `chromium-driver`).
fn find(program: &str) -> Result<std::path::PathBuf> {
    std::env::var_os("PATH")
        .into_iter()
        .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .map(|d| d.join(program))
        .find(|p| p.is_file())
        .with_context(|| {
            format!(
                "`{program}` is not on PATH: install Debian's chromium and chromium-driver \
                 (scripts/test does)"
            )
        })
}

impl Browser {
    /// Starts chromedriver and a headless Chromium whose page is `width` x `height` CSS
    /// pixels at one device pixel each. `args` are more Chromium switches.
    pub fn open(width: u32, height: u32, args: &[String]) -> Result<Browser> {
        let (chromium, chromedriver) = (find("chromium")?, find("chromedriver")?);
        // A free port for the driver (it takes no port 0).
        let port = TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
        // chromedriver and the Chromium it starts run in a process group of their own, under
        // a shell that ends the group when this process ends however it ends (a killed
        // `walker golden render` leaves no browser behind: chromedriver does not stop its
        // Chromium on a signal), or when chromedriver does.
        let watchdog = format!(
            "\"$0\" --port={port} >/dev/null 2>&1 & \
             while kill -0 {parent} 2>/dev/null && kill -0 $! 2>/dev/null; do sleep 0.2; done; \
             kill -KILL 0",
            parent = std::process::id()
        );
        let driver = Command::new("setsid")
            .args(["sh", "-c", &watchdog])
            .arg(&chromedriver)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .with_context(|| format!("cannot start {} (under setsid)", chromedriver.display()))?;
        let mut browser = Browser {
            driver,
            port,
            session: String::new(),
        };
        let start = Instant::now();
        while !browser
            .request("GET", "/status", None)
            .is_ok_and(|v| v["ready"] == true)
        {
            if start.elapsed() > DRIVER_START {
                bail!("chromedriver did not start within {DRIVER_START:?}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let mut switches: Vec<String> = [
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
        ]
        .map(String::from)
        .to_vec();
        switches.push(format!("--window-size={width},{height}"));
        switches.extend(args.iter().cloned());
        let created = browser.request(
            "POST",
            "/session",
            Some(&json!({"capabilities": {"alwaysMatch": {
                "browserName": "chrome",
                "goog:chromeOptions": {"binary": chromium, "args": switches},
            }}})),
        )?;
        browser.session = created["sessionId"]
            .as_str()
            .context("chromedriver gave no session id")?
            .to_string();
        // The page's own size, whatever the window's frame takes.
        browser.command(
            "goog/cdp/execute",
            json!({"cmd": "Emulation.setDeviceMetricsOverride", "params": {
                "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false,
            }}),
        )?;
        Ok(browser)
    }

    /// Opens `url` (returns when it has loaded).
    pub fn goto(&self, url: &str) -> Result<()> {
        self.command("url", json!({ "url": url })).map(drop)
    }

    /// Runs `script` (a function body: `return ...`) in the page.
    pub fn eval(&self, script: &str) -> Result<Value> {
        self.command("execute/sync", json!({"script": script, "args": []}))
    }

    /// Polls `script` until it returns something truthy; its value.
    pub fn wait_for(&self, script: &str, timeout: Duration) -> Result<Value> {
        let start = Instant::now();
        loop {
            let v = self.eval(script)?;
            if !matches!(v, Value::Null | Value::Bool(false)) {
                return Ok(v);
            }
            if start.elapsed() > timeout {
                bail!("the page was not ready within {timeout:?}: `{script}`");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The page as a PNG.
    pub fn screenshot(&self) -> Result<Vec<u8>> {
        let path = format!("/session/{}/screenshot", self.session);
        let v = self.request("GET", &path, None)?;
        base64::engine::general_purpose::STANDARD
            .decode(v.as_str().context("the screenshot is not text")?)
            .context("the screenshot is not base64")
    }

    fn command(&self, what: &str, body: Value) -> Result<Value> {
        let path = format!("/session/{}/{what}", self.session);
        self.request("POST", &path, Some(&body))
    }

    /// One request to the driver; its `value`, or the driver's error as the error.
    fn request(&self, method: &str, path: &str, body: Option<&Value>) -> Result<Value> {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port))?;
        stream.set_read_timeout(Some(REQUEST_TIMEOUT))?;
        let body = body.map(Value::to_string).unwrap_or_default();
        write!(
            stream,
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
            self.port,
            body.len()
        )?;
        let mut buf = Vec::new();
        let mut chunk = [0u8; 64 * 1024];
        let (head, length) = loop {
            let n = stream.read(&mut chunk)?;
            if n == 0 {
                bail!("chromedriver closed the connection ({method} {path})");
            }
            buf.extend_from_slice(&chunk[..n]);
            let mut headers = [httparse::EMPTY_HEADER; 32];
            let mut response = httparse::Response::new(&mut headers);
            if let httparse::Status::Complete(head) = response.parse(&buf)? {
                let length = response
                    .headers
                    .iter()
                    .find(|h| h.name.eq_ignore_ascii_case("content-length"))
                    .and_then(|h| std::str::from_utf8(h.value).ok()?.trim().parse().ok());
                break (head, length);
            }
        };
        let length: usize = length.context("chromedriver sent no Content-Length")?;
        while buf.len() < head + length {
            let n = stream.read(&mut chunk)?;
            if n == 0 {
                bail!("chromedriver's reply ended early ({method} {path})");
            }
            buf.extend_from_slice(&chunk[..n]);
        }
        let reply: Value = serde_json::from_slice(&buf[head..head + length])
            .with_context(|| format!("chromedriver's reply to {method} {path}"))?;
        let value = reply["value"].clone();
        if let Some(error) = value.get("error").and_then(Value::as_str) {
            let message = value["message"].as_str().unwrap_or("");
            let first = message.lines().next().unwrap_or("");
            bail!("{method} {path}: {error}: {first}");
        }
        Ok(value)
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        if !self.session.is_empty() {
            let path = format!("/session/{}", self.session);
            let _ = self.request("DELETE", &path, None);
        }
        // The whole group: the watchdog, chromedriver and whatever Chromium is left.
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{}", self.driver.id())])
            .stderr(Stdio::null())
            .status();
        let _ = self.driver.wait();
    }
}
