import pytest

from typist.learning.reward import MAX_BOTH_ARMS, MAX_ONE_ARM, eq8


def test_no_press_earns_nothing():
    assert eq8(None, None) == 0.0


def test_one_arm_is_inverse_square_distance_in_cm():
    assert eq8(0.5, None) == pytest.approx(4.0)         # 5 mm off
    assert eq8(None, 2.0) == pytest.approx(0.25)        # 2 cm off
    assert eq8(1.0, None) == pytest.approx(1.0)


def test_both_arms_share_one_term_plus_one():
    assert eq8(0.5, 0.5) == pytest.approx(1 / 0.5 + 1)
    assert eq8(1.0, 2.0) == pytest.approx(1 / 5 + 1)


def test_closer_is_better():
    assert eq8(0.2, None) > eq8(0.3, None) > eq8(1.0, None)
    assert eq8(0.2, 0.2) > eq8(0.3, 0.2)


def test_zero_distance_takes_the_predefined_maximum():
    assert eq8(0.0, None) == MAX_ONE_ARM == eq8(None, 0.0)
    assert eq8(0.0, 0.0) == MAX_BOTH_ARMS
    # ... and the reward is continuous into it (every distance below 1 mm counts as 1 mm).
    assert eq8(0.1, None) == MAX_ONE_ARM
    assert eq8(0.05, 0.0) == MAX_BOTH_ARMS
    assert eq8(0.11, None) < MAX_ONE_ARM


def test_the_both_arms_bonus_is_a_setting_whose_default_is_the_papers():
    assert eq8(1.0, 2.0, together=0.0) == pytest.approx(1 / 5)
    assert eq8(1.0, 2.0) == eq8(1.0, 2.0, together=1.0)
    assert eq8(1.0, None, together=0.0) == eq8(1.0, None)       # one arm: no bonus either way


def test_the_progress_reward_pays_the_distance_closed_by_the_arms_yet_to_press():
    from typist.learning.reward import progress
    assert progress({"left": 3.0, "right": 2.0}, {"left": 2.8, "right": 2.2}, per_cm=2.5) == pytest.approx(0.0)
    assert progress({"left": 3.0}, {"left": 2.8, "right": 9.0}, per_cm=2.5) == pytest.approx(0.5)  # right pressed
    assert progress({"left": 1.0}, {"left": 1.2}, per_cm=1.0) == pytest.approx(-0.2)       # moving away costs


def test_with_the_progress_reward_no_step_towards_the_keys_is_worth_less_than_pressing_now():
    """Eq. 8 alone: from 37 mm, walking at the keys is worth less than pressing at once for 12 steps
    (the valley, benchmarks/eq8_valley.py); the progress reward makes each step worth more than the last."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from eq8_valley import valley, walk_values
    assert valley(37.0, 0.98) == (True, 13)
    assert valley(37.0, 0.98, progress_per_cm=2.5) == (False, 1)
    v = walk_values(37.0, 0.98, progress_per_cm=2.5)
    assert (v[1:19] > v[:18]).all() and v.argmax() == 18        # walked to the key, then pressed


def test_a_finer_clamp_tells_presses_under_1_mm_apart_and_the_default_does_not():
    # typist's clamp: 0.3 mm and 0.9 mm earn the same, the most there is.
    assert eq8(0.03, 0.09) == eq8(0.09, 0.09) == MAX_BOTH_ARMS
    # An experiment's clamp at 0.2 mm (configs/hddpg-fine.yaml): closer earns more, down to 0.2 mm.
    fine = dict(min_cm=0.02)
    assert eq8(0.03, 0.09, **fine) > eq8(0.09, 0.09, **fine) > eq8(0.11, 0.11, **fine)
    assert eq8(0.01, None, **fine) == eq8(0.02, None, **fine) == pytest.approx(1 / 0.02 ** 2)
    assert eq8(0.5, None, **fine) == eq8(0.5, None)         # above both clamps: Eq. 8 itself


def test_per_arm_pays_two_presses_together_what_they_earn_apart():
    assert eq8(0.3, 0.4, per_arm=True) == pytest.approx(1 / 0.09 + 1 / 0.16 + 1)
    assert eq8(0.3, 0.4) < eq8(0.3, None) + eq8(None, 0.4)      # Eq. 8 itself pays pressing apart more
    assert eq8(0.3, None, per_arm=True) == eq8(0.3, None)
