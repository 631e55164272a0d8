"""The built book as a reader meets it: every page and every lecture deck, opened in headless
Chromium from a server on 127.0.0.1, with every other host unreachable.

The book is built first if ``_build/html`` is not fresh (``cagelab.book.build``: the same build
as ``make book``, which then has nothing left to do). Each page fails on: a request to a host
other than 127.0.0.1, a failed request (or an HTTP error), a console error, math left
untypeset (``$``, ``\\(``, ``\\[`` in the text outside code), an image that did not load,
and, at 1280 px, content wider than the text column (cut off, or needing a horizontal scroll
bar); at 390 px (a phone), a page wider than the window. The interactive 3D scenes
(``scenes/*.html``, vtk.js) are pages of their own too, and load in the chapters' iframes. Decks fail on the same, less the column (reveal.js scales each slide to the window),
and on a missing plugin (speaker notes, math), a broken overview or a missing chapter link.

Needs Debian's ``chromium`` and ``chromium-driver`` (``.ci/run`` installs them) and selenium;
the tests skip, saying so, only where no browser can be had. ``CAGELAB_SCREENSHOTS=dir``
saves a screenshot of each page there.
"""
from __future__ import annotations

import functools
import http.server
import json
import os
import sys
import threading
from pathlib import Path
from urllib.parse import urlsplit

import pytest

from cagelab.grading.exercises import ROOT

CHROMIUM = [os.environ.get("CAGELAB_CHROMIUM", ""), "/usr/bin/chromium", "/usr/bin/chromium-browser"]
DRIVER = [os.environ.get("CAGELAB_CHROMEDRIVER", ""), "/usr/bin/chromedriver"]
WIDTH, HEIGHT = 1280, 900
#: A narrow phone: no page may be wider than the window (code blocks scroll inside themselves).
PHONE_WIDTH, PHONE_HEIGHT = 390, 844

#: Defects already filed in issue 12 on pages whose notebooks are being edited elsewhere:
#: the page's test is an expected failure (not strict) while the listed checks find them, and
#: fails as usual on any other check. Remove an entry once its page is mended.
KNOWN: dict[str, dict[str, str]] = {}


def _first(paths):
    return next((p for p in paths if p and Path(p).is_file() and os.access(p, os.X_OK)), None)


def _browser_or_skip():
    try:
        import selenium  # noqa: F401
    except ImportError:
        pytest.skip("no browser test: selenium is not installed (pip install -r requirements.txt)")
    chromium, driver = _first(CHROMIUM), _first(DRIVER)
    if not chromium or not driver:
        pytest.skip("no browser test: no headless Chromium here (Debian: apt-get install chromium "
                    "chromium-driver; .ci/run installs them)")
    return chromium, driver


def _pages(html):
    """Every HTML page of the book and every deck (not the assets' own files)."""
    skip = {"_static", "_sources", "_images", "reveal", "mathjax", "ipython", "jupyter_execute"}
    return sorted(str(p.relative_to(html)) for p in html.rglob("*.html")
                  if not skip & set(p.relative_to(html).parts))


@pytest.fixture(scope="module")
def browser_paths():
    return _browser_or_skip()


@pytest.fixture(scope="module")
def site(browser_paths):
    """``_build/html`` (built if stale), served on 127.0.0.1: yields (root URL, html dir)."""
    from cagelab.book import build
    html = build.build(ROOT)

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    class Server(http.server.ThreadingHTTPServer):
        def handle_error(self, request, client_address):
            # the browser may drop a request it no longer needs (leaving a page): not an error
            if not isinstance(sys.exc_info()[1], (BrokenPipeError, ConnectionResetError)):
                super().handle_error(request, client_address)

    server = Server(("127.0.0.1", 0), functools.partial(Quiet, directory=str(html)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/", html
    server.shutdown()
    server.server_close()


@pytest.fixture(scope="module")
def driver(browser_paths, tmp_path_factory):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium, chromedriver = browser_paths
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", "--hide-scrollbars", f"--window-size={WIDTH},{HEIGHT}",
                 # every host but ours is unreachable: a request to one fails and is reported
                 "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
                 f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    try:
        drv = webdriver.Chrome(options=options, service=Service(executable_path=chromedriver))
    except Exception as e:                                    # pragma: no cover
        pytest.skip(f"no browser test: Chromium did not start ({type(e).__name__}: {e})")
    drv.set_page_load_timeout(120)
    drv.set_script_timeout(120)
    yield drv
    drv.quit()


_SETTLE = """
const done = arguments[arguments.length - 1];
(async () => {
  for (const img of document.images) img.loading = "eager";
  await new Promise(r => setTimeout(r, 200));
  if (window.Reveal) {
    for (let i = 0; i < 600 && !Reveal.isReady(); i++) await new Promise(r => setTimeout(r, 50));
  }
  for (let i = 0; i < 600 && window.MathJax && !(MathJax.startup && MathJax.startup.promise); i++)
    await new Promise(r => setTimeout(r, 50));
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
    if (window.Reveal && MathJax.typesetPromise) await MathJax.typesetPromise();
  }
  await Promise.all(Array.from(document.images).map(img => img.complete ? null :
      new Promise(r => { img.onload = img.onerror = r; setTimeout(r, 10000); })));
  done(true);
})().catch(e => done(String(e)));
"""

_INSPECT = """
const out = {math: [], images: [], width: []};
const main = document.querySelector("article.bd-article") || document.querySelector(".reveal .slides")
             || document.body;
// math left untypeset: TeX delimiters in the text outside code and typeset math
const clone = main.cloneNode(true);
clone.querySelectorAll("pre, code, script, style, textarea, mjx-container, .MathJax, mjx-assistive-mml, aside.notes")
     .forEach(e => e.remove());
const text = clone.textContent;
for (const pattern of [/\\$[^$\\n]{0,60}/g, /\\\\\\([^\\n]{0,60}/g, /\\\\\\[[^\\n]{0,60}/g, /\\\\begin\\{[^\\n]{0,60}/g]) {
  for (const m of text.matchAll(pattern)) out.math.push(m[0]);
}
for (const img of document.images) {
  if (!img.complete || img.naturalWidth === 0) out.images.push(img.currentSrc || img.src);
}
out.image_count = document.images.length;
if (main.matches("article.bd-article")) {
  const right = main.getBoundingClientRect().right;
  const describe = e => e.tagName.toLowerCase() + (e.className ? "." + String(e.className).split(" ")[0] : "")
                        + ": " + (e.textContent || "").trim().slice(0, 50);
  for (const e of main.querySelectorAll("*")) {
    const style = getComputedStyle(e);
    if (style.display === "none" || style.visibility === "hidden") continue;
    if (["auto", "scroll"].includes(style.overflowX) && e.scrollWidth > e.clientWidth + 1)
      out.width.push("scrolls " + (e.scrollWidth - e.clientWidth) + " px: " + describe(e));
    else if (e.getBoundingClientRect().right > right + 1 && !e.closest("mjx-container"))
      out.width.push("cut off " + Math.round(e.getBoundingClientRect().right - right) + " px: " + describe(e));
  }
  out.width = [...new Set(out.width)];
}
return out;
"""


def _network(entries, origin):
    """Requests to other hosts and failed requests, from Chromium's performance log."""
    other, failed, urls = [], [], {}
    for entry in entries:
        message = json.loads(entry["message"])["message"]
        method, params = message.get("method"), message.get("params", {})
        if method == "Network.requestWillBeSent":
            url = params["request"]["url"]
            urls[params["requestId"]] = url
            parts = urlsplit(url)
            if parts.scheme not in ("data", "blob", "about") and parts.hostname != "127.0.0.1":
                other.append(url)
        elif method == "Network.loadingFailed" and not params.get("canceled"):
            failed.append(f"{urls.get(params['requestId'], '?')}: {params.get('errorText')}")
        elif method == "Network.responseReceived" and params["response"]["status"] >= 400:
            failed.append(f"{params['response']['url']}: HTTP {params['response']['status']}")
    return other, failed


def _visit(driver, url):
    driver.get("about:blank")
    driver.get_log("performance"), driver.get_log("browser")      # drop what came before
    driver.get(url)
    settled = driver.execute_async_script(_SETTLE)
    report = driver.execute_script(_INSPECT)
    report["settled"] = settled
    report["other_hosts"], report["failed"] = _network(driver.get_log("performance"), url)
    report["console"] = [f"{e['level']}: {e['message']}" for e in driver.get_log("browser")
                         if e["level"] == "SEVERE"]
    return report


def _save_screenshot(driver, page):
    folder = os.environ.get("CAGELAB_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(Path(folder) / (page.replace("/", "__") + ".png")))


def _check(report, page, checks):
    problems = {name: report[key] for name, key in checks if report[key]}
    if report["settled"] is not True:
        problems["settle"] = [report["settled"]]
    known = KNOWN.get(page, {})
    unexpected = {k: v for k, v in problems.items() if k not in known}
    summary = "\n".join(f"  {k}: {len(v)}: {v[:8]}" for k, v in problems.items())
    assert not unexpected, f"{page}:\n{summary}"
    if problems:
        pytest.xfail("; ".join(known[k] for k in problems))


BOOK_CHECKS = [("other hosts", "other_hosts"), ("failed requests", "failed"),
               ("console", "console"), ("math", "math"), ("images", "images"), ("width", "width")]


def test_every_page(site, driver):
    """Every page of the book, one after the other (the list comes from the fresh build)."""
    root, html = site
    pages = [p for p in _pages(html) if not p.startswith("lectures/")]
    assert "chapters/intro.html" in pages and "chapters/bibliography.html" in pages, pages
    failures, expected = [], []
    for page in pages:
        report = _visit(driver, root + page)
        _save_screenshot(driver, page)
        deck = html / "lectures" / f"{Path(page).stem}.html"
        if page.startswith("chapters/") and (ROOT / "lectures" / f"{Path(page).stem}.md").is_file():
            href = driver.execute_script(
                'const a = document.querySelector(".cagelab-deck a"); return a && a.getAttribute("href");')
            if href != f"../lectures/{deck.name}" or not deck.is_file():
                failures.append(f"{page}: no link to its deck {deck.name} ({href})")
        try:
            _check(report, page, BOOK_CHECKS)
        except AssertionError as e:
            failures.append(str(e))
        except pytest.xfail.Exception as e:
            expected.append(f"{page}: {e}")
        print(f"{page}: {report['image_count']} images")
    assert not failures, "\n".join(failures)
    for line in expected:
        print("known (issue 12):", line)


_PAGE_OVERFLOW = """
const width = window.innerWidth;
const page = document.scrollingElement.scrollWidth;
const wide = [];
if (page > width + 1) {
  for (const e of document.body.querySelectorAll("*")) {
    const r = e.getBoundingClientRect();
    if (r.right > width + 1 && !e.closest("pre, .highlight, mjx-container, .MathJax, table")) {
      const style = getComputedStyle(e);
      if (style.display === "none" || style.visibility === "hidden") continue;
      wide.push(e.tagName.toLowerCase() + (e.className ? "." + String(e.className).split(" ")[0] : "")
                + " right " + Math.round(r.right) + ": " + (e.textContent || "").trim().slice(0, 40));
    }
  }
}
return {window: width, page: page, wide: wide.slice(-8)};
"""


def test_every_page_on_a_phone(site, driver):
    """At 390 px, no page of the book is wider than the window: nothing needs a horizontal
    scroll of the whole page (a code block or a table may scroll inside itself)."""
    root, html = site
    pages = [p for p in _pages(html) if not p.startswith("lectures/")]
    driver.set_window_size(PHONE_WIDTH, PHONE_HEIGHT)
    failures = []
    try:
        for page in pages:
            report = _visit(driver, root + page)
            _save_screenshot(driver, page + "@390")
            width = driver.execute_script(_PAGE_OVERFLOW)
            if width["page"] > width["window"] + 1:
                failures.append(f"{page}: {width['page']} px wide in a {width['window']} px window; "
                                f"sticking out: {width['wide']}")
            problems = {name: report[key] for name, key in BOOK_CHECKS[:-1] if report[key]}
            if problems:
                failures.append(f"{page} at {PHONE_WIDTH} px: {problems}")
    finally:
        driver.set_window_size(WIDTH, HEIGHT)
    assert not failures, "\n".join(failures)


def test_every_deck(site, driver):
    root, html = site
    decks = [p for p in _pages(html) if p.startswith("lectures/")]
    names = {Path(p).name for p in decks}
    assert "index.html" in names and len(names) >= 6, decks
    failures = []
    for page in decks:
        report = _visit(driver, root + page)
        _save_screenshot(driver, page)
        problems = {name: report[key] for name, key in BOOK_CHECKS[:-1] if report[key]}
        if report["settled"] is not True:
            problems["settle"] = [report["settled"]]
        if page != "lectures/index.html":
            state = driver.execute_script("""
                const ids = Reveal.getPlugins ? Object.keys(Reveal.getPlugins()) : [];
                Reveal.toggleOverview(true); const overview = Reveal.isOverview(); Reveal.toggleOverview(false);
                const link = document.querySelector(".cagelab-chapter a");
                return {plugins: ids, overview: overview, chapter: link && link.getAttribute("href"),
                        slides: Reveal.getTotalSlides(), notes: document.querySelectorAll("aside.notes").length};
            """)
            stem = Path(page).stem
            if not {"notes", "mathjax3"} <= set(state["plugins"]):
                problems["plugins"] = state["plugins"]
            if not state["overview"]:
                problems["overview"] = ["Reveal.toggleOverview did not open the overview"]
            if state["chapter"] != f"../chapters/{stem}.html" or not (html / "chapters" / f"{stem}.html").is_file():
                problems["chapter link"] = [state["chapter"]]
            if state["notes"] < 1 or state["slides"] < 5:
                problems["content"] = [state]
        if problems:
            failures.append(f"{page}: {problems}")
    assert not failures, "\n".join(failures)
