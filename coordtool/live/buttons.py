"""SpaceMouse buttons: their pressed states, and which of them block the base or the arm."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from coordtool.errors import BadConfigError
from coordtool.live.protocol import ButtonEvent

__all__ = ["BlockButtons", "ButtonMode", "ButtonSettings"]

_MAX_BUTTONS = 64


class ButtonMode(StrEnum):
    """How a blocking button acts."""

    TOGGLE = "toggle"  # each press starts or stops the blocking
    HOLD = "hold"  # blocked while the button is held


@dataclass(frozen=True, slots=True)
class ButtonSettings:
    """Which buttons block what.

    Attributes:
        block_base: button number that blocks the base (an obstacle, Sec. IV); -1 = none.
        block_arm: button number that blocks the arm; -1 = none.
        mode: "toggle" or "hold".
    """

    block_base: int = 0
    block_arm: int = 1
    mode: str = ButtonMode.TOGGLE.value

    def __post_init__(self) -> None:
        for name in ("block_base", "block_arm"):
            value = getattr(self, name)
            if not -1 <= value < _MAX_BUTTONS:
                raise BadConfigError(
                    f"buttons.{name} = {value}: expected a button number 0..{_MAX_BUTTONS - 1}"
                    " or -1 for none"
                )
        if self.block_base >= 0 and self.block_base == self.block_arm:
            raise BadConfigError(f"buttons: block_base and block_arm are both {self.block_arm}")
        if self.mode not in tuple(ButtonMode):
            raise BadConfigError(
                f"buttons.mode = {self.mode!r}: expected one of "
                f"{', '.join(m.value for m in ButtonMode)}"
            )


class BlockButtons:
    """Pressed states of every button seen, and the blocking they command."""

    def __init__(self, settings: ButtonSettings) -> None:
        self.settings = settings
        self._mode = ButtonMode(settings.mode)
        self.pressed: list[int] = [0, 0]  # a SpaceMouse has two buttons at least
        self.blocked_base = False
        self.blocked_arm = False

    def button(self, event: ButtonEvent) -> None:
        """Take a press or release."""
        b = event.button
        if not 0 <= b < _MAX_BUTTONS:
            return  # not a button any device has; keep the Joy message small
        if b >= len(self.pressed):
            self.pressed.extend([0] * (b + 1 - len(self.pressed)))
        was = bool(self.pressed[b])
        self.pressed[b] = int(event.pressed)
        s = self.settings
        if b == s.block_base:
            self.blocked_base = self._next(self.blocked_base, was, event.pressed)
        elif b == s.block_arm:
            self.blocked_arm = self._next(self.blocked_arm, was, event.pressed)

    def _next(self, blocked: bool, was: bool, pressed: bool) -> bool:
        if self._mode is ButtonMode.HOLD:
            return pressed
        return not blocked if pressed and not was else blocked
