//! The page's goldens: `walker serve` with the golden's scenario on a port of its own,
//! opened in headless Chromium ([`crate::webdriver`]) at `?at=T` (the session runs to T and
//! pauses, its plots filled from the run), the screenshot taken once the page has drawn it.
//!
//! The page is opened as `http://walker.test:8080/`, which Chromium maps to the server's
//! port: the address the page shows (its share line) is then the same in every render.
//! Paused, the page shows no frame rate (a measured number), so the frame is the same run
//! after run.

use super::SIZE;
use crate::serve::{Options, serve_on};
use crate::webdriver::Browser;
use anyhow::{Result, bail};
use std::net::TcpListener;
use std::time::Duration;
use walker_sim::control::Scenario;

/// The address the page is opened at (mapped to the server).
pub const HOST: &str = "walker.test:8080";
/// How long the page may take to run its session to `at` and draw it.
const READY: Duration = Duration::from_secs(120);

/// The page at simulated time `at`, with the teaching views if `teach`: a PNG of
/// [`SIZE`].
pub fn render(scenario: Scenario, at: f64, teach: bool) -> Result<Vec<u8>> {
    let max = crate::serve::protocol::MAX_AT;
    if !(0.0..=max).contains(&at) {
        bail!("a page golden's `at` must be in [0, {max}] s, the page's timeline (got {at})");
    }
    let listener = TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    let options = Options {
        bind: addr,
        scenario,
        max_sessions: 2,
    };
    // Serves until the process ends (it is a one-shot command or a test).
    std::thread::spawn(move || serve_on(listener, options, &mut std::io::sink()));
    let name = HOST.split(':').next().unwrap_or(HOST);
    let browser = Browser::open(
        SIZE.0,
        SIZE.1,
        &[format!("--host-resolver-rules=MAP {name} {addr}")],
    )?;
    let teach = if teach { "&teach=1" } else { "" };
    browser.goto(&format!("http://{HOST}/?at={at}{teach}"))?;
    // Ready, or an error the page shows (a session that refuses the scenario, say).
    let state = browser.wait_for(
        "const e = document.getElementById('status').textContent;\
         if (e) return 'error: ' + e;\
         return typeof ready === 'function' && ready() && document.fonts.status === 'loaded'",
        READY,
    )?;
    if let Some(e) = state.as_str() {
        bail!("the page at ?at={at}: {e}");
    }
    // Two more frames drawn with everything in place.
    browser.eval(
        "return new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(() => done(true))))",
    )?;
    browser.screenshot()
}
