"""hil.faults.registry: a kind is one registered class; a new one needs nothing else (shown by one
defined here, for the test's duration: parsed, validated, injected, listed in the help and the docs)."""

from __future__ import annotations

import pytest

from hil.cli import build_parser
from hil.faults import (REGISTRY, Fault, FaultSpecError, Frame, Outcome, integer_option, kinds_sentence,
                        parse_fault, register)
from hil.faults.registry import copy_msg
from hil.faults.table import markdown


class Flip(Fault):
    """XORs the first data byte with ``mask``."""

    kind = "flip"
    aliases = ("xor",)
    options = {"mask": integer_option("the bits flipped in byte 0 (1..255)")}
    effect = "frames with bits of byte 0 flipped"

    @classmethod
    def check(cls, spec, network):
        if not 1 <= spec.options.get("mask", 0) <= 255:
            raise FaultSpecError.of(spec, "a flip needs mask=1..255")

    def apply(self, frame: Frame) -> Outcome:
        data = bytearray(frame.msg.data)
        data[0] ^= int(self.spec.options["mask"])
        frame.msg = copy_msg(frame.msg, data)
        return Outcome.CHANGED


@pytest.fixture
def flip():
    register(Flip)
    yield Flip
    del REGISTRY[Flip.kind]


def test_a_new_kind_parses_and_validates(network, flip):
    spec = parse_fault("xor:ECM_Status@0.1s+0.05s,mask=0x0f", network)
    assert (spec.kind, spec.message, spec.options) == ("flip", "ECM_Status", {"mask": 15.0})
    with pytest.raises(FaultSpecError, match="a flip needs mask=1..255"):
        parse_fault("flip:ECM_Status@1s", network)
    with pytest.raises(FaultSpecError, match=r"unknown option 'by=1' for flip \(options: mask\)"):
        parse_fault("flip:ECM_Status@1s,by=1", network)
    with pytest.raises(FaultSpecError, match="expected one of drop, .*, busoff, flip"):
        parse_fault("explode:ECM_Status@1s", network)


def test_a_new_kind_injects(wire, flip):
    w = wire("flip:ECM_Status@0.1s+0.05s,mask=0x0f")
    for k in range(20):
        w.send("ECM", "ECM_Status", k)
    sent = {t // 10_000_000: bytes(m.data) for t, m in w.frames}
    clean = wire()
    for k in range(20):
        clean.send("ECM", "ECM_Status", k)
    ref = {t // 10_000_000: bytes(m.data) for t, m in clean.frames}
    flipped = sorted(k for k in ref if sent[k] != ref[k])
    assert flipped == [10, 11, 12, 13, 14]
    assert all(sent[k][0] == ref[k][0] ^ 0x0F and sent[k][1:] == ref[k][1:] for k in flipped)
    assert w.injector.faults[0].frames_affected == 5


def test_a_new_kind_is_in_the_help_and_the_docs(flip):
    run = build_parser()._subparsers._group_actions[0].choices["run"]
    help_text = " ".join(run.format_help().split())
    assert "busoff flip (docs/faults.md)" in help_text
    assert "| `flip` (`xor`) | message | `mask=`: the bits flipped in byte 0 (1..255) | frames with bits of byte 0 " \
           "flipped |" in markdown()
    assert kinds_sentence().endswith("`busoff`, `flip` (`mask=`)")


def test_a_taken_name_or_an_incomplete_kind_is_refused(flip):
    class Again(Flip):
        aliases = ()
    with pytest.raises(ValueError, match="'flip' is already registered"):
        register(Again)

    class Alias(Flip):
        kind, aliases = "other", ("dup",)
    with pytest.raises(ValueError, match="'dup' is already registered"):
        register(Alias)

    class NoEffect(Fault):
        kind = "vague"
    with pytest.raises(TypeError, match="needs kind, effect and a target"):
        register(NoEffect)
    assert "other" not in REGISTRY and "vague" not in REGISTRY
