"""One colour per policy in every chart (training curves, bench bars), so figures read alike."""
from __future__ import annotations

from itertools import cycle

POLICY_COLOURS = {"hddpg": "tab:red", "ddpg": "tab:blue", "dql": "tab:green", "fovea": "tab:orange",
                  "scripted": "tab:grey"}
SPARE_COLOURS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def colours_for(names) -> dict[str, str]:
    """The named policies keep their colours; any other (a variant such as 'scripted -camera') takes
    the next spare one, in order, round again after the last (a folder of many training logs)."""
    spare = cycle(SPARE_COLOURS)
    return {n: POLICY_COLOURS.get(n) or next(spare) for n in names}
