"""End to end: the review page in real headless Chromium against a live ``pickseg serve`` app.

Open a recording, see the plot and segments, drag a boundary, relabel, undo/redo, save (sidecar
and feedback record change on disk), re-run a method and see its segments, see an error shown
in the page, run the evaluation. Skipped only where Debian's /usr/bin/chromium is absent.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import threading
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium not installed at /usr/bin/chromium"),
]
playwright_api = pytest.importorskip("playwright.sync_api")
uvicorn = pytest.importorskip("uvicorn")

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
REC = "test/seq_01.mat"


class LiveServer:
    """uvicorn on 127.0.0.1 with a free port, in a thread, for the browser to talk to."""

    def __init__(self, app) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.bind(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self.sock.getsockname()[1]}/"
        self.server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True)

    def __enter__(self) -> "LiveServer":
        self.thread.start()
        for _ in range(200):
            if self.server.started:
                return self
            self.thread.join(0.05)
        raise RuntimeError("server did not start")

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(10)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    from pickseg.synth import make_dataset

    root = tmp_path_factory.mktemp("web") / "data"
    make_dataset(root, seed=0)
    return root


@pytest.fixture(scope="module")
def page(dataset):
    from pickseg.web.app import create_app

    with LiveServer(create_app(dataset)) as live, playwright_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        pg = browser.new_page(viewport={"width": 1400, "height": 1000})
        errors: list[str] = []
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto(live.url)
        pg.wait_for_selector("body[data-ready='1']")
        pg.js_errors = errors
        yield pg
        browser.close()


def table_segments(pg) -> list[tuple[str, int, int]]:
    """The segments table as the user sees it, read in one go (one JS task, no torn reads)."""
    rows = pg.evaluate("""() => [...document.querySelectorAll('#segments tbody tr')].map(tr => [
        tr.querySelector('select.seg-label').value,
        parseInt(tr.querySelector('input.seg-start').value, 10),
        parseInt(tr.querySelector('td.seg-end').textContent, 10)])""")
    return [tuple(r) for r in rows]


def boundary_xy(pg, i: int) -> tuple[float, float]:
    """Screen position of boundary i (start of segment i+1) in the middle of the top panel."""
    return pg.evaluate("""(i) => {
        const gd = document.getElementById('plot'), fl = gd._fullLayout, box = gd.getBoundingClientRect();
        const s = S.edit.segments[i + 1], x = (s.start - 0.5) / S.rec.rate_hz;
        const ya = fl.yaxis;
        return [box.left + fl.xaxis._offset + fl.xaxis.l2p(x), box.top + ya._offset + ya._length / 2];
    }""", i)


def shot(pg, name: str, tmp: Path) -> Path:
    path = tmp / name
    pg.screenshot(path=str(path), full_page=True)
    assert path.stat().st_size > 20_000  # a rendered page, not a blank one
    target = os.environ.get("PICKSEG_SCREENSHOTS")
    if target:
        Path(target).mkdir(parents=True, exist_ok=True)
        shutil.copy(path, Path(target) / name)
    return path


def test_review_correct_save_and_rerun(page, dataset, tmp_path):
    from pickseg.feedback.store import FeedbackStore

    pg = page
    sidecar = dataset / "test" / "seq_01.labels.json"
    before = json.loads(sidecar.read_text())
    store = dataset / ".pickseg" / "feedback.sqlite3"
    assert not store.exists()

    # the list shows status; open one recording and see six channels and its ground truth
    item = pg.locator(f"#recordings li[data-path='{REC}']")
    assert "ground truth" in item.inner_text() and "corrected" not in item.inner_text()
    item.click()
    pg.wait_for_function("() => document.querySelectorAll('#plot .scatterlayer .trace').length === 6")
    truth = [s["label"] for s in before["segments"]]
    assert [s[0] for s in table_segments(pg)] == truth  # the editable copy starts from truth

    # run a method into the editor: its segments, with confidence, replace the table
    pg.select_option("#method", "rules")
    pg.click("#run-edit")
    pg.wait_for_selector("#runs tbody tr[data-key='rules']")
    segs = table_segments(pg)
    assert len(segs) >= 2 and segs[0][1] == 0
    assert all(c != "—" for c in pg.locator("td.seg-conf").all_inner_texts())
    bands = pg.evaluate("document.getElementById('plot')._fullLayout.shapes.filter(s => s.type === 'rect').length")
    assert bands >= len(segs) + len(truth)  # editable bands plus the truth strip

    # drag the first boundary to the right with the mouse
    x, y = boundary_xy(pg, 0)
    old = segs[1][1]
    pg.mouse.move(x, y)
    pg.mouse.down()
    pg.mouse.move(x + 30, y, steps=6)
    pg.mouse.move(x + 60, y, steps=6)
    pg.mouse.up()
    moved = table_segments(pg)
    assert moved[1][1] > old + 3, (old, moved)
    assert moved[0][2] == moved[1][1] - 1  # still contiguous

    # relabel the first segment, undo and redo it
    new_label = "twist" if moved[0][0] != "twist" else "pull"
    pg.locator("#segments tbody tr").first.locator("select.seg-label").select_option(new_label)
    assert table_segments(pg)[0][0] == new_label
    pg.click("#undo")
    assert table_segments(pg)[0][0] == moved[0][0]
    pg.click("#redo")
    assert table_segments(pg)[0][0] == new_label
    assert pg.inner_text("#dirty") == "unsaved changes"

    # save: the sidecar and the feedback store change on disk
    expected = table_segments(pg)
    pg.click("#save")
    pg.wait_for_function("() => document.getElementById('notice').textContent.startsWith('saved')")
    after = json.loads(sidecar.read_text())
    assert [s["label"] for s in after["segments"]] == [s[0] for s in expected]
    assert after["segments"][1]["start_s"] == pytest.approx(expected[1][1] / 20.0)
    assert after != before
    (record,) = FeedbackStore(store).list()
    assert record.recording == REC and record.approach == "rules"
    assert record.correct.labels == [s[0] for s in expected]
    assert record.model_answer.startswith(segs[0][0])  # the rules answer it corrects
    assert pg.inner_text("#dirty") == ""
    assert "corrected" in pg.locator(f"#recordings li[data-path='{REC}']").inner_text()

    # re-run another method: the sentence-guided one follows the typed sequence
    assert table_segments(pg) == expected  # the saved state is still the one in the editor
    pg.select_option("#method", "guided")
    pg.fill("#param-instruction", "first tilt the fruit, then slide it sideways")
    pg.click("#run-edit")
    pg.wait_for_selector("#runs tbody tr[data-key^='guided']")
    rerun = table_segments(pg)
    assert [s[0] for s in rerun] == ["tilt", "slide"] and rerun != expected
    assert pg.inner_text("#dirty") == "unsaved changes"

    # compare: rules shown in its own strip beside the edited segmentation
    pg.locator("#runs tbody tr[data-key='rules'] button", has_text="compare").click()
    names = pg.evaluate("document.getElementById('plot')._fullLayout.annotations.map(a => a.text)")
    assert any("compare: rules" in n for n in names)
    shot(pg, "review.png", tmp_path)
    assert not pg.js_errors


def test_text_form_and_errors_in_page(page, dataset):
    pg = page
    if not pg.locator("#view").is_visible():
        pg.locator(f"#recordings li[data-path='{REC}']").click()
    pg.fill("#text", "tilt (Index 0–40), swing (Index 41–80), slide (Index 81–130)")
    pg.click("#apply-text")
    playwright_api.expect(pg.locator("#segments tbody tr")).to_have_count(3)
    assert table_segments(pg) == [("tilt", 0, 40), ("swing", 41, 80), ("slide", 81, 130)]
    # merge the first two, then split again where a click on the plot put the cursor
    pg.locator("#segments tbody tr").first.get_by_role("button", name="merge →").click()
    assert table_segments(pg) == [("tilt", 0, 80), ("slide", 81, 130)]
    box = pg.locator("#plot").bounding_box()
    x = pg.evaluate("""() => { const gd = document.getElementById('plot'), fl = gd._fullLayout;
        return gd.getBoundingClientRect().left + fl.xaxis._offset + fl.xaxis.l2p(30 / 20); }""")
    pg.mouse.click(x, box["y"] + box["height"] * 0.45)
    playwright_api.expect(pg.locator("#cursor-info")).to_contain_text("index")
    cursor = int(pg.inner_text("#cursor-info").split("index ")[1].split()[0])
    assert abs(cursor - 30) <= 1
    pg.click("#split")
    assert table_segments(pg) == [("tilt", 0, cursor - 1), ("tilt", cursor, 80), ("slide", 81, 130)]
    pg.keyboard.press("Control+z")
    assert table_segments(pg) == [("tilt", 0, 80), ("slide", 81, 130)]
    pg.keyboard.press("Control+Shift+z")
    assert len(table_segments(pg)) == 3

    # an unknown label is refused and shown as a message, not a stack trace
    pg.fill("#text", "wiggle (Index 0–130)")
    pg.click("#apply-text")
    pg.wait_for_selector("#error:not([hidden])")
    msg = pg.inner_text("#error-text")
    assert "wiggle" in msg and "Traceback" not in msg
    assert len(table_segments(pg)) == 3  # unchanged


def test_evaluation_view(page, tmp_path):
    pg = page
    pg.click("#tab-eval")
    pg.check("#eval-rules")
    pg.check("#eval-examples")
    pg.click("#run-eval")
    pg.wait_for_selector("#boxplot:not([hidden])", timeout=60_000)
    report = pg.inner_text("#eval-report")
    assert "seq_01" in report and "rules:" in report and "examples:" in report and "/ 56 (" in report
    assert pg.inner_text("#eval-status") == "done: rules, examples"
    assert pg.evaluate("document.getElementById('boxplot').naturalWidth") > 100
    shot(pg, "evaluation.png", tmp_path)
    pg.click("#tab-review")
    assert not pg.js_errors


def test_own_labels_in_the_drop_down_colours_and_hints(page, tmp_path):
    """A folder of real runs labelled with the annotators' own names: the page offers those."""
    from _paths import PNP_MOCAP

    from pickseg.web.app import create_app

    if not (PNP_MOCAP / "subject1_run1.csv").is_file():
        pytest.skip(f"the shared real recordings are not at {PNP_MOCAP}")
    for name in ("subject1_run1", "subject1_run4"):
        for suffix in (".csv", ".labels.json"):
            shutil.copy(PNP_MOCAP / f"{name}{suffix}", tmp_path / f"{name}{suffix}")
    own = sorted({s["label"] for n in ("subject1_run1", "subject1_run4")
                  for s in json.loads((tmp_path / f"{n}.labels.json").read_text())["segments"]})
    with LiveServer(create_app(tmp_path)) as live:  # a second tab of the module's browser
        pg = page.context.browser.new_page(viewport={"width": 1400, "height": 1000})
        errors: list[str] = []
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto(live.url)
        pg.wait_for_selector("body[data-ready='1']")
        pg.locator("#recordings li[data-path='subject1_run1.csv']").click()
        pg.wait_for_function("() => document.querySelectorAll('#segments tbody tr').length > 0")
        options = pg.evaluate("""() => [...document.querySelector('#segments tbody tr select.seg-label').options]
                                 .map(o => o.value)""")
        assert options == own + ["none"]
        labels = [s[0] for s in table_segments(pg)]
        assert labels[:3] == ["approach_forward", "none", "move_obj_table"]  # the gap is a none segment
        colours = pg.evaluate("() => S.colors")
        assert set(labels) <= set(colours) and len({colours[lab] for lab in set(labels)}) == len(set(labels))
        pg.select_option("#method", "guided")
        pg.locator("#recordings li[data-path='subject1_run4.csv']").click()
        pg.wait_for_function("() => S.rec && S.rec.path === 'subject1_run4.csv'")
        hint = pg.get_attribute("#param-instruction", "placeholder")
        assert hint.startswith(f"e.g. {own[0]}, then ")
        assert not errors, errors
        pg.close()
