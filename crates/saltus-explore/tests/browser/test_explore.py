"""End-to-end tests of `saltus explore` in a real headless browser (Debian's chromium, driven by
playwright), against the CLI as the oracle: every number the page shows must be the very text
the CLI's --json writes for the same parameters, and every download the very bytes the CLI
writes. Run by run.sh, which builds the binaries and sets the environment:

  SALTUS_BIN       the CLI (`saltus`)
  CHROMIUM         the browser
  ARTEFACTS        directory for screenshots and latency.json
"""

import json
import os
import re
import socket
import statistics
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest
from PIL import Image, ImageStat
from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[4]
SALTUS = os.environ["SALTUS_BIN"]
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
ARTEFACTS = Path(os.environ.get("ARTEFACTS", ROOT / "target" / "explore-browser"))
SCREENSHOTS = ARTEFACTS / "screenshots"
SCENARIO = ROOT / "examples" / "scenarios" / "grandstand.toml"
TWO_MODES = ROOT / "examples" / "scenarios" / "two_mode_tier.toml"
LISTED_MODES = ROOT / "examples" / "scenarios" / "two_mode_crosscheck.toml"
LATENCY = {}
# The latency limits hold for a release build; another profile's figures are recorded only.
RELEASE = os.environ.get("PROFILE", "release") == "release"

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def cli(*args, cwd=None):
    """The CLI's stdout (it must succeed)."""
    r = subprocess.run([SALTUS, *args], capture_output=True, text=True, cwd=cwd)
    assert r.returncode == 0, r.stderr
    return r.stdout


def cli_error(*args):
    """The CLI's one-line error, without its `saltus: ` prefix (it must fail)."""
    r = subprocess.run([SALTUS, *args], capture_output=True, text=True)
    assert r.returncode != 0
    return r.stderr.strip().removeprefix("saltus: ")


def token(json_text, key):
    """The raw text of the first number (or string) at `key` in JSON text, as written."""
    m = re.search(r'"%s":("[^"]*"|[^,}\]]+)' % re.escape(key), json_text)
    assert m, f"{key} not in {json_text[:200]}"
    return m.group(1).strip('"')


class Server:
    """`saltus explore` on a free port, its output directory a fresh temporary one."""

    def __init__(self, *args):
        self.out = tempfile.mkdtemp(prefix="saltus-explore-out-")
        self.proc = subprocess.Popen(
            [SALTUS, "explore", *args, "--no-open", "--out", self.out],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        line = self.proc.stdout.readline()
        m = re.search(r"serving (http://127\.0\.0\.1:\d+/)", line)
        assert m, line + self.proc.stderr.read()
        self.url = m.group(1)
        self.notice = line

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        profile = tempfile.mkdtemp(prefix="saltus-explore-chromium-")
        # A fresh profile (playwright passes it as --user-data-dir).
        context = p.chromium.launch_persistent_context(
            profile,
            executable_path=CHROMIUM,
            args=FLAGS,
            headless=True,
            viewport={"width": 1400, "height": 1000},
            accept_downloads=True,
        )
        yield context
        context.close()


@pytest.fixture(scope="module")
def model_server():
    s = Server()
    yield s
    s.stop()


@pytest.fixture(scope="module")
def scenario_server():
    s = Server(str(SCENARIO))
    yield s
    s.stop()


@pytest.fixture(scope="module")
def modes_server():
    s = Server(str(TWO_MODES))
    yield s
    s.stop()


@pytest.fixture(scope="module")
def listed_modes_server():
    s = Server(str(LISTED_MODES))
    yield s
    s.stop()


def open_page(browser, server):
    page = browser.new_page()
    page.errors = []
    page.foreign = []
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    # A refused value is answered 400 with its message, which the browser logs: not an error of
    # the page.
    page.on(
        "console",
        lambda m: page.errors.append(m.text)
        if m.type == "error" and "status of 400" not in m.text
        else None,
    )
    page.on(
        "request",
        lambda r: None if r.url.startswith(server.url) or r.url.startswith("blob:") else page.foreign.append(r.url),
    )
    page.goto(server.url)
    page.wait_for_selector("body[data-ready='1']")
    page.wait_for_selector("body[data-sim-drawn]")
    return page


def not_blank(path):
    """Pixel statistics of a screenshot: a page of drawn figures has spread and many colours."""
    im = Image.open(path).convert("RGB")
    grey = im.convert("L")
    spread = ImageStat.Stat(grey).stddev[0]
    colours = len(im.getcolors(maxcolors=1 << 20) or [])
    # The share of pixels away from the page's light background.
    hist = grey.histogram()
    dark = sum(hist[:200]) / (im.width * im.height)
    assert spread > 15, f"{path}: grey spread {spread:.1f}"
    assert colours > 50, f"{path}: {colours} colours"
    assert dark > 0.02, f"{path}: {dark:.3f} of the pixels drawn"
    return {"grey_stddev": spread, "colours": colours, "drawn_fraction": dark}


def screenshot(page, name):
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    page.screenshot(path=str(path), full_page=True)
    LATENCY.setdefault("screenshots", {})[name] = not_blank(path)
    return path


def canvas_hash(page, id):
    return page.evaluate(f"document.getElementById('{id}').toDataURL()")


def set_slider(page, id, value):
    """Moves a range input as a drag does: sets its value and fires `input`."""
    page.evaluate(
        """([id, v]) => { const s = document.getElementById(id); s.value = v;
             s.dispatchEvent(new Event('input', {bubbles: true})); }""",
        [id, value],
    )


def wait_drawn(page, values):
    page.wait_for_function(
        "v => document.body.dataset.simDrawn === v", arg=json.dumps(values, separators=(",", ":"))
    )


def shown(page, key):
    return page.text_content(f"#n-{key}")


def check_numbers_against_cli(page, gamma, omega, eta):
    page.wait_for_function(
        "v => document.body.dataset.lyapDrawn === v",
        arg=json.dumps({"gamma": gamma, "omega": omega, "eta": eta}, separators=(",", ":")),
    )
    args = ["--gamma", gamma, "--omega", omega, "--eta", eta, "--json"]
    sim = cli("simulate", *args)
    lyap = cli("lyapunov", *args)
    assert shown(page, "period") == token(sim, "period")
    assert shown(page, "regime") == token(sim, "regime")
    for key in ["events_per_period", "f_min", "z_max", "contact_ratio", "grazing_eta"]:
        assert shown(page, key) == token(sim, key), key
    lam = re.search(r'"exponents_per_period":\[([^,]+),', lyap).group(1)
    assert shown(page, "lambda1") == lam


# ---------------------------------------------------------------------------------------------


def test_page_loads_offline_and_says_where_it_listens(browser, model_server):
    assert "bound to 127.0.0.1 only" in model_server.notice
    page = open_page(browser, model_server)
    check_numbers_against_cli(page, "0.1", "0.9", "1")
    assert page.errors == []
    assert page.foreign == [], "the page fetched from elsewhere"
    screenshot(page, "attractor")
    page.close()


def test_slider_moves_figure_and_numbers_to_the_cli_values(browser, model_server):
    page = open_page(browser, model_server)
    before = [canvas_hash(page, c) for c in ["c-timeseries", "c-phase", "c-section"]]
    times = []
    for eta in ["1.2", "1.5", "1.8", "2.05", "2.2", "1.3", "0.5", "1.9", "2.4", "1.8"]:
        n = page.evaluate("window.saltusTimings.length")
        set_slider(page, "eta-slider", eta)
        wait_drawn(page, {"gamma": "0.1", "omega": "0.9", "eta": eta})
        t = page.evaluate(f"window.saltusTimings.slice({n})")
        times.append(t[-1]["ms"])
    after = [canvas_hash(page, c) for c in ["c-timeseries", "c-phase", "c-section"]]
    assert all(a != b for a, b in zip(before, after)), "a figure did not change"
    check_numbers_against_cli(page, "0.1", "0.9", "1.8")
    # The other two sliders.
    set_slider(page, "omega-slider", "1.1")
    wait_drawn(page, {"gamma": "0.1", "omega": "1.1", "eta": "1.8"})
    set_slider(page, "gamma-slider", "0.15")
    wait_drawn(page, {"gamma": "0.15", "omega": "1.1", "eta": "1.8"})
    check_numbers_against_cli(page, "0.15", "1.1", "1.8")
    LATENCY["model_slider_ms"] = {
        "samples": times,
        "median": statistics.median(times),
        "max": max(times),
        "limit": 100,
    }
    assert not RELEASE or statistics.median(times) < 100, times
    screenshot(page, "attractor-eta-1.8")
    page.close()


def test_downloads_are_the_files_the_cli_writes(browser, model_server, tmp_path):
    page = open_page(browser, model_server)
    for fmt in ["csv", "parquet"]:
        with page.expect_download() as d:
            page.click(f"button[data-download='timeseries.{fmt}']")
        got = tmp_path / f"page.{fmt}"
        d.value.save_as(got)
        cli("simulate", "--gamma", "0.1", "--omega", "0.9", "--eta", "1", "--out", str(tmp_path / f"cli.{fmt}"))
        assert got.read_bytes() == (tmp_path / f"cli.{fmt}").read_bytes(), fmt
        assert (Path(model_server.out) / f"timeseries.{fmt}").read_bytes() == got.read_bytes()
    for fmt in ["png", "svg"]:
        with page.expect_download() as d:
            page.click(f"button[data-download='phase.{fmt}']")
        p = tmp_path / f"phase.{fmt}"
        d.value.save_as(p)
        head = p.read_bytes()[:64]
        assert head.startswith(b"\x89PNG") if fmt == "png" else b"<svg" in p.read_bytes()[:400]
    # Nothing but the fixed names was written, and only in the output directory.
    assert sorted(os.listdir(model_server.out)) == sorted(
        ["timeseries.csv", "timeseries.parquet", "phase_portrait.png", "phase_portrait.svg"]
    )
    page.close()


def test_bad_value_shows_the_library_error_beside_the_field(browser, model_server):
    page = open_page(browser, model_server)
    page.fill("#eta", "-1")
    page.dispatch_event("#eta", "change")
    page.wait_for_function("() => document.getElementById('err-eta').textContent !== ''")
    expected = cli_error("simulate", "--gamma", "0.1", "--omega", "0.9", "--eta=-1", "--json")
    assert page.text_content("#err-eta") == expected
    assert "bad" in page.get_attribute("#eta", "class")
    screenshot(page, "bad-value")
    page.fill("#omega", "abc")
    page.dispatch_event("#omega", "change")
    page.wait_for_function("() => document.getElementById('err-omega').textContent !== ''")
    assert "'abc'" in page.text_content("#err-omega")
    # Put right, the page works again.
    page.fill("#omega", "0.9")
    page.fill("#eta", "1.4")
    page.dispatch_event("#eta", "change")
    wait_drawn(page, {"gamma": "0.1", "omega": "0.9", "eta": "1.4"})
    assert page.text_content("#err-eta") == ""
    check_numbers_against_cli(page, "0.1", "0.9", "1.4")
    assert page.errors == []
    page.close()


def test_bifurcation_diagram_click_selects_eta(browser, model_server):
    page = open_page(browser, model_server)
    page.click("button[data-view='bifurcation']")
    page.click("#sweep-run")
    page.wait_for_selector("body[data-sweep-state='done']", timeout=120_000)
    # The located bifurcations are the CLI's `continue --json` values, digit for digit.
    cont = json.loads(cli("continue", "--param", "eta", "--from", "0", "--to", "2.5", "--json"))
    raw = cli("continue", "--param", "eta", "--from", "0", "--to", "2.5", "--json")
    values = re.findall(r'"kind":"[a-z-]+","branch":\d+,"value":([^,]+),', raw)
    rows = page.eval_on_selector_all("#bifurcations tbody tr td:nth-child(2)", "t => t.map(x => x.textContent)")
    assert rows == values[: len(cont["bifurcations"])]
    assert len(rows) > 3
    screenshot(page, "bifurcation")
    # A click at eta = 1.2 selects it (to the pixel's resolution).
    target = 1.2
    xy = page.evaluate(
        """t => { const p = window.saltusPlots.bifurcation; const a = p.area();
                 return [p.px(t), a.y + a.h / 2]; }""",
        target,
    )
    page.click("#c-bifurcation", position={"x": xy[0], "y": xy[1]})
    page.wait_for_selector("body[data-selected-eta]")
    eta = page.get_attribute("body", "data-selected-eta")
    span = 2.5 / page.evaluate("window.saltusPlots.bifurcation.area().w")
    assert abs(float(eta) - target) <= span, eta
    assert page.input_value("#eta") == eta
    wait_drawn(page, {"gamma": "0.1", "omega": "0.9", "eta": eta})
    check_numbers_against_cli(page, "0.1", "0.9", eta)
    screenshot(page, "bifurcation-selected")
    page.close()


def test_map_streams_is_cancelled_and_the_server_stays_responsive(browser, model_server):
    page = open_page(browser, model_server)
    page.click("button[data-view='map']")
    n = page.evaluate("window.saltusTimings.length")
    page.click("#map-run")
    page.wait_for_function("() => Number(document.body.dataset.mapRows || 0) >= 1", timeout=30_000)
    first = [t for t in page.evaluate(f"window.saltusTimings.slice({n})") if t["what"] == "map-first-rows"][0]["ms"]
    # The page's 100 x 100 map takes about 2 s on two cores: it runs to its end, and a map of
    # 100 x 2000 (about 40 s) is the one that is computing while the sliders move and that is
    # cancelled (with the small map alone the cancel raced its end: CI, session 33).
    page.wait_for_selector("body[data-map-state='done']", timeout=120_000)
    assert int(page.get_attribute("body", "data-map-rows")) == 100
    page.fill("#ny", "2000")
    page.evaluate("delete document.body.dataset.mapRows")
    page.click("#map-run")
    page.wait_for_function("() => Number(document.body.dataset.mapRows || 0) >= 1", timeout=30_000)
    # While the map computes: a slider's request and a plain request are answered.
    slow = []
    for eta in ["1.1", "1.6"]:
        m = page.evaluate("window.saltusTimings.length")
        set_slider(page, "eta-slider", eta)
        wait_drawn(page, {"gamma": "0.1", "omega": "0.9", "eta": eta})
        slow.append(page.evaluate(f"window.saltusTimings.slice({m})")[-1]["ms"])
    t0 = time.monotonic()
    info = json.load(urllib.request.urlopen(model_server.url + "api/info", timeout=5))
    info_ms = 1000 * (time.monotonic() - t0)
    assert info["out_dir"]
    rows_before = int(page.get_attribute("body", "data-map-rows"))
    screenshot(page, "map-streaming")
    page.click("#map-cancel")
    page.wait_for_selector("body[data-map-state='cancelled']", timeout=30_000)
    rows_at_cancel = int(page.get_attribute("body", "data-map-rows"))
    assert rows_before >= 1 and rows_at_cancel < 2000
    # Cancelled means stopped: no row arrives afterwards.
    time.sleep(1.0)
    assert int(page.get_attribute("body", "data-map-rows")) == rows_at_cancel
    LATENCY["map_100x100_first_rows_ms"] = {"value": first, "limit": 1000}
    LATENCY["slider_during_map_ms"] = slow
    LATENCY["info_during_map_ms"] = info_ms
    LATENCY["map_rows_before_cancel"] = rows_at_cancel
    assert not RELEASE or first < 1000, first
    # The job pool is free again: a small map runs to the end, and its download is the CLI's map.
    page.fill("#nx", "12")
    page.fill("#ny", "8")
    page.click("#map-run")
    page.wait_for_selector("body[data-map-state='done']", timeout=60_000)
    with page.expect_download() as d:
        page.click("button[data-download='map.csv']")
    got = Path(tempfile.mkdtemp()) / "map.csv"
    d.value.save_as(got)
    ref = Path(tempfile.mkdtemp()) / "map.csv"
    cli("map", "--x", "omega:0.5:1.5:12", "--y", "eta:0:3:8", "--gamma", "0.1", "--out", str(ref))
    assert got.read_bytes() == ref.read_bytes()
    # A click on the map selects its point.
    xy = page.evaluate(
        """() => { const p = window.saltusPlots.map; return [p.px(1.0), p.py(2.0)]; }"""
    )
    page.click("#c-map", position={"x": xy[0], "y": xy[1]})
    page.wait_for_function("() => document.body.dataset.selectedEta !== undefined")
    om, eta = page.input_value("#omega"), page.input_value("#eta")
    assert abs(float(om) - 1.0) < 0.01 and abs(float(eta) - 2.0) < 0.02
    wait_drawn(page, {"gamma": "0.1", "omega": om, "eta": eta})
    check_numbers_against_cli(page, "0.1", om, eta)
    screenshot(page, "map")
    page.close()


def assessment_latency(page, field, values, key):
    """Moves the slider of `field` through `values`, each time until the assessment with that
    value is drawn; the times from the slider's `input` to the redraw, recorded under `key`."""
    times = []
    for v in values:
        m = page.evaluate("window.saltusTimings.length")
        set_slider(page, field + "-slider", v)
        page.wait_for_function(
            "([f, v]) => document.body.dataset.assessDrawn && JSON.parse(document.body.dataset.assessDrawn)[f] === v",
            arg=[field, v],
        )
        times.append(page.evaluate(f"window.saltusTimings.slice({m})")[-1]["ms"])
    LATENCY[key] = {"samples": times, "median": statistics.median(times), "max": max(times), "limit": 300}
    return times


def check_scenario_downloads(page, scenario, tmp_path):
    """The page's time histories and run are the bytes of `assess --out`'s time_history.csv and
    of `simulate --scenario --out run.csv` of the same file."""
    out = tmp_path / "assess"
    cli("assess", str(scenario), "--out", str(out), cwd=ROOT)
    cli("simulate", "--scenario", str(scenario), "--out", str(tmp_path / "run.csv"), cwd=ROOT)
    for button, ref_file in [("assess.csv", out / "time_history.csv"), ("forces.csv", tmp_path / "run.csv")]:
        with page.expect_download() as d:
            page.click(f"button[data-download='{button}']")
        got = tmp_path / ("page-" + button)
        d.value.save_as(got)
        assert got.read_bytes() == ref_file.read_bytes(), button


def test_scenario_assessment_rate_slider_and_sweep(browser, scenario_server, tmp_path):
    page = open_page(browser, scenario_server)
    page.click("button[data-view='scenario']")
    page.wait_for_selector("body[data-assess-drawn]")
    ref = cli("assess", str(SCENARIO), "--json", cwd=ROOT)
    checks = page.eval_on_selector_all(
        "#sc-checks tbody tr", "rows => rows.map(r => [r.dataset.key, r.children[1].textContent, r.children[3].textContent])"
    )
    ref_checks = json.loads(ref)["checks"]
    assert [c[0] for c in checks] == [c["key"] for c in ref_checks]
    for (key, value, verdict), c in zip(checks, ref_checks):
        assert verdict == ("pass" if c["pass"] else "FAIL")
    raw_values = re.findall(r'"observed":([^,]+),"limit"', ref)
    assert [c[1] for c in checks] == raw_values
    screenshot(page, "scenario")
    # The downloads are the CLI's files: the time histories of `assess --out`, the run of
    # `simulate --scenario --out`.
    check_scenario_downloads(page, SCENARIO, tmp_path)
    # The rate slider: latency, and the CLI's assessment of the same scenario with that rate.
    times = assessment_latency(page, "rate_hz", ["2.1", "2.2", "1.9", "2.4", "2.05", "2.3"], "scenario_slider_ms")
    with page.expect_download() as d:
        page.click("button[data-download='scenario.toml']")
    sc = tmp_path / "grandstand-2.3.toml"
    d.value.save_as(sc)
    ref = cli("assess", str(sc), "--json")
    summary = dict(page.eval_on_selector_all("#sc-summary tbody tr", "rows => rows.map(r => [r.dataset.key, r.children[1].textContent])"))
    assert summary["max 1-s RMS (Wb), m/s^2"] == token(ref, "wddot_wb_rms1s_max_m_s2")
    assert summary["peak acceleration, %g"] == token(ref, "wddot_absmax_pct_g")
    assert summary["regime"] == json.loads(ref)["regime"]
    assert not RELEASE or statistics.median(times) < 300, times
    # A bad value: the library's message beside the field.
    page.fill("#structure_hz", "-4")
    page.dispatch_event("#structure_hz", "change")
    page.wait_for_function("() => document.getElementById('err-structure_hz').textContent !== ''")
    assert "structure.natural_hz = -4" in page.text_content("#err-structure_hz")
    page.fill("#structure_hz", "4.0")
    page.dispatch_event("#structure_hz", "change")
    page.wait_for_function("() => document.getElementById('err-structure_hz').textContent === ''")
    # The rate sweep is drawn as it computes.
    page.fill("#sweep_n", "12")
    counts = []
    page.click("#rate-run")
    page.wait_for_selector("body[data-rate-state='running']")
    while page.get_attribute("body", "data-rate-state") == "running":
        counts.append(int(page.get_attribute("body", "data-rate-rows") or 0))
        time.sleep(0.05)
    counts.append(int(page.get_attribute("body", "data-rate-rows")))
    assert page.get_attribute("body", "data-rate-state") == "done"
    assert counts[-1] == 12
    assert len({c for c in counts if 0 < c < 12}) >= 1, counts
    screenshot(page, "scenario-rate-sweep")
    assert page.errors == []
    page.close()


def test_a_scenario_of_several_modes_every_point_and_the_cli_files(browser, modes_server, tmp_path):
    page = open_page(browser, modes_server)
    page.click("button[data-view='scenario']")
    page.wait_for_selector("body[data-assess-drawn]")
    # The structure is the file's two modes (shown, not controls).
    assert page.is_hidden("#sc-structure")
    assert "1: 3.2 Hz, damping 0.015; 2: 5.1 Hz, damping 0.02" in page.text_content("#sc-modes")
    ref_text = cli("assess", str(TWO_MODES), "--json", cwd=ROOT)
    ref = json.loads(ref_text)
    # Every point in the figure's legend, in the CLI's order: the zones, then the tip.
    legend = page.text_content("#accel-legend").split()
    assert legend == [p["name"] for p in ref["points"]] == ["front", "back", "tip"]
    # Every check, at its point, with the CLI's value and verdict.
    checks = page.eval_on_selector_all(
        "#sc-checks tbody tr",
        "rows => rows.map(r => [r.dataset.key, r.dataset.point || null, r.children[1].textContent, r.children[3].textContent])",
    )
    assert [(c[0], c[1]) for c in checks] == [(c["key"], c.get("point")) for c in ref["checks"]]
    assert [c[3] for c in checks] == ["pass" if c["pass"] else "FAIL" for c in ref["checks"]]
    # (The page's digits are serde_json's shortest round-trip text: the same double.)
    assert [float(c[2]) for c in checks] == [c["observed"] for c in ref["checks"]]
    summary = dict(page.eval_on_selector_all("#sc-summary tbody tr", "rows => rows.map(r => [r.dataset.key, r.children[1].textContent])"))
    assert summary["regime"] == ref["regime"]
    largest = max(p["vibration"]["wddot_wb_rms1s_max_m_s2"] for p in ref["points"])
    assert float(summary["max 1-s RMS (Wb), m/s^2"]) == largest
    assert "empty mode 2" in summary and "occupied mode 1" in summary
    screenshot(page, "scenario-two-modes")
    # The downloads are the CLI's files.
    check_scenario_downloads(page, TWO_MODES, tmp_path)
    # Another rate: the page's scenario file, assessed by the CLI wherever it is saved (the modes'
    # CSV by its absolute path), gives the page's numbers.
    set_slider(page, "rate_hz-slider", "2.2")
    page.wait_for_function(
        "r => document.body.dataset.assessDrawn && JSON.parse(document.body.dataset.assessDrawn).rate_hz === r",
        arg="2.2",
    )
    with page.expect_download() as d:
        page.click("button[data-download='scenario.toml']")
    sc = tmp_path / "two-modes-2.2.toml"
    d.value.save_as(sc)
    ref = json.loads(cli("assess", str(sc), "--json"))
    summary = dict(page.eval_on_selector_all("#sc-summary tbody tr", "rows => rows.map(r => [r.dataset.key, r.children[1].textContent])"))
    assert float(summary["max 1-s RMS (Wb), m/s^2"]) == max(p["vibration"]["wddot_wb_rms1s_max_m_s2"] for p in ref["points"])
    assert summary["regime"] == ref["regime"]
    # A rate sweep with each mode's danger bands.
    page.fill("#sweep_n", "4")
    page.click("#rate-run")
    page.wait_for_function("() => document.body.dataset.rateState === 'done'", timeout=120000)
    assert page.get_attribute("body", "data-rate-rows") == "4"
    assert page.errors == []
    page.close()


def test_the_modes_a_file_lists_are_controls(browser, listed_modes_server, tmp_path):
    page = open_page(browser, listed_modes_server)
    page.click("button[data-view='scenario']")
    page.wait_for_selector("body[data-assess-drawn]")
    assert page.input_value("#mode_hz_1") == "6.9" and page.input_value("#mode_damping_2") == "0.03"
    # Mode 1's slider: its latency (slider to figure, the crowd engine's assessment of 60 s at
    # 1 kHz and the run of the forces), then the page's scenario file, assessed by the CLI, gives
    # the page's numbers.
    times = assessment_latency(page, "mode_hz_1", ["6.7", "7.1", "6.6", "7.3", "6.8", "6.5"], "modes_slider_ms")
    assert not RELEASE or statistics.median(times) < 300, times
    with page.expect_download() as d:
        page.click("button[data-download='scenario.toml']")
    sc = tmp_path / "listed-6.5.toml"
    d.value.save_as(sc)
    ref = json.loads(cli("assess", str(sc), "--json"))
    assert ref["modes"]["empty"][0]["natural_hz"] == 6.5
    summary = dict(page.eval_on_selector_all("#sc-summary tbody tr", "rows => rows.map(r => [r.dataset.key, r.children[1].textContent])"))
    assert float(summary["max 1-s RMS (Wb), m/s^2"]) == max(p["vibration"]["wddot_wb_rms1s_max_m_s2"] for p in ref["points"])
    assert summary["regime"] == ref["regime"]
    # A bad value: the library's message beside its field.
    page.fill("#mode_damping_2", "-0.1")
    page.dispatch_event("#mode_damping_2", "change")
    page.wait_for_function("() => document.getElementById('err-mode_damping_2').textContent !== ''")
    assert "structure.modes[2].damping_ratio = -0.1" in page.text_content("#err-mode_damping_2")
    screenshot(page, "scenario-listed-modes")
    assert page.errors == []
    page.close()


def test_zz_write_latency():
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    LATENCY["load"] = open("/proc/loadavg").read().split()[:3]
    LATENCY["profile"] = os.environ.get("PROFILE", "release")
    LATENCY["cores"] = os.cpu_count()
    (ARTEFACTS / "latency.json").write_text(json.dumps(LATENCY, indent=2) + "\n")
