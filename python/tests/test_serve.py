"""`walker serve` in a real browser (Debian's Chromium and ChromeDriver, which `scripts/test`
installs; nothing is downloaded): the page opens and the walker walks, a drag on the torso
pushes it until it falls and the banner gives the reason, the mass slider reaches the
session, the saved run replays in the CLI to the same fall tick, the exported HTML plays
the run offline, with its scrub bar and plots, and the robot selector switches the tab to a
walker with feet (its bones, support interval and centre of pressure in the window's
colours, RABBIT's own controls greyed out) and back."""

import json
import pathlib
import shutil
import subprocess
import time

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture
def server(walker_bin):
    proc = subprocess.Popen(
        [walker_bin, "serve", "--bind", "127.0.0.1:0"], stdout=subprocess.PIPE, text=True
    )
    line = proc.stdout.readline()
    assert "http://" in line, line
    yield line.split("http://")[1].split("/")[0]
    proc.kill()
    proc.wait()


@pytest.fixture
def browser(tmp_path):
    assert CHROMIUM and DRIVER, "scripts/test installs Debian's chromium and chromium-driver"
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1280,800"]:
        options.add_argument(arg)
    options.add_experimental_option(
        "prefs", {"download.default_directory": str(tmp_path), "download.prompt_for_download": False}
    )
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


def wait(driver, script, *args, timeout=20):
    """Polls `script` until it is truthy; on a timeout, says what the page shows."""
    try:
        return WebDriverWait(driver, timeout, poll_frequency=0.05).until(
            lambda d: d.execute_script(script, *args)
        )
    except Exception as e:
        state = driver.execute_script(
            "return [frame && frame.t, ws.readyState, document.getElementById('status').textContent]"
        )
        raise AssertionError(f"{script!r}: page at {state}") from e


def test_the_page_walks_falls_to_a_drag_and_saves_a_run_the_cli_replays(server, browser, tmp_path, walker_bin):
    browser.get(f"http://{server}/")
    # The walker walks: frames arrive and the clock runs.
    t = wait(browser, "return frame && frame.t > 0.5 && frame.t")
    assert wait(browser, "return frame.t > arguments[0] + 0.3 && frame.t", t) > t
    assert browser.execute_script("return frame.links.length") == 5
    # The mass slider reaches the session.
    slider = browser.find_element(By.ID, "mass")
    slider.click()
    slider.send_keys(Keys.END)
    assert wait(browser, "return frame.mass > 2.9 && frame.mass") == pytest.approx(3.0)
    slider.send_keys(Keys.HOME)
    assert wait(browser, "return frame.mass < 0.6 && frame.mass") == pytest.approx(0.5)
    # Press on the torso, drag back and hold until the walker falls.
    x, y = browser.execute_script(
        "const r = scene.getBoundingClientRect(); const [x, y] = toScreen(...frame.grab);"
        "return [r.left + x / devicePixelRatio, r.top + y / devicePixelRatio];"
    )
    actions = ActionBuilder(browser)
    actions.pointer_action.move_to_location(int(x), int(y)).pointer_down()
    actions.pointer_action.move_to_location(max(int(x) - 250, 1), int(y))
    actions.perform()
    fell = wait(browser, "return frame.fell", timeout=30)
    ActionBuilder(browser).pointer_action.release()
    assert browser.find_element(By.ID, "scene").get_attribute("data-fell") == fell["reason"]
    # Save the run: the download replays in the CLI to the same fall tick.
    browser.find_element(By.ID, "save").click()
    path = tmp_path / "walker-run.toml"
    deadline = time.time() + 20
    while not path.exists() and time.time() < deadline:
        time.sleep(0.1)
    assert path.exists(), list(tmp_path.iterdir())
    report = json.loads(
        subprocess.run(
            [walker_bin, "simulate", "--json", "--scenario", str(path)],
            capture_output=True, text=True, check=True,
        ).stdout
    )
    assert report["fall"]["reason"] == fell["reason"]
    assert report["fall"]["step"] == fell["step"]
    assert report["fall"]["time"] == fell["t"]
    # Export HTML: one file that plays the run offline (the server is gone).
    browser.find_element(By.ID, "export").click()
    html = tmp_path / "walker-run.html"
    deadline = time.time() + 20
    while not html.exists() and time.time() < deadline:
        time.sleep(0.1)
    text = html.read_text()
    assert "WALKER_RECORDING" in text and "<script src=" not in text
    browser.get("about:blank")
    browser.get(html.as_uri())
    t = wait(browser, "return frame && frame.t > 0.2 && frame.t")
    assert wait(browser, "return frame.t > arguments[0] && frame.t", t) > t
    assert browser.execute_script("return REC.frames.length") > 60
    # The plots have their history, and the scrub bar moves the picture.
    assert wait(browser, "return history.length > 10")
    browser.execute_script(
        "const tl = document.getElementById('timeline'); tl.value = 0;"
        "tl.dispatchEvent(new Event('input'));"
    )
    start = browser.execute_script("return REC.frames[0].t")
    assert wait(browser, "return Math.abs(frame.t - arguments[0]) < 1e-9", start)
    # Played to its end, it shows the fall.
    browser.execute_script(
        "const tl = document.getElementById('timeline'); tl.value = 1;"
        "tl.dispatchEvent(new Event('input'));"
    )
    assert wait(browser, "return frame.fell && frame.fell.reason") == fell["reason"]
    # Its teaching views play offline too: the gait's curves travel in the file.
    browser.find_element(By.ID, "teach-on").click()
    assert browser.execute_script("return REC.views.gait") == "thesis"
    assert wait(browser, f"{INK} return ink('teach-zd') > 500 && ink('teach-stride') > 500")


# Pixels a canvas has drawn (it is cleared to transparent; the page's colour is behind it).
INK = (
    "const ink = (id) => { const c = document.getElementById(id);"
    " const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;"
    " let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++; return n; };"
)


def test_the_teaching_views_plot_the_session_and_a_tab_can_start_paused_at_a_time(server, browser):
    # `?at=T&teach=1`: the session runs to T and waits there, the plots full, the views open.
    browser.get(f"http://{server}/?at=2.5&teach=1")
    assert wait(browser, "return ready()")
    assert browser.execute_script("return frame.paused && Math.abs(frame.t - 2.5) < 2e-3")
    assert browser.find_element(By.ID, "teach").is_displayed()
    assert browser.execute_script("return history.length") > 140
    for canvas in ["teach-constraints", "teach-zd", "teach-stride", "teach-energy"]:
        assert browser.execute_script(f"{INK} return ink(arguments[0])", canvas) > 500, canvas
    # The strip closes and opens from its box; the walker runs on from T.
    box = browser.find_element(By.ID, "teach-on")
    box.click()
    assert not browser.find_element(By.ID, "teach").is_displayed()
    box.click()
    browser.find_element(By.ID, "pause").click()
    assert wait(browser, "return !frame.paused && frame.t > 3.0 && frame.t")
    # A new step's balance appears as the walker walks on.
    step = browser.execute_script("return frame.steps.account.step")
    assert wait(browser, "return frame.steps.account.step > arguments[0]", step, timeout=30)


def test_the_robot_selector_switches_the_tab_to_a_walker_with_feet_and_back(server, browser):
    from selenium.webdriver.support.ui import Select

    browser.get(f"http://{server}/")
    wait(browser, "return frame && frame.links.length === 5")
    Select(browser.find_element(By.ID, "robot")).select_by_value("feet7")
    # Its bones and markers, its panel; RABBIT's own controls greyed out, with the reason.
    assert wait(browser, "return frame && frame.feet && frame.bones.length") == 7
    assert browser.find_element(By.ID, "feet-panel").is_displayed()
    for control in ["controller", "mass", "noise", "timeline", "save", "export"]:
        assert not browser.find_element(By.ID, control).is_enabled(), control
    assert "RABBIT's only" in browser.find_element(By.ID, "note").text
    # The support interval is drawn in its phase's colour (the window's), the centre of
    # pressure in its own.
    colour_pixels = (
        "const hex = (h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));"
        "const d = ctx.getImageData(0, 0, scene.width, scene.height).data;"
        "const want = hex(arguments[0]); let n = 0;"
        "for (let i = 0; i < d.length; i += 4)"
        "  if (Math.abs(d[i] - want[0]) + Math.abs(d[i + 1] - want[1]) + Math.abs(d[i + 2] - want[2]) < 6) n++;"
        "return n;"
    )
    palette = browser.execute_script("return hello.feet.palette")
    browser.find_element(By.ID, "pause").click()
    phase = wait(browser, "return frame.paused && frame.feet.phase")
    assert browser.execute_script(colour_pixels, palette[phase]) > 100, phase
    assert browser.execute_script(colour_pixels, palette["cop"]) > 50
    browser.find_element(By.ID, "pause").click()
    # Its teaching views (opened now: the strip makes the scene smaller): the zero dynamics of
    # both phases and the stride map drawn; RABBIT's other views greyed, with the reason.
    browser.find_element(By.ID, "teach-on").click()
    assert wait(browser, "return views && views.feet && views.feet.roll.length > 0")
    assert wait(browser, f"{INK} return ink('teach-zd') > 500 && ink('teach-stride') > 500")
    for canvas in ["teach-constraints", "teach-energy"]:
        assert "off" in browser.find_element(By.ID, canvas).get_attribute("class"), canvas
    # The gait selector restarts the run on another gait; speed × reaches the session.
    star = browser.execute_script("return views.feet.zeta_star")
    Select(browser.find_element(By.ID, "gait")).select_by_value("feet7-0.8.json")
    assert wait(browser, "return frame.gait === 'feet7-0.8' && frame.t < 0.5")
    # Another gait, another orbit: its curves come again.
    assert wait(browser, "return views.gait === 'feet7-0.8' && views.feet.zeta_star") != star
    rate = browser.find_element(By.ID, "rate")
    rate.click()
    rate.send_keys(Keys.END)
    assert wait(browser, "return frame.rate > 3.9 && frame.rate") == pytest.approx(3.98, abs=0.02)
    # Back to RABBIT: its links and its controls again.
    Select(browser.find_element(By.ID, "robot")).select_by_value("rabbit")
    assert wait(browser, "return frame && !frame.feet && frame.links.length") == 5
    assert browser.find_element(By.ID, "mass").is_enabled()
    assert not browser.find_element(By.ID, "feet-panel").is_displayed()
