"""The ``openai`` annotator: the paper's staged annotation (section III-B) with a VLM behind an
OpenAI-compatible endpoint (``openai_api.ChatClient``).

- stage 1, global planning: a summary of the navigation from the SNG (TBT sentence + navigation
  path), no image;
- stage 2, local planning: the front camera, the stage-1 summary and the object labels (the
  world's lead vehicle, vehicles that matter, the ego's traffic light, its lane and speed, and
  what the expert's next 4 s do), asking for the decision and its cause; a second stage-2
  request asks for the scene description (vehicles and lights with positions);
- stage 3, waypoints: the expert's future, to be written as the answer's waypoints.

The ``plan`` answer joins the three parts ("Global planning: ... Local planning: ... Waypoints:
..."). Every answer then goes through the same three-step validation as the grounded
annotator's. A request that fails for good leaves its answers None with the error.
"""

from __future__ import annotations

import base64
import random

import numpy as np

from sng.qa import grounded as G
from sng.qa import phrases as P
from sng.qa.facts import SceneFacts
from sng.qa.openai_api import ChatClient, ChatError, ChatSettings

SYSTEM = ("You annotate driving scenes for a driving model. The ego vehicle drives on the right. "
          "Answer in plain English sentences only: no lists, no markdown, no quotes. Distances "
          "in m as whole numbers, speeds in m/s as whole numbers. Use the words of the examples.")

STAGE1 = ("Navigation (turn-by-turn): {tbt}\nNavigation path ahead, ego frame (x forward, y "
          "left) in m: {path}.\nSummarise the global navigation for the driver in one or two "
          "sentences: the next maneuver, in how many metres, and the one after it. Example: "
          "\"In about 35 m, enter the roundabout and take the second exit. Then, turn left.\"")
STAGE2_DECISION = (
    "Global navigation: {summary}\nObject labels (ego frame, m, m/s): {labels}\nWhat the ego "
    "vehicle does in the next 4 s: {motion}.\nState the local planning decision and its cause "
    "in two sentences. First the speed decision (stop / wait / slow down / keep the speed / "
    "follow the lead vehicle / speed up / start moving / give way) with its cause, then the "
    "lateral decision (keep the lane / change to the left lane / prepare to turn left in about "
    "D m / turn left / enter the roundabout and take the Nth exit). Example: \"Slow down "
    "because the traffic light ahead is red. Prepare to turn left in about 30 m.\"")
STAGE2_SCENE = (
    "Object labels (ego frame, m, m/s): {labels}\nDescribe the lead vehicle, the traffic light "
    "for our lane and the vehicles that matter, with their positions, in short sentences. "
    "Example: \"The lead vehicle is 12 m ahead in our lane, moving at 5 m/s. The traffic light "
    "ahead is red, 25 m away. A car is 8 m behind on the left.\"")
STAGE3 = ("The ego vehicle's future positions every 0.5 s for 4 s, ego frame (x forward, y left) "
          "in m: {future}.\nWrite them as eight (x, y) pairs with one decimal, separated by "
          "commas, nothing else. Example: \"(1.0, 0.0), (2.1, 0.1), (3.1, 0.1), (4.2, 0.2), (5.2, "
          "0.3), (6.3, 0.4), (7.3, 0.5), (8.4, 0.6).\"")


def object_labels(f: SceneFacts) -> str:
    """The world's labels in the answer language (the grounded scene, all of it)."""
    rng = random.Random(0)
    parts = [G.scene(f, rng)]
    if f.lane is not None:
        parts.append(f"Ego lane: {f.lane.position} lane of {f.lane.count}.")
    parts.append(f"Ego speed: {f.motion.speed_mps:.0f} m/s.")
    return " ".join(parts)


def motion_text(f: SceneFacts) -> str:
    m = f.motion
    lc = f"changes to the {m.lane_change} lane" if m.lane_change else "stays in its lane"
    return (f"speed from {m.speed_mps:.1f} to {m.end_speed_mps:.1f} m/s (slowest "
            f"{m.min_speed_mps:.1f}), {m.travelled_m:.0f} m driven, heading change "
            f"{np.degrees(m.heading_change_rad):+.0f} deg, {lc}")


def _path_text(path_xy: np.ndarray) -> str:
    return ", ".join(f"({x:.0f}, {y:.0f})" for x, y in np.asarray(path_xy)[:, :2])


def image_part(jpeg: bytes) -> dict:
    url = "data:image/jpeg;base64," + base64.b64encode(jpeg).decode("ascii")
    return {"type": "image_url", "image_url": {"url": url}}


def _messages(text: str, image: bytes | None = None) -> list[dict]:
    content: list[dict] | str = text
    if image is not None:
        content = [image_part(image), {"type": "text", "text": text}]
    return [{"role": "system", "content": SYSTEM}, {"role": "user", "content": content}]


class StagedAnnotator:
    """``annotate_batch([(key, facts, sample)])`` -> per item [(qtype, question, answer | None,
    error | None)]; questions drawn as the grounded annotator's (same seed, same text)."""

    name = "openai"

    def __init__(self, settings: ChatSettings, seed: int = 0,
                 question_types: tuple[str, ...] = P.QUESTION_TYPES,
                 client: ChatClient | None = None) -> None:
        unknown = set(question_types) - set(P.QUESTION_TYPES)
        if unknown:
            raise ValueError(f"question_types: unknown {sorted(unknown)}; known: "
                             f"{P.QUESTION_TYPES}")
        self.settings, self.seed, self.question_types = settings, int(seed), tuple(question_types)
        self.client = client or ChatClient(settings)

    def settings(self) -> dict:
        return {"name": self.name, "seed": self.seed, "question_types": list(self.question_types),
                "openai": self.settings.public()}

    def annotate_batch(self, items: list[tuple]) -> list[list[tuple]]:
        want = set(self.question_types)
        need1 = want & {"navigation", "plan", "decision"}
        need_dec = want & {"decision", "plan"}
        need3 = want & {"trajectory", "plan"}
        wave1, index1 = [], []
        for k, (_key, f, sample) in enumerate(items):
            if need1:
                wave1.append(_messages(STAGE1.format(tbt=f.nav.text, path=_path_text(f.path))))
                index1.append(("summary", k))
            if "scene" in want:
                wave1.append(_messages(STAGE2_SCENE.format(labels=object_labels(f)),
                                       sample.image_front))
                index1.append(("scene", k))
            if need3:
                fut = ", ".join(f"({x:.2f}, {y:.2f})" for x, y in f.future[:, :2])
                wave1.append(_messages(STAGE3.format(future=fut)))
                index1.append(("waypoints", k))
        got: dict[tuple[str, int], str | ChatError] = dict(zip(index1,
                                                               self.client.chat_many(wave1)))
        wave2, index2 = [], []
        for k, (_key, f, sample) in enumerate(items):
            summary = got.get(("summary", k))
            if need_dec and isinstance(summary, str):
                wave2.append(_messages(STAGE2_DECISION.format(
                    summary=summary, labels=object_labels(f), motion=motion_text(f)),
                    sample.image_front))
                index2.append(("decision", k))
        got.update(zip(index2, self.client.chat_many(wave2)))

        out = []
        for k, (key, f, _sample) in enumerate(items):
            rows = []
            for qtype in self.question_types:
                rng = random.Random(f"{self.seed}:{key}:{qtype}")
                q = G.question(qtype, f, rng)
                parts = {"navigation": ["summary"], "scene": ["scene"],
                         "decision": ["summary", "decision"], "trajectory": ["waypoints"],
                         "plan": ["summary", "decision", "waypoints"]}[qtype]
                vals = [got.get((p, k)) for p in parts]
                err = next((v for v in vals if isinstance(v, ChatError)), None)
                if err is not None or any(v is None for v in vals):
                    rows.append((qtype, q, None, str(err) if err else "stage not answered"))
                    continue
                if qtype == "plan":
                    a = (f"Global planning: {vals[0].strip()} Local planning: {vals[1].strip()} "
                         f"Waypoints: {vals[2].strip()}")
                else:
                    a = vals[-1].strip()
                rows.append((qtype, q, a, None))
            out.append(rows)
        return out
