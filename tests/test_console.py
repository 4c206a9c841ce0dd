"""The web console over real HTTP on loopback: API rules, durability across a crash, the robot side."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

pytest.importorskip("fastapi")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(
        self,
        db: Path,
        speed: float = 50.0,
        token: str | None = None,
        extra: tuple[str, ...] = (),
        env: dict[str, str] | None = None,
    ) -> None:
        self.db, self.speed, self.token, self.extra, self.env = db, speed, token, extra, env or {}
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None

    def start(self) -> "Server":
        env = {**os.environ, **({"HERON_TOKEN": self.token} if self.token else {}), **self.env}
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "heron.cli",
                "serve",
                "--port",
                str(self.port),
                "--db",
                str(self.db),
                "--speed",
                str(self.speed),
                *self.extra,
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.time() + 180  # the import alone can take 10 s on a loaded machine
        while time.time() < deadline:
            try:
                httpx.get(
                    self.url + "/openapi.json",
                    timeout=1,
                    headers={"Authorization": f"Bearer {self.token}"} if self.token else {},
                )
                return self
            except httpx.HTTPError:
                time.sleep(0.2)
        raise RuntimeError("server did not start")

    def kill(self) -> None:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=30)

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=30)


@pytest.fixture
def server(tmp_path):
    s = Server(tmp_path / "console.db").start()
    yield s
    s.stop()


def wait_for_replan(client: httpx.Client, sid: str, trigger: str, seconds: float = 60.0) -> None:
    """Re-plans are solved in worker processes: a person acting at once (this driver) can
    finish the session before one is installed, so wait as a person would."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        st = client.get(f"/api/sessions/{sid}").json()
        if st["finished"] or any(trigger in r["trigger"].split("+") for r in st["replans"]):
            return
        time.sleep(0.05)
    raise AssertionError(f"no {trigger!r} re-plan installed within {seconds:.0f} s")


def drive(
    client: httpx.Client,
    sid: str,
    pause: bool = True,
    utterance: str | None = None,
    until_done: int | None = None,
) -> dict:
    """Act as the person: start and finish the next task, pause once, change the goal once."""
    paused = said = False
    finished_tasks = 0
    for _ in range(600):
        st = client.get(f"/api/sessions/{sid}").json()
        if st["finished"] or (until_done is not None and finished_tasks >= until_done):
            return st
        h = st["human"]
        if h["current"]:
            if pause and not paused:
                assert (
                    client.post(
                        f"/api/sessions/{sid}/events", json={"type": "pause", "minutes": 0.1}
                    ).status_code
                    == 200
                )
                assert client.post(f"/api/sessions/{sid}/events", json={"type": "resume"}).status_code == 200
                wait_for_replan(client, sid, "pause")
                paused = True
            r = client.post(f"/api/sessions/{sid}/events", json={"type": "done"})
            assert r.status_code == 200, r.text
            finished_tasks += 1
            if utterance and not said:
                assert (
                    client.post(
                        f"/api/sessions/{sid}/events", json={"type": "utterance", "text": utterance}
                    ).status_code
                    == 200
                )
                wait_for_replan(client, sid, "goal_change")
                said = True
        elif (
            h["next"]
            and client.post(
                f"/api/sessions/{sid}/events", json={"type": "started", "task": h["next"]}
            ).status_code
            == 200
        ):
            continue
        else:
            time.sleep(0.1)
    raise AssertionError("the session did not finish")


def test_full_session_with_pause_and_goal_change(server):
    with httpx.Client(base_url=server.url, timeout=30) as c:
        sid = c.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
        st = drive(c, sid, utterance="make salad with tomato not apple")
    assert st["finished"] and st["results"]["success"] and st["results"]["goal_met"]
    triggers = {t for r in st["replans"] for t in r["trigger"].split("+")}
    assert {"pause", "goal_change"} <= triggers, st["replans"]
    assert not any(t.startswith("put_Apple") for t in st["tasks"])


def test_bad_requests_are_4xx_with_a_reason_and_change_nothing(server):
    with httpx.Client(base_url=server.url, timeout=30) as c:
        assert c.get("/api/sessions/nope").status_code == 404
        assert "unknown session" in c.get("/api/sessions/nope").json()["detail"]
        r = c.post("/api/sessions", json={"goal": "make sushi"})
        assert r.status_code == 422 and "did not understand" in r.json()["detail"]
        sid = c.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
        before = c.get(f"/api/sessions/{sid}").json()
        bad = [
            (
                c.post(
                    f"/api/sessions/{sid}/events",
                    content=b"{not json",
                    headers={"content-type": "application/json"},
                ),
                422,
            ),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "dance"}), 422),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "done", "colour": 1}), 422),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "utterance", "text": "x" * 5000}), 413),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "done"}), 409),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "started", "task": "slice_Tomato"}), 409),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "started", "task": "crack_Egg"}), 409),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "resume"}), 409),
            (c.post(f"/api/sessions/{sid}/events", json={"type": "utterance", "text": "make sushi"}), 422),
        ]
        for response, status in bad:
            assert response.status_code == status, response.text
            assert response.json()["detail"]
        after = c.get(f"/api/sessions/{sid}").json()
        assert after["version"] == before["version"] or all(e["agent"] != "human" for e in after["done"])
        assert after["human"]["current"] is None and after["replans"] == before["replans"]


def test_token_is_checked_on_every_request(tmp_path):
    s = Server(tmp_path / "t.db", token="s3cret").start()
    try:
        assert httpx.get(s.url + "/api/sessions").status_code == 401
        assert (
            httpx.get(s.url + "/api/sessions", headers={"Authorization": "Bearer wrong"}).status_code == 401
        )
        assert (
            httpx.get(s.url + "/api/sessions", headers={"Authorization": "Bearer s3cret"}).status_code == 200
        )
    finally:
        s.stop()
    env = {**os.environ}
    env.pop("HERON_TOKEN", None)
    r = subprocess.run(
        [sys.executable, "-m", "heron.cli", "serve", "--host", "0.0.0.0"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "HERON_TOKEN" in r.stderr


def test_killed_server_resumes_every_acknowledged_event(tmp_path):
    s = Server(tmp_path / "crash.db", speed=20).start()
    with httpx.Client(base_url=s.url, timeout=30) as c:
        sid = c.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
        st = drive(c, sid, pause=False, until_done=2)
        done_before = {(e["task"], e["agent"], e["start"], e["end"]) for e in st["done"]}
        human_done = {e["task"] for e in st["done"] if e["agent"] == "human"}
    s.kill()
    s2 = Server(tmp_path / "crash.db", speed=20)
    s2.port, s2.url = s.port, s.url
    s2.start()
    try:
        with httpx.Client(base_url=s2.url, timeout=30) as c:
            st = c.get(f"/api/sessions/{sid}").json()
            done_after = {(e["task"], e["agent"], e["start"], e["end"]) for e in st["done"]}
            assert done_before <= done_after
            assert human_done <= {e["task"] for e in st["done"] if e["agent"] == "human"}
            final = drive(c, sid, pause=False)
        assert final["finished"] and final["results"]["success"]
    finally:
        s2.stop()


def test_serve_robot_runs_a_custom_executor_class_with_a_custom_team(tmp_path):
    """`--robot module:Class` builds the robot side; it is told agent, task, locations, seconds."""
    from heron.agents import default_team
    from heron.api import decompose, resolve_scene
    from heron.grounding import ground_graph

    team = default_team().model_dump(mode="json")
    team["agents"][0]["id"], team["agents"][1]["id"] = "cook", "arm1"
    (tmp_path / "team.json").write_text(json.dumps(team))
    log = tmp_path / "robot.jsonl"
    env = {
        "RECORDING_ROBOT_LOG": str(log),
        "PYTHONPATH": os.pathsep.join(
            [str(Path(__file__).parent / "data"), os.environ.get("PYTHONPATH", "")]
        ),
    }
    extra = ("--robot", "recording_robot:RecordingRobot", "--agents", str(tmp_path / "team.json"))
    s = Server(tmp_path / "robot.db", speed=50, extra=extra, env=env).start()
    try:
        with httpx.Client(base_url=s.url, timeout=30) as c:
            st = c.post("/api/sessions", json={"goal": "make a salad"}).json()
            assert st["human"]["id"] == "cook"
            final = drive(c, st["id"], pause=False)
    finally:
        s.stop()
    assert final["finished"] and final["results"]["success"]
    calls = [json.loads(line) for line in log.read_text().splitlines()]
    robot_done = {e["task"] for e in final["done"] if e["agent"] == "arm1"}
    assert robot_done and {c["task"] for c in calls} == robot_done  # asked exactly what it did
    assert {c["agent"] for c in calls} == {"arm1"}
    scene = resolve_scene("FloorPlan1")
    grounded = ground_graph(decompose("make a salad", scene), scene)
    for call in calls:
        assert call["locations"] == grounded[call["task"]].model_dump(), call
        assert call["seconds"] > 0


def test_serve_robot_errors_are_one_line(tmp_path):
    for extra, words in (
        (("--robot", "no_such_module:Robot"), "no_such_module"),
        (("--agents", str(tmp_path / "missing.json")), "missing.json"),
    ):
        r = subprocess.run(
            [sys.executable, "-m", "heron.cli", "serve", "--db", str(tmp_path / "x.db"), *extra],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_serve_on_a_port_in_use_is_one_line_and_creates_nothing(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where the default heron.db (and its -wal, .key) would go
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code, out, err = run_cli("serve", "--port", port)
    assert code == 2 and out == ""
    assert err == (
        f"error: port {port} on 127.0.0.1 is already in use (another console or server?); "
        f"choose a free one with --port, e.g. --port {port + 1}\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_serve_with_a_bridge_lacking_rclpy_says_where_rclpy_comes_from(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "rclpy", None)  # absent, whether or not ROS 2 is installed here
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parent.parent / "examples" / "ros2_bridge"))
    code, _, err = run_cli("serve", "--port", _free_port(), "--robot", "heron_ros2_bridge:Ros2ActionExecutor")
    sys.modules.pop("heron_ros2_bridge", None)
    assert code == 2 and len(err.splitlines()) == 1 and "HERON console on" not in err
    assert "needs 'rclpy', which is not installed; it comes with ROS 2, not from pip" in err
    assert list(tmp_path.iterdir()) == []


def test_an_event_is_answered_at_once_and_its_re_plan_follows(server):
    """The answer to a pause is the plan re-timed to it (its re-plan is still being solved);
    long polling with newer_than sees the re-plan installed; wait=true answers after it."""
    with httpx.Client(base_url=server.url, timeout=30) as c:
        sid = c.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
        st = c.get(f"/api/sessions/{sid}").json()
        events = f"/api/sessions/{sid}/events"
        r = c.post(events, json={"type": "started", "task": st["human"]["next"]})
        assert r.status_code == 200, r.text
        answer = c.post(events, json={"type": "pause", "minutes": 1}).json()
        assert answer["replanning"] and answer["human"]["paused_until"] is not None
        started = {d["task"] for d in answer["done"]} | {r["task"] for r in answer["running"].values()}
        entries = answer["schedule"]["entries"]
        early = [e for e in entries if e["task"] not in started and e["start"] < answer["now"]]
        assert early == [], f"the answer's plan starts tasks before its now {answer['now']}: {early}"
        later = answer
        for _ in range(6):  # each long poll ends after at most 10 s
            later = c.get(f"/api/sessions/{sid}", params={"newer_than": answer["version"]}).json()
            if later["version"] > answer["version"]:
                break
        assert later["version"] > answer["version"], "no newer state in 60 s (the pause's re-plan)"
        waited = c.post(events, params={"wait": "true"}, json={"type": "resume"}).json()
        triggers = [t for r in waited["replans"] for t in r["trigger"].split("+")]
        assert "pause" in triggers and "resume" in triggers, waited["replans"]
