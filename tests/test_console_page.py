"""The console page in Chromium, as a person uses it: at desktop width and on a 390 x 844 phone.

One whole session per width: start from the scene and dish lists, start and finish tasks
with the task-specific buttons, run late (the plan must never be before now), pause and
resume, change the goal twice (the page must say what changed; coffee's brewing must not
hide the person's work in the chart), finish and start anew. The
network to anything but the server is blocked. Screenshots go to out/.
"""

import itertools
import re
import time
from pathlib import Path

import httpx
import pytest

from tests.test_console import Server

pytest.importorskip("playwright")
CHROMIUM = "/usr/bin/chromium"
OUT = Path(__file__).resolve().parents[1] / "out"
pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).exists(), reason="needs Debian's chromium (.ci/run installs it)"
)

SPEED = 20.0  # session seconds per real second: a salad takes a few real seconds
#: The next task's planned start and the now of the state the page drew them from, read at once.
NEXT_START_AND_NOW = "(e => [e.dataset.start, e.dataset.now])(document.getElementById('human-next'))"
VIEWPORTS = {"desktop": {"width": 1280, "height": 860}, "phone": {"width": 390, "height": 844}}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("page") / "console.db", speed=SPEED).start()
    yield s
    s.stop()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=CHROMIUM,
            headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run"],
        )
        yield b
        b.close()


def open_page(browser, server, viewport: str):
    """A page whose every request outside the server is refused (and recorded)."""
    phone = viewport == "phone"
    context = browser.new_context(
        viewport=VIEWPORTS[viewport], is_mobile=phone, has_touch=phone, device_scale_factor=2 if phone else 1
    )
    blocked: list[str] = []

    def route(r):
        if r.request.url.startswith(server.url):
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    context.route("**/*", route)
    return context, context.new_page(), blocked


def no_horizontal_scroll(page) -> None:
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= page.viewport_size["width"], f"page is {width}px wide at {page.viewport_size['width']}px"


def touch_targets_ok(page) -> None:
    small = page.evaluate(
        """[...document.querySelectorAll('button, select, input')]
             .filter(e => e.offsetParent !== null)
             .map(e => [e.id || e.textContent, e.getBoundingClientRect()])
             .filter(([, r]) => r.height < 44 || r.width < 44).map(([n]) => n)"""
    )
    assert small == [], f"touch targets under 44 px: {small}"


def api_state(server, sid: str) -> dict:
    return httpx.get(f"{server.url}/api/sessions/{sid}", timeout=10).json()


def session_id(page) -> str:
    return re.search(r"session=([0-9a-f]+)", page.url).group(1)


def start_session(page, server) -> str:
    from playwright.sync_api import expect

    page.goto(server.url + "/")
    expect(page.locator("#scene option[value=FloorPlan1]")).to_have_count(1, timeout=20000)
    expect(page.locator("#dish option[value=salad]")).to_be_enabled(timeout=20000)
    # A dish whose ingredients the kitchen lacks is offered with stand-ins, and says which.
    pasta = page.locator("#dish option[value='tomato pasta']")
    assert pasta.is_enabled() and pasta.inner_text() == "tomato pasta (with stand-ins)"
    page.select_option("#dish", "tomato pasta")
    assert page.input_value("#goal") == "make pasta"
    assert "has no Pasta; stand-ins can supply it (Bread as Pasta)" in page.locator("#dish-note").inner_text()
    page.select_option("#dish", "salad")
    assert "stand-ins" not in page.locator("#dish-note").inner_text()
    assert page.input_value("#goal") == "make salad"
    # Typed in the kitchen that lacks its pasta: the page says which kitchen to choose.
    page.fill("#goal", "make tomato pasta")
    page.click("#create")
    refused = page.locator("#start-error")
    expect(refused).to_contain_text('choose the kitchen "FloorPlan1+standins"', timeout=20000)
    assert "heron plan" not in refused.inner_text()
    page.fill("#goal", "make salad")
    touch_targets_ok(page)
    no_horizontal_scroll(page)
    page.focus("#goal")
    page.keyboard.press("Enter")  # keyboard alone starts it
    expect(page.locator("#live")).to_be_visible(timeout=30000)
    expect(page.locator("#gantt rect.planned").first).to_be_attached(timeout=30000)
    return session_id(page)


def check_late(page, server, sid: str) -> None:
    """Start the next task and do not finish it: the plan must move with the clock."""
    from playwright.sync_api import expect

    expect(page.locator("#btn-started")).to_be_enabled(timeout=20000)
    expect(page.locator("#btn-done")).to_be_disabled()
    task = page.locator("#human-next").inner_text()
    assert page.locator("#btn-started").inner_text() == f"I started {task}"
    page.click("#btn-started")
    expect(page.locator("#btn-done")).to_have_text(f"Done with {task}", timeout=10000)
    expect(page.locator("#btn-done")).to_be_enabled()
    expect(page.locator("#btn-started")).to_be_disabled()
    st = api_state(server, sid)
    planned_end = st["running"][st["human"]["id"]]["start"] + st["running"][st["human"]["id"]]["planned"]
    while api_state(server, sid)["now"] < planned_end + 30:  # 30 session-seconds late
        time.sleep(0.2)
    for _ in range(3):  # each read is consistent with its own now
        st = api_state(server, sid)
        started = {d["task"] for d in st["done"]} | {r["task"] for r in st["running"].values()}
        late = [e for e in st["schedule"]["entries"] if e["task"] not in started and e["start"] < st["now"]]
        assert late == [], f"planned before now={st['now']}: {late}"
        if st["human"]["next_start"] is not None:
            assert st["human"]["next_start"] >= st["now"] - 1e-6
        time.sleep(0.3)
    # The page shows the same: each state it draws has the next task at or after its now.
    for _ in range(3):
        page.wait_for_timeout(300)
        start, at = page.evaluate(NEXT_START_AND_NOW)
        if start:
            assert float(start) >= float(at) - 1e-6
    page.click("#btn-done")
    expect(page.locator("#btn-done")).to_be_disabled(timeout=10000)


def check_pause(page) -> None:
    from playwright.sync_api import expect

    page.fill("#pause-minutes", "0.5")
    page.click("#btn-pause")
    expect(page.locator("#paused-badge")).to_be_visible(timeout=10000)
    expect(page.locator("#countdown")).to_have_text(re.compile(r"\d+:\d\d left"), timeout=5000)
    expect(page.locator("#btn-resume")).to_be_visible()
    page.wait_for_function(
        "document.activeElement && document.activeElement.id === 'btn-resume'"
    )  # lands on resume
    expect(page.locator("#btn-started")).to_be_disabled()
    expect(page.locator("#btn-pause")).to_be_disabled()
    page.keyboard.press("Shift+Tab")
    page.keyboard.press("Tab")  # moved by the keyboard: the focus ring must show
    assert page.evaluate("document.activeElement.id") == "btn-resume"
    outline = page.evaluate("getComputedStyle(document.activeElement).outlineStyle")
    assert outline != "none"
    page.keyboard.press("Enter")  # resume with the keyboard
    expect(page.locator("#paused-badge")).to_be_hidden(timeout=10000)


def check_goal_change(page) -> None:
    from playwright.sync_api import expect

    page.fill("#utterance", "make salad with tomato not apple")
    page.click("#btn-say")
    expect(page.locator("#said")).to_contain_text("make salad with tomato not apple", timeout=20000)
    expect(page.locator("#changes")).to_contain_text(
        re.compile(r"(slice|put|pickup)_Apple\w* removed"), timeout=20000
    )
    assert page.locator("#changes").get_attribute("aria-live") == "polite"


def check_second_goal_change(page) -> None:
    """Coffee too: the page says the goal is now salad and coffee (the results will too)."""
    from playwright.sync_api import expect

    page.fill("#utterance", "also make coffee")
    page.click("#btn-say")
    expect(page.locator("#status")).to_contain_text("make salad and coffee", timeout=20000)


#: Every bar of the chart: its row, task, times, and whether it is a process left running.
BARS = """() => [...document.querySelectorAll('#gantt rect[data-task]')].map(r =>
  [r.dataset.row, r.dataset.task, Number(r.dataset.start), Number(r.dataset.stop),
   r.classList.contains('process')])"""


def check_processes_apart(page) -> None:
    """The coffee machine brewing on its own is on a row of its own, and no bar covers
    another in any row (it once hid the person's slicing under it)."""
    bars = page.evaluate(BARS)
    brewing = [b for b in bars if b[4]]
    assert [(b[0], b[1]) for b in brewing] == [("appliance:CoffeeMachine", "toggle_on_CoffeeMachine")], [
        b for b in bars if "Coffee" in b[1]
    ]
    on = [b[0] for b in bars if b[1] == "toggle_on_CoffeeMachine" and not b[4]]  # the switching on
    assert len(on) == 1 and on[0] in {"human", "robot"}, bars
    for row in {b[0] for b in bars}:
        spans = sorted((b[2], b[3], b[1]) for b in bars if b[0] == row)
        for (_, end, task), (start, _, after) in itertools.pairwise(spans):
            assert start >= end - 1e-3, f"{task} and {after} overlap in the {row} row: {spans}"
    assert "on its own" in page.locator("#legend").inner_text()


def click_if_still_enabled(page, selector: str) -> None:
    """Click a button seen enabled; a re-plan may disable it a moment later (the task moved
    on), and then the caller looks again instead of waiting for it."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        page.click(selector, timeout=2000)
    except PlaywrightTimeout:
        assert page.locator(selector).is_disabled(), f"{selector} is enabled but could not be clicked"


def finish(page, server, sid: str) -> None:
    from playwright.sync_api import expect

    for _ in range(600):
        if page.locator("#results").is_visible():
            break
        if page.locator("#btn-done").is_enabled():
            click_if_still_enabled(page, "#btn-done")
        elif page.locator("#btn-started").is_enabled():
            click_if_still_enabled(page, "#btn-started")
        page.wait_for_timeout(100)
    if not page.locator("#results").is_visible():  # say what the session waits for
        st = api_state(server, sid)
        pytest.fail(
            f"the session did not finish: human {st['human']}, running {st['running']}, "
            f"done {[d['task'] for d in st['done']]}, stopped {st['stopped']}"
        )
    expect(page.locator("#results")).to_be_visible(timeout=60000)
    assert page.locator("#results").get_attribute("data-success") == "true"
    expect(page.locator("#btn-started")).to_be_disabled()
    expect(page.locator("#btn-done")).to_be_disabled()


#: The chart's re-plan labels (left, right, text), the re-plans its markers stand for, and
#: the re-plans the page lists, read from one rendering.
REPLAN_MARKERS = """() => [
  [...document.querySelectorAll('#gantt text.replan-label')]
    .map(t => { const b = t.getBBox(); return [b.x, b.x + b.width, t.textContent]; }),
  [...document.querySelectorAll('#gantt g.replan-group')].reduce((n, g) => n + Number(g.dataset.count), 0),
  document.querySelectorAll('#replans li').length]"""


def check_replan_markers(page) -> None:
    """Every re-plan has a marker on the chart, and no two markers' labels overlap (re-plans
    too close for their own label share one, "↻3–7")."""
    labels, marked, listed = page.evaluate(REPLAN_MARKERS)
    assert listed >= 2 and marked == listed, f"{marked} re-plans on the chart, {listed} listed"
    labels.sort()
    for (_, right, text), (left, _, after) in itertools.pairwise(labels):
        assert left >= right - 0.5, f"re-plan labels {text} and {after} overlap: {labels}"


#: The person's next task as the page names it, and the chart's outlined bar for it: its
#: task, width in px, and whether it is drawn after (so above) the now line.
NEXT_BAR = """() => { const next = document.getElementById('human-next').textContent;
  const bars = [...document.querySelectorAll('#gantt rect.next')], line = document.getElementById('now-line');
  return [next, bars.map(b => [b.dataset.task, b.getBoundingClientRect().width,
    Boolean(line.compareDocumentPosition(b) & Node.DOCUMENT_POSITION_FOLLOWING)])]; }"""


def check_next_bar(page) -> None:
    """The task the page says is next is outlined on the chart, wide enough to see and above
    the now line (a two-second pickup starting now once hid beneath it on a phone)."""
    next_task, bars = page.evaluate(NEXT_BAR)
    if next_task in ("", "–"):
        assert bars == []
        return
    assert [b[0] for b in bars] == [next_task], bars
    assert bars[0][1] >= 5.5 and bars[0][2], bars  # 6 px, rounded by the scaled SVG
    assert "your next task" in page.locator("#legend").inner_text()


@pytest.mark.parametrize("viewport", ["desktop", "phone"])
def test_a_whole_session_in_the_browser(browser, server, viewport):
    from playwright.sync_api import expect

    context, page, blocked = open_page(browser, server, viewport)
    try:
        sid = start_session(page, server)
        r = httpx.post(f"{server.url}/api/sessions/{sid}/events", json={"type": "done"}, timeout=10)
        assert r.status_code == 409 and "None" not in r.json()["detail"], r.text
        check_late(page, server, sid)
        no_horizontal_scroll(page)
        check_pause(page)
        check_goal_change(page)
        check_second_goal_change(page)
        check_replan_markers(page)
        check_next_bar(page)
        no_horizontal_scroll(page)
        touch_targets_ok(page)
        # Every bar is labelled (a truncated label or, when too narrow, its tooltip).
        bars = page.locator("#gantt rect[data-task]")
        assert bars.count() > 0 and all(
            bars.nth(i).locator("title").count() == 1 for i in range(bars.count())
        )
        OUT.mkdir(exist_ok=True)
        page.screenshot(path=str(OUT / f"console-{viewport}.png"), full_page=True)
        finish(page, server, sid)
        no_horizontal_scroll(page)
        check_processes_apart(page)
        results = api_state(server, sid)["results"]
        assert results["goal_changed"] and results["goal"].startswith("make salad and coffee")
        page.screenshot(path=str(OUT / f"console-{viewport}-finished.png"), full_page=True)
        page.click("#btn-new")
        expect(page.locator("#start")).to_be_visible()
        assert "session=" not in page.url
        assert blocked == [], f"the page asked for something outside the server: {blocked}"
    finally:
        context.close()


def test_the_dishes_list_says_how_a_dish_the_kitchen_lacks_can_be_made():
    """What GET /api/scenes/{name}/dishes serves: a goal phrase that reads as a dish, and for a
    dish that needs stand-ins the kitchen variant to start it in (checked by planning it)."""
    from heron.api import plan
    from heron.server.live import scene_dishes

    entries = {e["dish"]: e for e in scene_dishes("FloorPlan1")}
    baking = entries["baking"]
    assert baking["supported"] and baking["goal"] == "make cake"
    assert baking["scene"] == "FloorPlan1+standins"
    assert baking["standins"].startswith("scene FloorPlan1 has no Flour, Sugar; stand-ins can supply them (")
    assert "heron plan" not in baking["standins"] and "reason" not in baking
    assert entries["salad"] == {
        "dish": "salad",
        "supported": True,
        "goal": "make salad",
        "scene": "FloorPlan1",
    }
    assert plan(baking["goal"], baking["scene"], time_limit=2.0).schedule.has_solution


def test_a_goal_the_person_typed_survives_choosing_another_kitchen(browser, server):
    """The dishes of a newly chosen kitchen load after a moment; a goal typed meanwhile is the
    person's own and stays (it used to become that kitchen's salad). Only choosing a dish
    puts the dish's goal in the box, and the person's own goal starts in the chosen kitchen."""
    from playwright.sync_api import expect

    context, page, blocked = open_page(browser, server, "desktop")
    failed: list[str] = []
    page.on("response", lambda r: failed.append(f"{r.status} {r.url}") if r.status >= 400 else None)
    try:
        page.goto(server.url + "/")
        expect(page.locator("#dish option[value=salad]")).to_be_enabled(timeout=20000)
        page.wait_for_load_state("networkidle")
        assert failed == [], f"the page asked for what the server does not have: {failed}"
        page.select_option("#scene", "FloorPlan9")
        page.fill("#goal", "make coffee and toast")
        expect(page.locator("#dish option[value=salad]")).to_be_enabled(timeout=20000)
        expect(page.locator("#dish option", has_text="loading")).to_have_count(0, timeout=20000)
        assert page.input_value("#goal") == "make coffee and toast"
        page.select_option("#dish", "salad")
        assert page.input_value("#goal") == "make salad"
        page.fill("#goal", "")  # an empty box takes the next kitchen's dish
        page.select_option("#scene", "FloorPlan1")
        expect(page.locator("#goal")).to_have_value("make salad", timeout=20000)
        assert blocked == []
    finally:
        context.close()
