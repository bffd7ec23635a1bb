"""``ltlrl show`` pages in a real browser: Debian's Chromium, driven by Selenium and the system chromedriver.

The tests click through a certified run and a failing one and assert what a person sees at given steps:
the cell each robot disc is drawn in, which automaton state is highlighted, the letter, the ✗ banner.
They also check that the page fetches nothing (it must work offline) and take screenshots; with
``LTLRL_SCREENSHOTS=docs/img`` the screenshots go to the documentation (``show_certified.png``,
``show_counterexample.png``). Skipped, with the reason, only when no browser is installed
(``apt-get install chromium chromium-driver``; CI installs them). No driver or browser is ever downloaded:
the driver's path is given to Selenium, and Selenium Manager is disabled.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ltlrl.cli import main
from ltlrl.render.graphviz import dot_available
from ltlrl.verify import verify_run
from ltlrl.verify.dot import certificate_automaton

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
#: The screenshots the docs show (made by this file with LTLRL_SCREENSHOTS=docs/img).
SCREENSHOTS = ("show_certified.png", "show_counterexample.png")

webdriver = pytest.importorskip("selenium.webdriver",
                                reason="selenium is not installed (pip install selenium)")
pytest.importorskip("matplotlib")
pytestmark = pytest.mark.skipif(not dot_available(), reason="Graphviz's dot is not installed")


def _missing_browser() -> str | None:
    for path, package in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if not os.access(path, os.X_OK):
            return f"no browser: {path} is missing (apt-get install {package})"
    return None


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    reason = _missing_browser()
    if reason is not None:
        pytest.skip(reason)
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.selenium_manager import SeleniumManager

    def no_downloads(*_args: Any, **_kwargs: Any) -> Any:
        raise AssertionError("Selenium Manager must not run (it would download a driver)")

    original = SeleniumManager.binary_paths
    SeleniumManager.binary_paths = no_downloads  # type: ignore[method-assign]
    profile = tempfile.mkdtemp(prefix="ltlrl-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--disable-quic", "--window-size=1400,1050", f"--user-data-dir={profile}"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        SeleniumManager.binary_paths = original  # type: ignore[method-assign]
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("pages")
    made = {"certified": out / "certified.html", "counterexample": out / "counterexample.html",
            "formula": out / "formula.html"}
    assert main(["show", str(CASES / "reach_avoid_5x5_ok"), "-o", str(made["certified"])]) == 0
    assert main(["show", str(CASES / "tiny_enters_obstacle"), "-o", str(made["counterexample"])]) == 0
    assert main(["show", "--formula", "a U b", "-o", str(made["formula"])]) == 0
    return made


def _open(browser: Any, page: Path) -> None:
    browser.get(page.as_uri())
    _wait(browser, lambda: browser.find_element("tag name", "body").get_attribute("data-ready") == "true")


def _wait(browser: Any, ok: Any, timeout: float = 10.0) -> None:
    end = time.monotonic() + timeout
    while not ok():
        if time.monotonic() > end:
            raise AssertionError("the page did not get there in time")
        time.sleep(0.05)


def _text(browser: Any, element_id: str) -> str:
    return str(browser.find_element("id", element_id).text)


def _drawn_cell(browser: Any, agent: int) -> tuple[int, int]:
    """The grid cell whose drawn square contains robot ``agent``'s disc, as a person sees it."""
    found = browser.execute_script(
        """
        const disc = document.getElementById('robot-' + arguments[0]).getBoundingClientRect();
        const x = disc.left + disc.width / 2, y = disc.top + disc.height / 2;
        for (const g of document.querySelectorAll('#grid-pane g[id^="cell-"]')) {
          const r = g.getBoundingClientRect();
          if (x >= r.left && x < r.right && y >= r.top && y < r.bottom) { return g.id; }
        }
        return null;
        """, agent)
    assert found is not None, f"robot {agent}'s disc is drawn outside the grid"
    _, r, c = found.split("-")
    return int(r), int(c)


def _highlighted(browser: Any) -> list[int]:
    ids = browser.execute_script(
        "return Array.from(document.querySelectorAll('#aut-pane .node.current')).map(n => n.id);")
    return sorted(int(i.removeprefix("aut_q")) for i in ids)


def _step(browser: Any) -> int:
    return int(browser.find_element("tag name", "body").get_attribute("data-step"))


def _settle(browser: Any) -> None:
    time.sleep(0.45)  # the robots glide for 0.35 s


def _screenshot(browser: Any, tmp_path: Path, name: str) -> Path:
    target = tmp_path / name
    browser.save_screenshot(str(target))
    data = target.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    docs = os.environ.get("LTLRL_SCREENSHOTS")
    if docs:
        Path(docs).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(target, Path(docs) / name)
    return target


def test_certified_run_step_by_step(browser: Any, pages: dict[str, Path], tmp_path: Path) -> None:
    cert = verify_run(CASES / "reach_avoid_5x5_ok")
    assert cert.certified and cert.witness is not None
    steps = cert.witness.steps
    _open(browser, pages["certified"])
    assert _text(browser, "verdict").startswith("✓ certified")
    assert _step(browser) == 0 and _text(browser, "time") == f"t = 0 of {len(steps) - 1}"
    assert _drawn_cell(browser, 0) == (0, 0) and _drawn_cell(browser, 1) == (0, 4)
    assert _highlighted(browser) == [steps[0].automaton]
    assert not browser.find_element("id", "failure").is_displayed()
    for _ in range(6):
        browser.find_element("id", "next").click()
    _settle(browser)
    s = steps[6]
    assert _step(browser) == 6 and _text(browser, "time").startswith("t = 6")
    assert [_drawn_cell(browser, i) for i in range(2)] == list(s.positions)
    assert _highlighted(browser) == [s.automaton]
    assert _text(browser, "letter") == ("{" + ", ".join(s.label) + "}" if s.label else "∅")
    assert _text(browser, "robots").splitlines()[0] == f"r1 ({s.positions[0][0]}, {s.positions[0][1]}) " \
        f"{s.options[0] or 'idle'}"
    _screenshot(browser, tmp_path, "show_certified.png")
    # the slider, the keyboard, and the lasso going round its cycle
    last = len(steps) - 1
    browser.execute_script("const s = document.getElementById('slider'); s.value = arguments[0];"
                           "s.dispatchEvent(new Event('input'));", last)
    _settle(browser)
    assert _step(browser) == last and _highlighted(browser) == [steps[last].automaton]
    assert "accepting" in _text(browser, "state") and "↻" in _text(browser, "loopnote")
    assert [_drawn_cell(browser, i) for i in range(2)] == list(steps[last].positions)
    body = browser.find_element("tag name", "body")
    body.send_keys("\ue014")  # arrow right: from the last step back to the start of the cycle
    assert _step(browser) == len(cert.witness.prefix)
    body.send_keys("\ue012")  # arrow left
    assert _step(browser) == len(cert.witness.prefix) - 1
    browser.find_element("id", "first").click()
    assert _step(browser) == 0
    # play moves on by itself, pause stops it
    browser.find_element("id", "play").click()
    _wait(browser, lambda: _step(browser) >= 2)
    browser.find_element("id", "play").click()
    assert body.get_attribute("data-playing") == "false"
    stopped = _step(browser)
    time.sleep(1.2)
    assert _step(browser) == stopped
    body.send_keys(" ")  # space plays and pauses too
    assert body.get_attribute("data-playing") == "true"
    body.send_keys(" ")
    assert body.get_attribute("data-playing") == "false"
    body.send_keys("\ue011")  # Home
    assert _step(browser) == 0


def test_counterexample_shows_the_failing_step(browser: Any, pages: dict[str, Path], tmp_path: Path) -> None:
    cert = verify_run(CASES / "tiny_enters_obstacle")
    cex = cert.counterexample
    assert cex is not None and cex.at == 2
    aut = certificate_automaton(cert)
    _open(browser, pages["counterexample"])
    assert _text(browser, "verdict") == "✗ violated: t=2: agent r1 enters obstacle at (1, 1)"
    chips = browser.find_elements("css selector", "#timeline li")
    assert [c.text for c in chips] == ["0", "1", "✗2", "3", "↻4"]
    assert "bad" in chips[2].get_attribute("class")
    chips[1].click()
    _settle(browser)
    assert _step(browser) == 1 and not browser.find_element("id", "failure").is_displayed()
    assert _drawn_cell(browser, 0) == (0, 1) and _highlighted(browser) == [aut.initial]
    assert "✓ !obs" in _text(browser, "invariants")
    browser.find_element("tag name", "body").send_keys("\ue014")
    _settle(browser)
    assert _step(browser) == 2
    failure = browser.find_element("id", "failure")
    assert failure.is_displayed() and failure.text == "✗ t=2: agent r1 enters obstacle at (1, 1)"
    assert _drawn_cell(browser, 0) == (1, 1)  # the robot stands on the obstacle
    assert _text(browser, "letter") == "{obs}"
    assert _highlighted(browser) == []  # no run of the automaton of φ can read {obs}
    assert _text(browser, "state") == f"none: no edge from q = {aut.initial} allows {{obs}} ✗"
    stuck = browser.execute_script(
        "return Array.from(document.querySelectorAll('#aut-pane .node.stuck')).map(n => n.id);")
    assert stuck == [f"aut_q{aut.initial}"]  # where the run of the automaton dies, marked
    assert "✗ !obs" in _text(browser, "invariants")
    mark = browser.find_element("id", "mark-0")
    assert "active" in mark.get_attribute("class")  # the ✗ on the grid lights up at its step
    _screenshot(browser, tmp_path, "show_counterexample.png")


def test_formula_page_steps_through_both_words(browser: Any, pages: dict[str, Path]) -> None:
    _open(browser, pages["formula"])
    buttons = browser.find_elements("css selector", "#runs button")
    assert [b.text for b in buttons] == ["the accepted word", "the rejected word"]
    assert _text(browser, "verdict").startswith("✓ accepted")
    buttons[1].click()
    assert _text(browser, "verdict").startswith("✗ rejected") and _step(browser) == 0
    assert buttons[1].get_attribute("aria-pressed") == "true"
    assert not browser.find_element("id", "invariants").is_displayed()  # a formula has no invariants
    # the automaton enlarged over the whole window: the keys still step the run, the pane says where
    buttons[0].click()
    pane = browser.find_element("id", "aut-pane")
    pane.find_element("css selector", "button.zoom").click()
    assert "zoomed" in pane.get_attribute("class")
    svg = pane.find_element("css selector", ".svg svg").rect
    assert svg["height"] > 0.6 * browser.execute_script("return window.innerHeight") or \
        svg["width"] > 0.9 * browser.execute_script("return window.innerWidth")
    browser.find_element("tag name", "body").send_keys("\ue014")  # arrow right
    assert _step(browser) == 1
    assert pane.find_element("css selector", ".zoom-status").text.startswith("t = 1 · letter ")
    browser.find_element("tag name", "body").send_keys("\ue00c")  # Escape
    assert "zoomed" not in pane.get_attribute("class")
    assert not pane.find_element("css selector", ".zoom-status").is_displayed()


def test_pages_fetch_nothing(browser: Any, pages: dict[str, Path]) -> None:
    for page in pages.values():
        text = page.read_text(encoding="utf-8")
        assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", text), page.name
        assert "<link" not in text and "@import" not in text, page.name
        _open(browser, page)
        fetched = browser.execute_script("return performance.getEntriesByType('resource').map(e => e.name);")
        assert fetched == [], f"{page.name} fetched {fetched}"
        assert browser.get_log("browser") == [] if hasattr(browser, "get_log") else True


def test_committed_screenshots() -> None:
    """The docs show the screenshots this file takes (LTLRL_SCREENSHOTS=docs/img pytest tests/browser)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    tutorial = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    for name in SCREENSHOTS:
        data = (ROOT / "docs" / "img" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
        assert f"img/{name}" in readme + tutorial, f"docs/img/{name} is not shown in the README or tutorial"
