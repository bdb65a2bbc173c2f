"""Kinds aimed at one signal (``Message.Signal``): they rewrite its raw value and make the CRC valid."""

from __future__ import annotations

from hil.faults.registry import SIGNAL, Fault, Frame, Outcome, register
from hil.faults.spec import FaultSpec, FaultSpecError, number_option
from hil.network import Network


@register
class Stuck(Fault):
    kind = "stuck"
    target = SIGNAL
    options = {"value": number_option("the physical value held (default: the signal's value at the start)")}
    effect = "the signal held (at its value at the start, or `value`)"

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        super().__init__(spec, network)
        self.value: int | None = None  # the raw value written, fixed by the first frame it takes

    def apply(self, frame: Frame) -> Outcome:
        if self.value is None:
            self.value = self._raw(frame)
        frame.msg = self.rewrite(frame.msg, {self.spec.signal: self.value})
        return Outcome.CHANGED

    def _raw(self, frame: Frame) -> int:
        spec = self.spec
        if "value" in spec.options:
            return self.network.signal(spec.message, spec.signal).to_raw(spec.options["value"])
        return int(self.network.message(spec.message).raw_values(frame.msg.data)[spec.signal])


@register
class Range(Fault):
    kind = "range"
    aliases = ("out_of_range",)
    target = SIGNAL
    options = {"value": number_option("a physical value outside the DBC range that fits the field "
                                      "(default: the field's raw max, else its raw min)")}
    effect = "the signal out of its DBC range (`value`, or the raw max/min)"

    @classmethod
    def check(cls, spec: FaultSpec, network: Network) -> None:
        range_raw(spec, network)  # raises when the signal has no out-of-range value

    def __init__(self, spec: FaultSpec, network: Network) -> None:
        super().__init__(spec, network)
        self.value = range_raw(spec, network)

    def apply(self, frame: Frame) -> Outcome:
        frame.msg = self.rewrite(frame.msg, {self.spec.signal: self.value})
        return Outcome.CHANGED


def range_raw(spec: FaultSpec, network: Network) -> int:
    """The raw value a ``range`` fault writes: ``value=`` encoded, or the field's extreme beyond the DBC range."""
    sig = network.signal(spec.message, spec.signal)
    lo_raw, hi_raw = sig.field_raw
    lo, hi = sig.physical_range
    if "value" in spec.options:
        value = spec.options["value"]
        raw = sig.to_raw(value)
        if lo <= value <= hi or not lo_raw <= raw <= hi_raw:
            raise FaultSpecError.of(spec, f"value={value:g} must be outside {spec.target}'s range "
                                          f"[{lo:g}, {hi:g}] and fit its {sig.length}-bit field")
        return raw
    for raw in (hi_raw, lo_raw):
        if not lo <= raw * sig.scale + sig.offset <= hi:
            return raw
    raise FaultSpecError.of(spec, f"{spec.target}'s range [{lo:g}, {hi:g}] covers its whole "
                                  f"{sig.length}-bit field; give value=")
