"""Answer accuracy of generated answers (a QA model's), per question type, by reading each answer
back into facts and checking them against the sample's ground truth (``validate``'s steps with
evaluation tolerances), never by string equality with a reference answer.

Input: JSON lines ``{"id": "<source shard>:<sample>:<type>", "answer": "..."}`` (the ids of a
QA file, ``generate.py``). Per question type:

- ``answer_accuracy``: answers whose every fact is right (accuracy step), that agree with the
  expert and the SNG (consistency step) and have the type's format and required content (the
  plan's three parts, 8 waypoints, a decision, a maneuver or a scene fact): the issue's "fact
  accuracy";
- ``fact_precision``: right claims / claims over all answers (a claim per maneuver, vehicle,
  light, lane, ego statement, decision; the waypoints as one);
- ``accuracy_pass``, ``consistency_pass``, ``language_pass``: each step alone;
- ``waypoint_ade_m`` / ``waypoint_fde_m``: mean of the answers that carry 8 waypoints.

Waypoints count as right within ``waypoint_tol_m`` (default 1.0 m per coordinate, a model's
text is not the expert's to the decimetre).
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from sng.qa import phrases as P
from sng.qa.facts import FactExtractor, SceneFacts
from sng.qa.validate import WAYPOINTS, validate

EVAL_WAYPOINT_TOL_M = 1.0


def score_answer(answer: str, qtype: str, f: SceneFacts,
                 waypoint_tol_m: float = EVAL_WAYPOINT_TOL_M) -> dict:
    """The scores of one answer (see module docstring)."""
    v = validate(answer, qtype, f, waypoint_tol_m=waypoint_tol_m)
    claims = v.claims
    n = claims.count() if claims is not None else 0
    if claims is not None and claims.waypoints:
        n = n - len(claims.waypoints) + 1          # the waypoints are one claim
    acc = v.reasons.get("accuracy", [])
    lang = v.reasons.get("language", [])
    fmt = [r for r in lang if r.startswith(("missing parts", "parts out of", "part ",
                                            "the navigation summary", "the local planning",
                                            "the scene names")) or "waypoints, expected" in r]
    out = {"claims": n, "wrong_claims": min(len(acc), n),
           "accuracy_pass": claims is not None and not acc,
           "consistency_pass": claims is not None and not v.reasons.get("consistency"),
           "language_pass": not lang}
    out["answer_correct"] = bool(out["accuracy_pass"] and out["consistency_pass"] and not fmt
                                 and claims is not None and n > 0)
    if claims is not None and claims.waypoints and len(claims.waypoints) == WAYPOINTS:
        err = np.hypot(*(np.asarray(claims.waypoints) - f.future[:, :2]).T)
        out["ade_m"], out["fde_m"] = float(err.mean()), float(err[-1])
    return out


def summarize(scores: dict[str, list[dict]]) -> dict:
    out = {}
    for qtype, rows in sorted(scores.items()):
        claims = sum(r["claims"] for r in rows)
        wrong = sum(r["wrong_claims"] for r in rows)
        ade = [r["ade_m"] for r in rows if "ade_m" in r]
        out[qtype] = {
            "answers": len(rows),
            "answer_accuracy": float(np.mean([r["answer_correct"] for r in rows])),
            "fact_precision": (claims - wrong) / claims if claims else 0.0,
            "accuracy_pass": float(np.mean([r["accuracy_pass"] for r in rows])),
            "consistency_pass": float(np.mean([r["consistency_pass"] for r in rows])),
            "language_pass": float(np.mean([r["language_pass"] for r in rows])),
            "waypoint_ade_m": float(np.mean(ade)) if ade else None,
            "waypoint_fde_m": float(np.mean([r["fde_m"] for r in rows if "fde_m" in r]))
            if ade else None,
        }
    return out


def evaluate_file(data: str | Path, answers: str | Path,
                  waypoint_tol_m: float = EVAL_WAYPOINT_TOL_M) -> dict:
    """Scores every line of ``answers`` against the dataset at ``data``."""
    from sng.world.shards import ShardReader

    data = Path(data)
    readers: dict[str, ShardReader] = {}
    fx = FactExtractor()
    scores: dict[str, list[dict]] = defaultdict(list)
    for n, line in enumerate(Path(answers).read_text().splitlines()):
        if not line.strip():
            continue
        row = json.loads(line)
        try:
            source, sample, qtype = str(row["id"]).rsplit(":", 2)
            index = int(sample)
        except (KeyError, ValueError) as e:
            raise ValueError(f"{answers}:{n + 1}: id {row.get('id')!r} is not "
                             "'<shard>:<sample>:<type>'") from e
        if qtype not in P.QUESTION_TYPES:
            raise ValueError(f"{answers}:{n + 1}: type {qtype!r} unknown; known: "
                             f"{P.QUESTION_TYPES}")
        if "answer" not in row or not isinstance(row["answer"], str):
            raise ValueError(f"{answers}:{n + 1}: no string field 'answer'")
        if source not in readers:
            readers[source] = ShardReader(data / source)
        f = fx(readers[source][index])
        scores[qtype].append(score_answer(row["answer"], qtype, f, waypoint_tol_m))
    return {"data": str(data), "answers": str(answers), "waypoint_tol_m": waypoint_tol_m,
            "by_type": summarize(scores)}
