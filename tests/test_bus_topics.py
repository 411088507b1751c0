"""Topic names and AMQP topic-pattern matching, shared by both buses."""

from __future__ import annotations

import pytest

from episodic_cli.bus.topics import (
    BadTopic,
    check_pattern,
    check_topic,
    cmd_topic,
    element_of,
    matches,
    reply_for,
    state_topic,
)

CASES = [
    ("cell.c.state.tester", "cell.c.state.tester", True),
    ("cell.c.state.tester", "cell.c.state.door", False),
    ("cell.*.state.tester", "cell.c.state.tester", True),
    ("cell.*.state", "cell.c.state.tester", False),
    ("*", "cell", True),
    ("*", "cell.c", False),
    ("cell.#", "cell", True),
    ("cell.#", "cell.c.state.yumi.left_arm", True),
    ("#", "cell.c", True),
    ("#.tester", "tester", True),
    ("#.tester", "cell.c.state.tester", True),
    ("#.tester", "cell.c.state.testers", False),
    ("cell.#.left_arm", "cell.left_arm", True),
    ("cell.#.left_arm", "cell.c.state.yumi.left_arm", True),
    ("cell.*.#", "cell", False),
    ("cell.*.#", "cell.c", True),
    ("#.#", "a", True),
    ("a.*.c", "a.b.b.c", False),
]


@pytest.mark.parametrize(("pattern", "topic", "expected"), CASES)
def test_patterns_match_as_on_a_topic_exchange(pattern: str, topic: str, expected: bool) -> None:
    """`*` takes exactly one word and `#` zero or more, as RabbitMQ routes them."""
    assert matches(pattern, topic) is expected


def test_member_elements_span_several_words() -> None:
    """A YuMi member's topic is followed by a pattern for the whole robot."""
    assert matches("cell.c.state.yumi.#", state_topic("c", "yumi.left_gripper"))


def test_element_is_the_rest_of_the_topic() -> None:
    """element_of gives back the dotted element name a topic was built from."""
    assert element_of(cmd_topic("c", "yumi.left_arm")) == "yumi.left_arm"


@pytest.mark.parametrize("topic", ["", "a..b", "a.b.", "a b", "a.*", "a.#", "é", "x" * 256])
def test_bad_topics_are_refused(topic: str) -> None:
    """Empty words, spaces, wildcards and over-long names are not topics."""
    with pytest.raises(BadTopic):
        check_topic(topic)


def test_wildcards_are_whole_words_of_a_pattern() -> None:
    """A pattern may hold `*` and `#` as whole words, not inside a word."""
    assert check_pattern("cell.*.state.#") == "cell.*.state.#"
    with pytest.raises(BadTopic):
        check_pattern("cell.a*")


def test_a_cell_name_with_spaces_is_not_a_topic_word() -> None:
    """Topics are built from words: a cell named with a space is refused, not mangled."""
    with pytest.raises(BadTopic):
        state_topic("machine tending", "tester")


def test_replies_go_to_the_requesters_reply_topic_of_that_cell() -> None:
    """A request about cell c from client k is answered on cell.c.reply.k."""
    assert reply_for("cell.c.cmd.tester", "k") == "cell.c.reply.k"
    assert reply_for("ops.ping", "k") == "reply.k"
