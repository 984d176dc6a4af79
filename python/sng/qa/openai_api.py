"""A client for any OpenAI-compatible chat-completions endpoint (vLLM, llama.cpp's server, ...
serving e.g. Qwen2.5-VL), standard library only: retries with exponential backoff, an on-disk
cache keyed by the request, a rate limit shared by its threads, concurrency.

Protocol: ``POST {base_url}/chat/completions`` with ``{"model", "messages", "temperature",
"max_tokens"}``; images as ``{"type": "image_url", "image_url": {"url": "data:image/jpeg;base64,
..."}}`` content parts. The answer is ``choices[0].message.content`` (a string, or a list of
``{"type": "text", "text": ...}`` parts). ``Authorization: Bearer <key>`` when the environment
variable named by ``api_key_env`` is set (local servers need none).

Retried (up to ``max_retries`` times, waiting ``backoff_s * 2**k`` up to ``max_backoff_s``, or the
server's ``Retry-After``): HTTP 429 and 5xx, connection errors and timeouts, a body that is not the
expected JSON, an empty answer. Not retried: other HTTP 4xx (the request itself is wrong). What
still fails raises ``ChatError`` naming the endpoint, the status and the body's start. Only
successful answers are cached (``cache_dir/<2 hex>/<sha256>.json``, written atomically); the key
is the sha256 of the endpoint, model, messages and sampling parameters, so a changed prompt or
image is a new request. Nothing here runs unless the caller builds a ``ChatClient``.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
import time
import urllib.error
import urllib.request
import warnings
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

RETRY_STATUS = (429, 500, 502, 503, 504)


class ChatError(RuntimeError):
    """A request that failed for good (after retries where retrying makes sense)."""


@dataclass
class ChatSettings:
    base_url: str = "http://127.0.0.1:8000/v1"   # the server's OpenAI API root
    model: str = "Qwen2.5-VL-72B-Instruct"       # the served model name
    api_key_env: str = "OPENAI_API_KEY"          # environment variable holding the key
    temperature: float = 0.0
    max_tokens: int = 256                        # [tokens] of one answer
    timeout_s: float = 120.0                     # [s] one HTTP request
    max_retries: int = 5                         # [-] retries after the first try
    backoff_s: float = 1.0                       # [s] first wait; doubles each retry
    max_backoff_s: float = 30.0                  # [s] longest wait
    rate_limit_per_s: float = 0.0                # [1/s] request starts per second; 0 = none
    concurrency: int = 4                         # [-] requests in flight
    cache_dir: str = ""                          # on-disk cache; "" = none

    def check(self) -> None:
        def need(ok: bool, name: str, value: object, what: str) -> None:
            if not ok:
                raise ValueError(f"openai.{name}: {value!r} {what}")
        need(self.base_url.startswith(("http://", "https://")), "base_url", self.base_url,
             "must start with http:// or https://")
        need(bool(self.model), "model", self.model, "must not be empty")
        need(0.0 <= self.temperature <= 2.0, "temperature", self.temperature, "not in [0, 2]")
        need(self.max_tokens >= 1, "max_tokens", self.max_tokens, "must be >= 1")
        need(self.timeout_s > 0, "timeout_s", self.timeout_s, "must be > 0")
        need(self.max_retries >= 0, "max_retries", self.max_retries, "must be >= 0")
        need(self.backoff_s >= 0 and self.max_backoff_s >= self.backoff_s, "backoff_s",
             self.backoff_s, "must be >= 0 and <= max_backoff_s")
        need(self.rate_limit_per_s >= 0, "rate_limit_per_s", self.rate_limit_per_s,
             "must be >= 0")
        need(self.concurrency >= 1, "concurrency", self.concurrency, "must be >= 1")

    def public(self) -> dict:
        """The settings as the QA manifest records them (the key itself never)."""
        return {k: v for k, v in self.__dict__.items() if k != "cache_dir"}


@dataclass
class ChatStats:
    requests: int = 0          # HTTP requests sent
    cache_hits: int = 0
    retries: int = 0
    failures: int = 0          # ChatError raised
    by_status: dict = field(default_factory=dict)


class ChatClient:
    """Thread-safe; ``sleep`` and ``clock`` are injectable for tests."""

    def __init__(self, settings: ChatSettings, sleep: Callable[[float], None] = time.sleep,
                 clock: Callable[[], float] = time.monotonic) -> None:
        settings.check()
        self.settings = settings
        self.endpoint = settings.base_url.rstrip("/") + "/chat/completions"
        key = os.environ.get(settings.api_key_env, "")
        if not key and not settings.base_url.startswith(("http://127.", "http://localhost")):
            warnings.warn(f"openai.api_key_env: ${settings.api_key_env} is not set; requests to "
                          f"{settings.base_url} go without an Authorization header",
                          stacklevel=2)
        self._key = key
        self._sleep, self._clock = sleep, clock
        self._lock = threading.Lock()
        self._next_start = 0.0
        self.stats = ChatStats()
        self.cache = Path(settings.cache_dir) if settings.cache_dir else None
        if self.cache is not None:
            self.cache.mkdir(parents=True, exist_ok=True)

    # -- cache
    def request_key(self, messages: list[dict]) -> str:
        s = self.settings
        body = {"endpoint": self.endpoint, "model": s.model, "messages": messages,
                "temperature": s.temperature, "max_tokens": s.max_tokens}
        return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()

    def _cache_path(self, key: str) -> Path:
        assert self.cache is not None
        return self.cache / key[:2] / f"{key}.json"

    def _cached(self, key: str) -> str | None:
        if self.cache is None:
            return None
        p = self._cache_path(key)
        if not p.is_file():
            return None
        try:
            answer = json.loads(p.read_text())["answer"]
        except (ValueError, KeyError):     # a damaged entry is a miss
            return None
        return answer if isinstance(answer, str) and answer.strip() else None

    def _store(self, key: str, answer: str) -> None:
        if self.cache is None:
            return
        p = self._cache_path(key)
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(f"{p.name}.{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_text(json.dumps({"request_sha256": key, "model": self.settings.model,
                                   "answer": answer}))
        os.replace(tmp, p)

    # -- transport
    def _wait_for_rate(self) -> None:
        rate = self.settings.rate_limit_per_s
        if rate <= 0:
            return
        with self._lock:
            now = self._clock()
            start = max(now, self._next_start)
            self._next_start = start + 1.0 / rate
        if start > now:
            self._sleep(start - now)

    def _post(self, messages: list[dict]) -> tuple[int, str, dict]:
        s = self.settings
        body = json.dumps({"model": s.model, "messages": messages, "temperature": s.temperature,
                           "max_tokens": s.max_tokens}).encode()
        headers = {"Content-Type": "application/json"}
        if self._key:
            headers["Authorization"] = f"Bearer {self._key}"
        req = urllib.request.Request(self.endpoint, data=body, headers=headers, method="POST")
        self._wait_for_rate()
        with self._lock:
            self.stats.requests += 1
        try:
            with urllib.request.urlopen(req, timeout=s.timeout_s) as resp:
                return resp.status, resp.read().decode("utf-8", "replace"), dict(resp.headers)
        except urllib.error.HTTPError as e:
            return e.code, e.read().decode("utf-8", "replace"), dict(e.headers or {})

    @staticmethod
    def _content(text: str) -> str:
        """choices[0].message.content; ValueError when the body is not that."""
        doc = json.loads(text)
        content = doc["choices"][0]["message"]["content"]
        if isinstance(content, list):
            content = "".join(p.get("text", "") for p in content if isinstance(p, dict))
        if not isinstance(content, str):
            raise ValueError(f"content is {type(content).__name__}")
        return content

    def chat(self, messages: list[dict]) -> str:
        """The answer to one request (from the cache when it holds it)."""
        key = self.request_key(messages)
        hit = self._cached(key)
        if hit is not None:
            with self._lock:
                self.stats.cache_hits += 1
            return hit
        s = self.settings
        last = ""
        for attempt in range(s.max_retries + 1):
            if attempt:
                with self._lock:
                    self.stats.retries += 1
            wait = min(s.max_backoff_s, s.backoff_s * 2 ** attempt)
            try:
                status, text, headers = self._post(messages)
            except (urllib.error.URLError, TimeoutError, ConnectionError, OSError) as e:
                last = f"connection failed ({e})"
                self._sleep(wait)
                continue
            with self._lock:
                self.stats.by_status[status] = self.stats.by_status.get(status, 0) + 1
            if status != 200:
                last = f"HTTP {status}: {text[:200]!r}"
                if status not in RETRY_STATUS:
                    break
                retry_after = headers.get("Retry-After") or headers.get("retry-after")
                if retry_after:
                    try:
                        wait = min(s.max_backoff_s, max(0.0, float(retry_after)))
                    except ValueError:
                        pass
                self._sleep(wait)
                continue
            try:
                answer = self._content(text)
            except (ValueError, KeyError, IndexError, TypeError) as e:
                last = f"malformed response ({type(e).__name__}: {e}): {text[:200]!r}"
                self._sleep(wait)
                continue
            if not answer.strip():
                last = "empty answer"
                self._sleep(wait)
                continue
            self._store(key, answer)
            return answer
        with self._lock:
            self.stats.failures += 1
        raise ChatError(f"{self.endpoint}: {last} (after {s.max_retries} retries at most)")

    def chat_many(self, requests: list[list[dict]]) -> list[str | ChatError]:
        """Answers in order, ``concurrency`` requests in flight; a failed one is its ChatError."""
        def one(messages: list[dict]) -> str | ChatError:
            try:
                return self.chat(messages)
            except ChatError as e:
                return e

        if len(requests) <= 1 or self.settings.concurrency == 1:
            return [one(m) for m in requests]
        with ThreadPoolExecutor(max_workers=self.settings.concurrency) as pool:
            return list(pool.map(one, requests))
