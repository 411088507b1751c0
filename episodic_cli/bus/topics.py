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


@lru_cache(maxsize=4096)
def check_topic(topic: str) -> str:
    """The topic itself, or BadTopic: non-empty words of letters, digits, `_` and `-`."""
    _check(topic, wildcards=False)
    return topic


@lru_cache(maxsize=1024)
def check_pattern(pattern: str) -> str:
    """The pattern itself, or BadTopic; words may also be `*` or `#`."""
    _check(pattern, wildcards=True)
    return pattern


def check_word(word: str) -> str:
    """One topic word (a client or cell name inside a topic), or BadTopic."""
    if not isinstance(word, str) or len(word) > 100 or not _WORD.fullmatch(word):
        raise BadTopic(f"{word!r} is not a topic word (letters, digits, _ and - only)")
    return word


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


@lru_cache(maxsize=4096)
def matches(pattern: str, topic: str) -> bool:
    """Whether `topic` is routed to a queue bound with `pattern` (AMQP topic exchange rules)."""
    pw, tw = pattern.split("."), topic.split(".")
    # reach[j]: the first i pattern words can match the first j topic words. One row per
    # pattern word; `#` may take any number of topic words, including none.
    reach = [True] + [False] * len(tw)
    for word in pw:
        if word == "#":
            for j in range(1, len(tw) + 1):
                reach[j] = reach[j] or reach[j - 1]
        else:
            reach = [False] + [reach[j] and (word == "*" or word == tw[j]) for j in range(len(tw))]
    return reach[len(tw)]


# ---- the topics episodic uses


def state_topic(cell: str, element: str) -> str:
    """Where an element's state changes are published."""
    return check_topic(f"cell.{check_word(cell)}.state.{element}")


def cmd_topic(cell: str, element: str) -> str:
    """Where commands for an element are sent (as requests)."""
    return check_topic(f"cell.{check_word(cell)}.cmd.{element}")


def reply_topic(cell: str, client: str) -> str:
    """Where replies to one client's requests about one cell come back."""
    return check_topic(f"cell.{check_word(cell)}.reply.{check_word(client)}")


def reply_for(topic: str, client: str) -> str:
    """Where replies to a request on `topic` go: its cell's reply topic, else `reply.<client>`."""
    words = topic.split(".")
    if len(words) >= 3 and words[0] == "cell":
        return reply_topic(words[1], client)
    return check_topic(f"reply.{check_word(client)}")


def reply_patterns(client: str) -> tuple[str, ...]:
    """The patterns that catch every reply `reply_for` can name for this client."""
    return (f"cell.*.reply.{client}", f"reply.{client}")


def element_of(topic: str) -> str | None:
    """The element a `cell.<cell>.<kind>.<element…>` topic is about, or None."""
    words = topic.split(".")
    if len(words) >= 4 and words[0] == "cell":
        return ".".join(words[3:])
    return None


def ctl_topic(cell: str, what: str) -> str:
    """Where a served cell takes its cell-wide requests (hello, step_until, shutdown)."""
    return check_topic(f"cell.{check_word(cell)}.ctl.{check_word(what)}")


def lead_topic(cell: str, arm: str) -> str:
    """Where lead-through (hand guidance) for one arm goes: to its robot's driver."""
    return check_topic(f"cell.{check_word(cell)}.lead.{arm}")


def device_topic(cell: str, element: str) -> str:
    """The world's side of an element whose driver runs in a process of its own: the driver's
    Bridge sends it the commands its Decorator accepted."""
    return check_topic(f"cell.{check_word(cell)}.device.{element}")


def device_state_topic(cell: str, element: str) -> str:
    """Where the world posts such an element's raw state changes, for its driver to publish."""
    return check_topic(f"cell.{check_word(cell)}.device_state.{element}")
