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
