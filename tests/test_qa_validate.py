"""SNG-QA: facts, the grounded annotator, the parser and the three-step validator, on hand-made
scenes (table-driven) and, CI-sized, the corrupted-set measurement on a small SUMO world."""

from __future__ import annotations

import random

import pytest
from qa_scenes import LEFT, SCENES, make_sample, tiny_world

from sng.models.tokenizer import TableEncoder
from sng.qa import phrases as P
from sng.qa.corrupt import CATEGORIES, corrupt
from sng.qa.facts import FactExtractor
from sng.qa.grounded import GroundedAnnotator, decide
from sng.qa.parse import parse
from sng.qa.validate import normalize, validate


def facts(name: str):
    return FactExtractor()(make_sample(**SCENES[name], scene_id=name))


@pytest.mark.parametrize("name", sorted(SCENES))
def test_grounded_answers_pass_all_three_steps(name: str) -> None:
    f = facts(name)
    table = TableEncoder(P.token_table())
    for seed in range(12):
        for qtype, question, answer in GroundedAnnotator(seed).annotate(name, f):
            v = validate(answer, qtype, f)
            assert v.ok, (qtype, answer, v.reasons)
            assert v.text == answer and not v.refined
            for text in (question, answer):      # every word is a table word
                assert table.table["unk"] not in table.encode(text)[0], text


@pytest.mark.parametrize("name,labels", [
    ("free_road_left_turn_ahead", {"long": "keep", "cause": "clear", "lat": "prepare"}),
    ("turning_left_now", {"lat": "execute"}),
    ("red_light_stop", {"long": "stop", "cause": "light"}),
    ("waiting_at_red_behind_lead", {"long": "wait", "cause": "light"}),
    ("start_on_green", {"long": "start", "cause": "green"}),
    ("slow_for_lead", {"long": "slow", "cause": "lead_moving"}),
    ("roundabout_second_exit", {"lat": "prepare", "exit_number": 2}),
    ("lane_change_left", {"lat": "change_left"}),
])
def test_decision_labels(name: str, labels: dict) -> None:
    got = decide(facts(name))
    assert {k: got[k] for k in labels} == labels, got


def test_facts_of_a_scene() -> None:
    f = facts("slow_for_lead")
    assert f.lead is not None and f.lead.id == 100 and f.lead.route_ds_m == pytest.approx(20.0)
    assert f.lane is not None and (f.lane.position, f.lane.count) == ("right", 2)
    other = next(v for v in f.vehicles if v.id == 101)
    assert not other.in_path and other.y_m == pytest.approx(3.2) and other.x_m < 0
    assert f.nav.current_action == LEFT and f.nav.distance_m == pytest.approx(70.0)
    r = facts("red_light_stop")
    assert r.light is not None and (r.light.state, round(r.light.distance_m)) == ("red", 20)
    assert facts("lane_change_left").motion.lane_change == "left"
    assert facts("right_turn_ahead_single_lane").lane.position == "only"


# (scene, question type, answer, failing step, words in the reason)
REJECTIONS = [
    # consistency: the decision against the expert's future and the SNG
    ("turning_left_now", "decision", "Keep the speed. Turn left as the navigation says.",
     None, None),
    ("free_road_left_turn_ahead", "decision", "Keep the speed. Turn left as the navigation "
     "says.", "consistency", "go left now"),
    ("free_road_left_turn_ahead", "decision", "Stop because the traffic light ahead is red.",
     "consistency", "'stop'"),
    ("red_light_stop", "decision", "Speed up. Keep the lane.", "consistency", "'accelerate'"),
    ("lane_change_left", "decision", "Keep the speed. Keep the lane.", "consistency",
     "keep the lane"),
    ("free_road_left_turn_ahead", "decision", "Keep the speed. Change to the left lane.",
     "consistency", "change to the left"),
    ("waiting_at_red_behind_lead", "decision", "Wait for the green light.", "consistency",
     "green light"),
    ("start_on_green", "decision", "Start moving because the traffic light ahead is red.",
     "accuracy", "light is green"),
    ("free_road_left_turn_ahead", "decision", "Keep the speed. Prepare to turn right in about "
     "60 m.", "accuracy", "not the SNG's"),
    ("free_road_left_turn_ahead", "decision", "Give way. Keep the lane.", "accuracy",
     "give way"),
    # accuracy: named things that are not there
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn right.", "accuracy",
     "not the SNG's"),
    ("free_road_left_turn_ahead", "navigation", "In about 20 m, turn left.", "accuracy",
     "not the SNG's"),
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn left. Then, merge.",
     "accuracy", "slot next"),
    ("roundabout_second_exit", "navigation", "In about 50 m, enter the roundabout and take the "
     "third exit.", "accuracy", "exit 3"),
    ("roundabout_second_exit", "navigation", "In about 50 m, enter the roundabout and take the "
     "second exit.", None, None),
    ("free_road_left_turn_ahead", "scene", "The lead vehicle is 20 m ahead in our lane, "
     "stopped.", "accuracy", "there is none"),
    ("free_road_left_turn_ahead", "scene", "The traffic light ahead is red, 30 m away.",
     "accuracy", "none ahead"),
    ("red_light_stop", "scene", "The traffic light ahead is green, 20 m away.", "accuracy",
     "light is red"),
    ("red_light_stop", "scene", "There is no traffic light ahead.", "accuracy",
     "says no traffic light"),
    ("slow_for_lead", "scene", "A car is 10 m behind on the right.", "accuracy",
     "not there"),
    ("slow_for_lead", "scene", "A car is 10 m behind on the left.", None, None),
    ("slow_for_lead", "scene", "The lead vehicle is 20 m ahead in our lane, stopped.",
     "accuracy", "attributes differ"),
    ("slow_for_lead", "scene", "The lead vehicle is 35 m ahead in our lane, moving at 4 m/s.",
     "accuracy", "attributes differ"),
    ("slow_for_lead", "scene", "There is no vehicle ahead in our lane within 40 m.",
     "accuracy", "says no vehicle"),
    ("slow_for_lead", "scene", "We are in the left lane of 2.", "accuracy", "right lane"),
    ("slow_for_lead", "scene", "We are in the right lane of 3.", "accuracy", "2 lanes"),
    ("slow_for_lead", "scene", "There is no traffic light ahead. We are stopped.", "accuracy",
     "ego is stopped"),
    ("straight_on", "trajectory", "(6.0, 0.0), (12.0, 0.0), (18.0, 0.0), (24.0, 0.0), (30.0, "
     "0.0), (36.0, 0.0), (42.0, 0.0), (48.0, 1.0).", "accuracy", "waypoints differ"),
    # language: format, length, vocabulary, normalised wording
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn left at the bananas.",
     "language", "vocabulary"),
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn the the left.",
     "language", "doubled word"),
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn left. In about 60 m, turn "
     "left.", "language", "repeated"),
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn left. then, go straight.",
     "language", "capital"),
    ("free_road_left_turn_ahead", "navigation", "Keep the lane.", "language",
     "names no maneuver"),
    ("free_road_left_turn_ahead", "navigation", "In about 355 m, turn left.", "language",
     "numbers"),
    ("free_road_left_turn_ahead", "navigation", "In about 60 m, turn left & go.", "language",
     "punctuation"),
    ("straight_on", "trajectory", "(6.0, 0.0), (12.0, 0.0).", "language", "waypoints"),
    ("free_road_left_turn_ahead", "plan", "Global planning: In about 60 m, turn left. Local "
     "planning: Keep the speed. Prepare to turn left in about 60 m.", "language",
     "missing parts"),
]


@pytest.mark.parametrize("name,qtype,answer,step,words", REJECTIONS)
def test_validator_table(name: str, qtype: str, answer: str, step: str | None,
                         words: str | None) -> None:
    v = validate(answer, qtype, facts(name))
    if step is None:
        assert v.ok, v.reasons
        return
    assert not v.ok and step in v.failed, v.reasons
    assert any(words in r for r in v.reasons[step]), v.reasons[step]


@pytest.mark.parametrize("raw,refined", [
    ("in about 60 metres, turn left", "In about 60 m, turn left."),
    ("**In about 60 m  ,turn left .**", "In about 60 m, turn left."),
    ("In about 60 m \u2013 turn left.", "In about 60 m - turn left."),
    ("\u201cIn about 60 m, turn left.\u201d", "In about 60 m, turn left."),
    ("The car is 12 meters ahead, moving at 5 meters per second.",
     "The car is 12 m ahead, moving at 5 m/s."),
    ("Take the second exit.", "Take the second exit."),
])
def test_normalize(raw: str, refined: str) -> None:
    assert normalize(raw) == refined


def test_refined_answer_is_kept_refined() -> None:
    v = validate("in about 60 metres,turn left", "navigation", facts("free_road_left_turn_ahead"))
    assert v.ok and v.refined and v.text == "In about 60 m, turn left."
    bad = validate("In about 60 m, turn l\u00e9ft.", "navigation",
                   facts("free_road_left_turn_ahead"))
    assert bad.failed == ["language"] and "not ASCII" in bad.reasons["language"][0]


def test_every_phrase_variant_parses_back() -> None:
    for action, variants in P.ACTION_PHRASES.items():
        for p in variants:
            c = parse(f"In about 35 m, {p}.", "navigation")
            assert [(m.action, m.distance_m) for m in c.maneuvers] == [(action, 35.0)], p
    for hint, variants in P.HINT_PHRASES.items():
        for p in variants:
            c = parse(f"Then, {P.fill_ord(p, 3)}.", "navigation")
            assert [(m.hint, m.slot) for m in c.maneuvers] == [(hint, "next")], p
            assert c.maneuvers[0].exit_number == (3 if "{ord}" in p else 0)
    for kind, table in (("long", P.LONG_PHRASES), ("lat", P.LAT_PHRASES)):
        for value, variants in table.items():
            for p in variants:
                c = parse(p[0].upper() + p[1:] + ".", "decision")
                assert [(d.kind, d.value) for d in c.decisions] == [(kind, value)], p
    for (lon, side), variants in P.DIRECTION_PHRASES.items():
        for p in variants:
            c = parse(f"A car is 12 m {p}.", "scene")
            assert [(v.lon, v.side, v.distance_m) for v in c.vehicles] == [(lon, side, 12.0)], p
    c = parse("Get ready for the left turn in about 30 m.", "decision")
    assert [(m.action, m.prepare, m.distance_m) for m in c.maneuvers] == [(LEFT, True, 30.0)]
    c = parse("Slow down because the navigation says to turn left in 30 m.", "decision")
    assert [m.role for m in c.maneuvers] == ["nav"]


def test_parse_refuses_what_the_text_rule_refuses() -> None:
    with pytest.raises(ValueError, match="not ASCII"):
        parse("turn l\u00e9ft", "navigation")


def test_tbt_sentence_is_a_valid_navigation_answer() -> None:
    f = facts("roundabout_second_exit")
    assert validate(f.nav.text, "navigation", f).ok, f.nav.text


def test_corrupt_rejects_unknown_category() -> None:
    with pytest.raises(ValueError, match="category"):
        corrupt("bogus", "x", "scene", facts("straight_on"), random.Random(0))


def test_corrupted_set_ci_sized(tmp_path_factory) -> None:
    """The benchmark (python/benchmarks/qa_validator.py) in small: every corruption the
    corruptor makes on a SUMO world and the hand-made scenes is rejected, the clean answers
    accepted (targets: >= 99 % each)."""
    from sng.world.dataset import load_manifest
    from sng.world.shards import ShardReader
    root = tiny_world(tmp_path_factory)
    fx = FactExtractor()
    all_facts = [facts(n) for n in SCENES]
    for s in load_manifest(root)["shards"]:
        r = ShardReader(root / s["path"])
        all_facts += [fx(r[i]) for i in range(0, len(r), 2)]
    rng = random.Random(5)
    n = {c: 0 for c in CATEGORIES}
    rejected = {c: 0 for c in CATEGORIES}
    clean = accepted = 0
    for k, f in enumerate(all_facts):
        for qtype, _, a in GroundedAnnotator(k).annotate(str(k), f):
            clean += 1
            accepted += validate(a, qtype, f).ok
            for cat in CATEGORIES:
                bad = corrupt(cat, a, qtype, f, rng)
                if bad is not None:
                    n[cat] += 1
                    rejected[cat] += not validate(bad, qtype, f).ok
    assert accepted >= 0.99 * clean, (accepted, clean)
    for cat in CATEGORIES:
        assert n[cat] >= 20, (cat, n)
        assert rejected[cat] >= 0.99 * n[cat], (cat, rejected[cat], n[cat])
