"""The paper's reward, Eq. 8, for one environment step.

    R = 1 / (|P_L - R_A|^2 + |P_R - R_L|^2) + 1    if both arms pressed a key in this step
        1 / |P_L - R_A|^2                          else if the left arm did
        1 / |P_R - R_L|^2                          else if the right arm did
        0                                          otherwise

P is the fingertip where the key registered, R the true centre of the arm's reference key ('A' for the
left, 'L' for the right), distances in the keyboard plane in centimetres: a press 1 cm off earns 1, the
same as the "+1" for pressing with both arms at once. The paper gives a term with a zero denominator
its "maximum predefined reward value"; typist predefines it as the term's value at 1 mm per arm
(100 for one arm, 51 for both) and clamps every distance below 1 mm to 1 mm, so the reward is
continuous and bounded instead of exploding near zero.

`together` is the "+1" (the paper's value by default). It makes pressing at once a local optimum far
from the keys: from 37 mm off, pressing both arms now earns 1.04, more than any of the first 11 steps
towards the keys is worth (benchmarks/eq8_valley.py). The training configs' `together_bonus` changes
it for experiments (without it the agents still do not learn the walk: models/eq7/README.md).

`progress` is a remedy of typist's for that valley, off by default: a reward for each centimetre a
fingertip truly closes on its key in a step (and a charge for each it moves away), so that every step
towards the keys is worth more than pressing where it starts. It is a potential -c * distance that
stops counting when the arm presses, so, unlike potential-based shaping (Ng et al. 1999), it does
change which policy is best: walking before pressing pays the distance walked.
"""
from __future__ import annotations

UNIT_M = 0.01                    # distances in cm
MIN_DISTANCE = 0.1               # cm: 1 mm
MAX_ONE_ARM = 1 / MIN_DISTANCE ** 2
TOGETHER = 1.0                   # the paper's bonus for pressing with both arms in one step
MAX_BOTH_ARMS = 1 / (2 * MIN_DISTANCE ** 2) + TOGETHER


def eq8(left_cm: float | None, right_cm: float | None, together: float = TOGETHER,
        min_cm: float = MIN_DISTANCE, per_arm: bool = False) -> float:
    """Eq. 8 from each arm's press distance this step (cm), None for an arm that pressed no key.
    `min_cm`: where the clamp starts (typist's 1 mm; an experiment's setting: below it every press
    earns the same, so a policy starting within 1 mm has nothing to gain from a finer press).
    `per_arm` (an experiment's setting): two presses in one step earn each arm's own term (plus
    `together`), as two presses apart would; Eq. 8's 1 / (dl^2 + dr^2) pays less than either alone."""
    dl = None if left_cm is None else max(float(left_cm), min_cm)
    dr = None if right_cm is None else max(float(right_cm), min_cm)
    if dl is not None and dr is not None:
        if per_arm:
            return 1.0 / (dl * dl) + 1.0 / (dr * dr) + together
        return 1.0 / (dl * dl + dr * dr) + together
    if dl is not None:
        return 1.0 / (dl * dl)
    if dr is not None:
        return 1.0 / (dr * dr)
    return 0.0


def progress(before_cm: dict[str, float], after_cm: dict[str, float], per_cm: float) -> float:
    """The progress reward for one step: `per_cm` times the distance (cm) each arm's fingertip closed on
    its key, over the arms in `before_cm` (those that had not pressed yet)."""
    return per_cm * sum(before_cm[arm] - after_cm[arm] for arm in before_cm)
