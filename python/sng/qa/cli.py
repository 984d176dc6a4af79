"""``sng-qa`` (until installed: ``python -m sng.qa``): generate, validate and evaluate SNG-QA."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sng.qa import phrases as P


def _types(text: str) -> tuple[str, ...]:
    types = tuple(t for t in text.split(",") if t)
    unknown = set(types) - set(P.QUESTION_TYPES)
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown question types {sorted(unknown)}; known: "
                                         f"{','.join(P.QUESTION_TYPES)}")
    return types


def build_parser() -> argparse.ArgumentParser:
    """sng-qa's parser (every option with its help text; tests/test_cli_help.py walks it)."""
    ap = argparse.ArgumentParser(prog="sng-qa", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)

    g = sub.add_parser("generate", help="QA pairs for every sample of a world dataset")
    g.add_argument("--data", required=True, help="dataset folder (manifest.json + shards)")
    g.add_argument("--out", default="", help="QA folder (default DATA/qa)")
    g.add_argument("--annotator", choices=("grounded", "openai"), default="grounded",
                   help="who writes the answers: grounded (templates from the sample's facts) "
                   "or openai (an OpenAI-compatible chat-completions server, validated)")
    g.add_argument("--seed", type=int, default=0, help="wording seed")
    g.add_argument("--types", type=_types, default=P.QUESTION_TYPES,
                   help=f"question types, comma-separated (default {','.join(P.QUESTION_TYPES)})")
    g.add_argument("--splits", default="train,val,test",
                   help="comma list of dataset splits to annotate")
    g.add_argument("--workers", type=int, default=1, help="processes, one shard each")
    g.add_argument("--limit-shards", type=int, default=0, help="at most this many shards now")
    g.add_argument("--force", action="store_true", help="ignore an existing QA manifest")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    o = g.add_argument_group("openai annotator (only with --annotator openai)")
    o.add_argument("--base-url", default="http://127.0.0.1:8000/v1",
                   help="chat-completions server (a local one: nothing downloads)")
    o.add_argument("--model", default="Qwen2.5-VL-72B-Instruct",
                   help="model name sent to the server")
    o.add_argument("--api-key-env", default="OPENAI_API_KEY",
                   help="environment variable that holds the API key")
    o.add_argument("--concurrency", type=int, default=4, help="requests in flight at once")
    o.add_argument("--rate-limit", type=float, default=0.0, help="requests per second, 0 = none")
    o.add_argument("--retries", type=int, default=5,
                   help="attempts per request after a failure or a rejected answer")
    o.add_argument("--timeout", type=float, default=120.0, help="[s] per request")
    o.add_argument("--max-tokens", type=int, default=256, help="answer length limit [tokens]")
    o.add_argument("--temperature", type=float, default=0.0, help="sampling temperature")
    o.add_argument("--cache", default="", help="on-disk cache (default OUT/openai_cache)")

    e = sub.add_parser("evaluate", help="score generated answers per question type")
    e.add_argument("--data", required=True, help="dataset folder the answers are about")
    e.add_argument("--answers", required=True,
                   help='JSON lines {"id": "<shard>:<sample>:<type>", "answer": ...}')
    e.add_argument("--waypoint-tol", type=float, default=1.0, help="[m] per coordinate")
    e.add_argument("--out", default="", help="write the JSON here (default: stdout)")

    v = sub.add_parser("validate", help="the three checks on one answer of one sample")
    v.add_argument("--data", required=True, help="dataset folder of the sample")
    v.add_argument("--id", required=True, help="<shard>:<sample>:<type>")
    v.add_argument("--answer", required=True, help="the answer text to check")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.cmd == "generate":
            from sng.qa.generate import AnnotatorSpec, generate
            out = Path(args.out) if args.out else Path(args.data) / "qa"
            openai = {}
            if args.annotator == "openai":
                openai = {"base_url": args.base_url, "model": args.model,
                          "api_key_env": args.api_key_env, "concurrency": args.concurrency,
                          "rate_limit_per_s": args.rate_limit, "max_retries": args.retries,
                          "timeout_s": args.timeout, "max_tokens": args.max_tokens,
                          "temperature": args.temperature,
                          "cache_dir": args.cache or str(out / "openai_cache")}
            spec = AnnotatorSpec(args.annotator, args.seed, args.types, openai)
            m = generate(args.data, out, spec, tuple(args.splits.split(",")), args.workers,
                         args.limit_shards, args.force, progress=not args.no_progress)
            print(json.dumps(m["totals"], indent=1))
            print(f"[sng-qa] {out / 'manifest.json'}")
        elif args.cmd == "evaluate":
            from sng.qa.evaluate import evaluate_file
            res = json.dumps(evaluate_file(args.data, args.answers, args.waypoint_tol), indent=1)
            if args.out:
                Path(args.out).write_text(res)
            else:
                print(res)
        else:
            from sng.qa.facts import FactExtractor
            from sng.qa.validate import validate
            from sng.world.shards import ShardReader
            source, sample, qtype = args.id.rsplit(":", 2)
            f = FactExtractor()(ShardReader(Path(args.data) / source)[int(sample)])
            res = validate(args.answer, qtype, f)
            print(json.dumps({"ok": res.ok, "text": res.text, "reasons": res.reasons}, indent=1))
            return 0 if res.ok else 1
    except ValueError as err:
        print(f"sng-qa: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
