"""The OpenAI-compatible client and the staged annotator against a local HTTP server (threaded,
in the test) that speaks the chat-completions protocol: answers, refusals (429, 500, 400),
malformed JSON, empty answers, the cache, the rate limit, concurrency, images, and generation
with ``--annotator openai``; grounded generation opens no connection."""

from __future__ import annotations

import base64
import json
import random
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from qa_scenes import SCENES, make_sample, write_dataset

from sng.qa import grounded as G
from sng.qa.facts import FactExtractor
from sng.qa.generate import AnnotatorSpec, generate
from sng.qa.openai_api import ChatClient, ChatError, ChatSettings
from sng.qa.staged import StagedAnnotator


class FakeServer:
    """``reply(body, headers) -> (status, text, extra headers)``; records every request."""

    def __init__(self, reply) -> None:
        self.reply = reply
        self.requests: list[dict] = []
        self.in_flight = self.max_in_flight = 0
        self.lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                n = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(n))
                with server.lock:
                    server.requests.append({"path": self.path, "body": body,
                                            "headers": dict(self.headers)})
                    server.in_flight += 1
                    server.max_in_flight = max(server.max_in_flight, server.in_flight)
                try:
                    status, text, extra = server.reply(body, dict(self.headers))
                finally:
                    with server.lock:
                        server.in_flight -= 1
                data = text.encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                for k, v in extra.items():
                    self.send_header(k, v)
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, *args) -> None:
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


def ok(content: object) -> tuple[int, str, dict]:
    return 200, json.dumps({"choices": [{"message": {"role": "assistant",
                                                     "content": content}}]}), {}


@pytest.fixture
def server_factory():
    made = []

    def make(reply) -> FakeServer:
        s = FakeServer(reply)
        made.append(s)
        return s
    yield make
    for s in made:
        s.close()


def settings(url: str, **kw) -> ChatSettings:
    return ChatSettings(**{"base_url": url, "model": "test-vlm", "backoff_s": 1.0,
                           "max_backoff_s": 30.0, "api_key_env": "SNG_QA_TEST_KEY", **kw})


def user_text(body: dict) -> str:
    content = body["messages"][-1]["content"]
    if isinstance(content, list):
        return "".join(p.get("text", "") for p in content)
    return content


def test_protocol_and_api_key(server_factory, monkeypatch) -> None:
    srv = server_factory(lambda body, h: ok("Keep the lane."))
    monkeypatch.setenv("SNG_QA_TEST_KEY", "secret-1")
    c = ChatClient(settings(srv.url, temperature=0.2, max_tokens=99))
    assert c.chat([{"role": "user", "content": "hi"}]) == "Keep the lane."
    r = srv.requests[0]
    assert r["path"] == "/v1/chat/completions"
    assert r["body"] == {"model": "test-vlm", "messages": [{"role": "user", "content": "hi"}],
                         "temperature": 0.2, "max_tokens": 99}
    assert r["headers"]["Authorization"] == "Bearer secret-1"
    monkeypatch.delenv("SNG_QA_TEST_KEY")
    ChatClient(settings(srv.url)).chat([{"role": "user", "content": "again"}])
    assert "Authorization" not in srv.requests[1]["headers"]


def test_content_as_parts_list(server_factory) -> None:
    srv = server_factory(lambda b, h: ok([{"type": "text", "text": "Slow "},
                                          {"type": "text", "text": "down."}]))
    assert ChatClient(settings(srv.url)).chat([{"role": "user", "content": "x"}]) == "Slow down."


def test_refused_malformed_and_empty_answers_are_retried(server_factory) -> None:
    script = [(429, "busy", {"Retry-After": "0"}), (500, "oops", {}), (200, "{not json", {}),
              (200, json.dumps({"choices": []}), {}), ok("   "), ok("Stop.")]
    srv = server_factory(lambda b, h: script.pop(0))
    waits: list[float] = []
    c = ChatClient(settings(srv.url, max_retries=5), sleep=waits.append)
    assert c.chat([{"role": "user", "content": "q"}]) == "Stop."
    assert len(srv.requests) == 6 and c.stats.retries == 5
    assert waits == [0.0, 2.0, 4.0, 8.0, 16.0]          # Retry-After, then 1 s * 2^k
    assert c.stats.by_status == {429: 1, 500: 1, 200: 4}


def test_retries_run_out(server_factory) -> None:
    srv = server_factory(lambda b, h: (503, "down", {}))
    c = ChatClient(settings(srv.url, max_retries=2), sleep=lambda s: None)
    with pytest.raises(ChatError, match="HTTP 503"):
        c.chat([{"role": "user", "content": "q"}])
    assert len(srv.requests) == 3 and c.stats.failures == 1


def test_malformed_for_good(server_factory) -> None:
    srv = server_factory(lambda b, h: (200, "<html>", {}))
    c = ChatClient(settings(srv.url, max_retries=1), sleep=lambda s: None)
    with pytest.raises(ChatError, match="malformed response"):
        c.chat([{"role": "user", "content": "q"}])


def test_client_error_is_not_retried(server_factory) -> None:
    srv = server_factory(lambda b, h: (400, '{"error": "bad image"}', {}))
    c = ChatClient(settings(srv.url), sleep=lambda s: None)
    with pytest.raises(ChatError, match="HTTP 400.*bad image"):
        c.chat([{"role": "user", "content": "q"}])
    assert len(srv.requests) == 1


def test_unreachable_server_raises_after_retries() -> None:
    c = ChatClient(settings("http://127.0.0.1:9/v1", max_retries=1, timeout_s=2.0),
                   sleep=lambda s: None)
    with pytest.raises(ChatError, match="connection failed"):
        c.chat([{"role": "user", "content": "q"}])


def test_cache(server_factory, tmp_path) -> None:
    srv = server_factory(lambda b, h: ok(f"answer {len(srv.requests)}"))
    s = settings(srv.url, cache_dir=str(tmp_path / "cache"))
    c = ChatClient(s)
    msg = [{"role": "user", "content": "q1"}]
    assert c.chat(msg) == "answer 1" and c.chat(msg) == "answer 1"
    assert len(srv.requests) == 1 and c.stats.cache_hits == 1
    assert ChatClient(s).chat(msg) == "answer 1" and len(srv.requests) == 1   # on disk
    assert c.chat([{"role": "user", "content": "q2"}]) == "answer 2"          # new request
    other_model = ChatClient(settings(srv.url, cache_dir=s.cache_dir, model="other"))
    assert other_model.chat(msg) == "answer 3"                                # key has model
    entry = tmp_path / "cache" / c.request_key(msg)[:2] / f"{c.request_key(msg)}.json"
    entry.write_text("{broken")
    assert ChatClient(s).chat(msg) == "answer 4"                              # damaged: miss


def test_rate_limit() -> None:
    now = [0.0]

    def sleep(s: float) -> None:
        now[0] += s
    c = ChatClient(settings("http://127.0.0.1:9/v1", rate_limit_per_s=10.0), sleep=sleep,
                   clock=lambda: now[0])
    for _ in range(5):
        c._wait_for_rate()
    assert now[0] == pytest.approx(0.4)          # starts at 0, 0.1, ..., 0.4 s


def test_concurrency(server_factory) -> None:
    def slow(b, h):
        time.sleep(0.3)
        return ok("Keep the lane.")
    srv = server_factory(slow)
    c = ChatClient(settings(srv.url, concurrency=4))
    got = c.chat_many([[{"role": "user", "content": f"q{i}"}] for i in range(8)])
    assert got == ["Keep the lane."] * 8
    assert 2 <= srv.max_in_flight <= 4


@pytest.mark.parametrize("kw,field", [({"base_url": "ftp://x"}, "base_url"),
                                      ({"concurrency": 0}, "concurrency"),
                                      ({"max_retries": -1}, "max_retries")])
def test_bad_settings_name_the_field(kw: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"openai.{field}"):
        ChatClient(settings("http://127.0.0.1:9/v1", **{"base_url": "http://127.0.0.1:9/v1",
                                                        **kw}))


# ---------------------------------------------------------------- the staged annotator

def grounded_vlm(scenes: dict[str, object], wrong: set[str] = frozenset()):
    """A 'VLM' that answers each stage as the grounded annotator would for the scene the prompt
    is about (found by the prompt's TBT sentence / object labels / future); for scenes in
    ``wrong`` its decision says the opposite turn."""
    from sng.qa.staged import object_labels

    def reply(body: dict, headers: dict):
        text = user_text(body)
        for name, f in scenes.items():
            rng = random.Random(name)
            if "Summarise the global navigation" in text and f.nav.text in text:
                return ok(G.navigation(f, rng))
            if "Describe the lead vehicle" in text and object_labels(f) in text:
                return ok("Here: " + G.scene(f, rng) if name in wrong else G.scene(f, rng))
            if "State the local planning" in text and object_labels(f) in text:
                return ok("Keep the speed. Turn right now." if name in wrong else
                          G.decision(f, rng))
            fut = ", ".join(f"({x:.2f}, {y:.2f})" for x, y in f.future[:, :2])
            if "Write them as eight" in text and fut in text:
                return ok(G.waypoints(f))
        return 400, '{"error": "unknown prompt"}', {}
    return reply


def test_staged_prompts_images_and_answers(server_factory) -> None:
    names = ["free_road_left_turn_ahead", "red_light_stop", "roundabout_second_exit"]
    samples = {n: make_sample(**SCENES[n], scene_id=n) for n in names}
    fx = FactExtractor()
    facts = {n: fx(s) for n, s in samples.items()}
    srv = server_factory(grounded_vlm(facts, wrong={"red_light_stop"}))
    ann = StagedAnnotator(settings(srv.url, concurrency=3))
    rows = ann.annotate_batch([(n, facts[n], samples[n]) for n in names])
    # 3 scenes x (summary, scene, waypoints, then decision)
    assert len(srv.requests) == 12
    stage2 = [r for r in srv.requests if "Object labels" in user_text(r["body"])]
    assert len(stage2) == 6
    for r in stage2:
        parts = r["body"]["messages"][-1]["content"]
        url = parts[0]["image_url"]["url"]
        assert url.startswith("data:image/jpeg;base64,")
        assert base64.b64decode(url.split(",", 1)[1]) == b"\xff\xd8fake"
    stage1 = [r for r in srv.requests if "Summarise" in user_text(r["body"])]
    assert all(isinstance(r["body"]["messages"][-1]["content"], str) for r in stage1)  # no image
    from sng.qa.validate import validate
    for n, answers in zip(names, rows):
        assert [a[0] for a in answers] == ["plan", "navigation", "scene", "decision",
                                           "trajectory"]
        for qtype, _question, answer, error in answers:
            assert error is None and answer, (n, qtype, error)
            v = validate(answer, qtype, facts[n])
            if n == "red_light_stop" and qtype in ("plan", "decision"):
                assert not v.ok and "consistency" in v.failed, v.reasons
            elif n == "red_light_stop" and qtype == "scene":
                assert not v.ok and v.failed == ["language"]      # "Here" is not a QA word
            else:
                assert v.ok, (n, qtype, answer, v.reasons)
        plan = answers[0][2]
        assert plan.startswith("Global planning: ") and " Local planning: " in plan


def test_failed_stage_leaves_answers_none(server_factory) -> None:
    def reply(body, headers):
        if "Summarise" in user_text(body):
            return 500, "down", {}
        return ok("(1.0, 0.0), (2.0, 0.0).")
    srv = server_factory(reply)
    n = "free_road_left_turn_ahead"
    s = make_sample(**SCENES[n])
    ann = StagedAnnotator(settings(srv.url, max_retries=1), client=ChatClient(
        settings(srv.url, max_retries=1), sleep=lambda x: None))
    rows = ann.annotate_batch([(n, FactExtractor()(s), s)])[0]
    by = {q: (a, e) for q, _, a, e in rows}
    for q in ("plan", "navigation", "decision"):         # need the stage-1 summary
        assert by[q][0] is None and "HTTP 500" in by[q][1]
    assert by["trajectory"][0] == "(1.0, 0.0), (2.0, 0.0)." and by["trajectory"][1] is None


def _dataset(tmp_path: Path, names: list[str]) -> Path:
    shards = {"train/shard-00000.sng": [make_sample(**SCENES[n], scene_id=n) for n in names[:2]],
              "val/shard-00001.sng": [make_sample(**SCENES[n], scene_id=n) for n in names[2:]]}
    return write_dataset(tmp_path / "data", shards)


def test_generate_with_the_openai_annotator(server_factory, tmp_path) -> None:
    names = ["free_road_left_turn_ahead", "red_light_stop", "roundabout_second_exit"]
    data = _dataset(tmp_path, names)
    fx = FactExtractor()
    facts = {n: fx(make_sample(**SCENES[n], scene_id=n)) for n in names}
    srv = server_factory(grounded_vlm(facts, wrong={"red_light_stop"}))
    out = tmp_path / "qa"
    spec = AnnotatorSpec("openai", 0, openai={"base_url": srv.url, "model": "test-vlm",
                                              "api_key_env": "SNG_QA_TEST_KEY",
                                              "cache_dir": str(out / "openai_cache")})
    m = generate(data, out, spec, progress=False)
    t = m["totals"]
    assert (t["samples"], t["pairs"]) == (3, 15)
    assert t["rejected_by_step"]["consistency"] == 2          # red_light_stop: plan, decision
    assert t["rejected_by_step"]["language"] == 1             # its scene
    assert t["kept"] == 12 and t["annotator_errors"] == 0
    assert m["annotator"]["openai"]["model"] == "test-vlm"
    assert "cache_dir" not in m["annotator"]["openai"]
    rejected = [json.loads(x) for x in (out / "train/shard-00000.rejected.jsonl").read_text()
                .splitlines()]
    assert {r["type"] for r in rejected} == {"plan", "decision", "scene"}
    n_requests = len(srv.requests)
    assert n_requests == 12
    generate(data, out, spec, progress=False, force=True)     # again: all from the cache
    assert len(srv.requests) == n_requests


def test_grounded_generation_opens_no_connection(tmp_path, monkeypatch) -> None:
    import socket
    import urllib.request

    def refuse(*a, **k):
        raise AssertionError("the grounded annotator must not use the network")
    monkeypatch.setattr(urllib.request, "urlopen", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse)
    data = _dataset(tmp_path, ["free_road_left_turn_ahead", "slow_for_lead", "straight_on"])
    m = generate(data, tmp_path / "qa", progress=False)
    assert m["totals"]["kept"] == 15
