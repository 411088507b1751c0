"""Topic names and AMQP topic patterns, the same for every bus.

A topic is dot-separated words (`cell.tending.state.yumi.left_arm`). Element names may hold
dots themselves (a YuMi's members are `yumi.left_arm` …), so an element is the *rest* of its
topic, and `cell.tending.state.yumi.#` follows every member of one robot. Patterns use AMQP's
topic-exchange rules: `*` matches exactly one word, `#` zero or more, so the in-process bus
routes exactly as RabbitMQ would and a subscription means the same on both.
"""

from __future__ import annotations

import re
from functools import lru_cache

MAX_TOPIC = 255  # AMQP's limit on a routing key, in bytes (we keep to ASCII, so characters)
_WORD = re.compile(r"[A-Za-z0-9_-]+")


class BadTopic(ValueError):
    """A topic or pattern that is not dot-separated words."""


def check_topic(topic: str) -> str:
    """The topic itself, or BadTopic: non-empty words of letters, digits, `_` and `-`."""
    _check(topic, wildcards=False)
    return topic


def check_pattern(pattern: str) -> str:
    """The pattern itself, or BadTopic; words may also be `*` or `#`."""
    _check(pattern, wildcards=True)
    return pattern


def _check(text: object, wildcards: bool) -> None:
    what = "pattern" if wildcards else "topic"
    if not isinstance(text, str) or not text:
        raise BadTopic(f"a {what} must be a non-empty string, got {text!r}")
    if len(text) > MAX_TOPIC:
        raise BadTopic(f"{what} longer than {MAX_TOPIC} characters")
    for word in text.split("."):
        if wildcards and word in ("*", "#"):
            continue
        if not _WORD.fullmatch(word):
            raise BadTopic(f"{what} {text!r}: bad word {word!r} (letters, digits, _ and - only)")


def matches(pattern: str, topic: str) -> bool:
    """Whether `topic` is routed to a queue bound with `pattern` (AMQP topic exchange rules)."""
    return _compiled(pattern).fullmatch(topic) is not None


@lru_cache(maxsize=1024)
def _compiled(pattern: str) -> re.Pattern[str]:
    # Build a regex word by word. `#` may match zero words, which also swallows the dot that
    # would join it to its neighbour: `a.#` matches `a`, `#.b` matches `b`, `a.#.b` matches `a.b`.
    words = pattern.split(".")
    out = ""
    for i, word in enumerate(words):
        first = i == 0
        if word == "#":
            out += r"(?:[^.]+(?:\.[^.]+)*)?" if first else r"(?:\.[^.]+)*"
            continue
        piece = r"[^.]+" if word == "*" else re.escape(word)
        if first:
            out += piece
        elif words[i - 1] == "#" and i == 1:
            # after a leading `#`: a dot only if `#` matched something
            out = rf"(?:{out}\.)?" if out else ""
            out = rf"(?:[^.]+(?:\.[^.]+)*\.)?{piece}"
        else:
            out += r"\." + piece
    return re.compile(out)


# ---- the topics episodic uses


def state_topic(cell: str, element: str) -> str:
    """Where an element's state changes are published."""
    return check_topic(f"cell.{cell}.state.{element}")


def cmd_topic(cell: str, element: str) -> str:
    """Where commands for an element are sent (as requests)."""
    return check_topic(f"cell.{cell}.cmd.{element}")


def reply_topic(cell: str, client: str) -> str:
    """Where replies to one client's requests about one cell come back."""
    return check_topic(f"cell.{cell}.reply.{client}")


def reply_for(topic: str, client: str) -> str:
    """The reply topic for a request sent to `topic`: its cell's reply topic, else `reply.<client>`."""
    words = topic.split(".")
    if len(words) >= 3 and words[0] == "cell":
        return reply_topic(words[1], client)
    return check_topic(f"reply.{client}")


def reply_patterns(client: str) -> tuple[str, ...]:
    """The patterns that catch every reply `reply_for` can name for this client."""
    return (f"cell.*.reply.{client}", f"reply.{client}")


def element_of(topic: str) -> str | None:
    """The element a `cell.<cell>.<kind>.<element…>` topic is about, or None."""
    words = topic.split(".")
    if len(words) >= 4 and words[0] == "cell":
        return ".".join(words[3:])
    return None
