"""A dry run (`--dry-run-mm N`): every motion of calibration with the fingertips never lower than N mm
over the key tops, for a first run on hardware. The driver holds the floor (`Driver.floor_z`: targets
below it are lifted onto it, a press's stroke ends at it); this watch says how low the fingertips went,
by the encoders' forward kinematics, and whether any key registered anyway (the keyboard standing
higher than the robot believes): the rehearsal's outcome, in one line."""
from __future__ import annotations

from dataclasses import dataclass, field

from .drivers.base import Driver
from .keyboard import Keyboard
from .robot_model import ARMS


def key_tops_z(driver: Driver, keyboard: Keyboard) -> float:
    """Where the robot believes the key tops are (base frame, m): the table it measured, the layout's height."""
    return keyboard.key_tops_z(driver.table_z)


def floor_z(driver: Driver, keyboard: Keyboard, mm: float) -> float:
    """The dry-run floor (base frame, m): `mm` over the key tops."""
    return key_tops_z(driver, keyboard) + mm / 1000


@dataclass
class DryRunWatch:
    """Attached to a driver for the whole job: the lowest pressing point of either finger above the
    believed key tops, every control tick from the first at which both were over the floor (the real
    robot starts with its arms hanging along its body, beside the table and below its top)."""
    driver: Driver
    keyboard: Keyboard
    floor_mm: float
    lowest_mm: float | None = None      # none yet: no tick with both fingertips over the floor
    _from: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        self._from = len(self.driver.key_log)
        self.driver.add_tick_hook(self._tick)

    def _tick(self, driver: Driver) -> None:
        tips = driver.tip_positions(pressing=True)
        tops = key_tops_z(driver, self.keyboard)
        over = min((tips[arm][2] - tops) * 1000 for arm in ARMS)
        if self.lowest_mm is not None:
            self.lowest_mm = min(self.lowest_mm, over)
        elif over >= self.floor_mm - 0.1:
            self.lowest_mm = over

    def registered(self) -> list[str]:
        """The keys that went down during the dry run (none, if the floor held)."""
        return list(dict.fromkeys(ev.name for ev in self.driver.key_log[self._from:] if ev.down))

    @property
    def held(self) -> bool:
        return not self.registered()

    def payload(self) -> dict:
        return {"floor_mm": self.floor_mm, "lowest_mm": None if self.lowest_mm is None else round(self.lowest_mm, 1),
                "registered": self.registered()}

    def line(self) -> str:
        lowest = "" if self.lowest_mm is None else f" (lowest {self.lowest_mm:.1f} mm)"
        if self.held:
            return (f"dry run: the fingertips stayed at least {self.floor_mm:g} mm over the key tops{lowest} "
                    "and no key registered; nothing was pressed, so no key frame was made")
        keys = ", ".join(repr(k) for k in self.registered())
        return (f"dry run: {keys} registered although the fingertips stayed {self.floor_mm:g} mm over the key "
                f"tops{lowest}: the keyboard stands higher than the robot believes (check the table's height "
                "in robots/thormang3/robot.yaml)")
