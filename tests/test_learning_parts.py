"""The environment's parts that need no simulator: actions for DQL, the ROI mask, model files."""
import numpy as np
import pytest
import torch

from typist.learning.wrappers import ARM_MOVES, discrete_to_box
from typist.model_files import MODELS_DIR, ModelFileError, load_model
from typist.perception.roi import apply_roi, resize_mask, roi_mask


def test_discretisation_covers_every_pair_of_arm_moves_once():
    vectors = {tuple(discrete_to_box(i)) for i in range(36)}
    assert len(vectors) == 36 == len(ARM_MOVES) ** 2
    for v in vectors:
        assert all(x in (-1, 0, 1) for x in v[0:2] + v[3:5]) and v[2] in (0, 1) and v[5] in (0, 1)
        left_moves = sum(abs(x) for x in v[0:3])
        right_moves = sum(abs(x) for x in v[3:6])
        assert left_moves <= 1 and right_moves <= 1          # one move or a press per arm, or stay


def test_discretisation_index_layout():
    assert discrete_to_box(0).tolist() == [0, 0, 0, 0, 0, 0]
    assert discrete_to_box(6 * 5 + 5).tolist() == [0, 0, 1, 0, 0, 1]           # both press
    assert discrete_to_box(6 * 2 + 4).tolist() == [1, 0, 0, 0, 1, 0]           # left +x, right +y
    with pytest.raises(ValueError):
        discrete_to_box(36)


def test_full_force_makes_each_press_a_decision_at_its_threshold():
    from typist.learning.actions import full_force
    action = np.array([0.3, -0.2, 0.7, 1.0, 0.0, 0.45], np.float32)
    assert full_force(action).tolist() == pytest.approx([0.3, -0.2, 1.0, 1.0, 0.0, 0.0])
    assert full_force(action, 0.8)[2::3].tolist() == [0.0, 0.0]       # moves untouched, presses not made
    assert full_force(action, 0.4)[2::3].tolist() == [1.0, 1.0]


def test_roi_mask_is_binary_and_covers_the_boxes():
    mask = roi_mask([np.array([10.2, 20.0, 30.0, 40.7]), np.array([100, 0, 200, 10])], (80, 136))
    assert mask.dtype == np.uint8 and set(np.unique(mask)) == {0, 1}
    assert mask[20:41, 10:30].all() and mask[0:10, 100:136].all()
    assert mask.sum() == 21 * 20 + 10 * 36
    small = resize_mask(mask, (40, 68))
    assert small.shape == (40, 68) and set(np.unique(small)) == {0, 1}


def test_roi_zeroes_the_code_outside_the_boxes():
    code = np.full((40, 68), 0.7, np.float32)
    state = apply_roi(code, [np.array([0, 0, 68, 40])], (80, 136))     # the top-left quarter of the frame
    assert state.shape == (40, 68)
    assert np.allclose(state[:20, :34], 0.7) and not state[20:, :].any() and not state[:, 34:].any()
    assert not apply_roi(code, [], (80, 136)).any()


@pytest.mark.parametrize("name, kind", [("detector.pt", "typist-detector"), ("cae.pt", "typist-cae")])
def test_shipped_models_load_as_plain_weights(name, kind):
    data = torch.load(MODELS_DIR / name, map_location="cpu", weights_only=True)
    assert data["kind"] == kind and data["state_dict"] and "command" in data["meta"]
    assert load_model(MODELS_DIR / name, kind, "retrain")["kind"] == kind


def test_missing_or_corrupt_model_files_say_how_to_get_one(tmp_path):
    with pytest.raises(ModelFileError, match="not found; retrain"):
        load_model(tmp_path / "nothing.pt", "typist-cae", "retrain")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a model")
    with pytest.raises(ModelFileError, match="not a typist model"):
        load_model(bad, "typist-cae", "retrain")
    with pytest.raises(ModelFileError, match="not a typist-cae model"):
        load_model(MODELS_DIR / "detector.pt", "typist-cae", "retrain")


def test_training_curves_draw_runs_with_a_model_or_evaluations_and_skip_other_csvs(tmp_path):
    from typist.learning.plots import _logs, plot_training
    from typist.learning.train import LOG_FIELDS
    row = {"episode": 1, "seed": 1, "keyboard": "A", "reward": 1.04, "steps": 1, "success": False,
           "error_left_mm": 40.0, "error_right_mm": 38.0, "mean_error_mm": 39.0, "start_error_mm": 39.0,
           "noise": 0.3, "wall_s": 0.5}
    for name in ("saved", "stopped", "stray"):
        lines = [",".join(LOG_FIELDS)] + [",".join(str({**row, "episode": e}[k]) for k in LOG_FIELDS) for e in (1, 2)]
        (tmp_path / f"{name}.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "saved.pt").write_bytes(b"")                # a finished run: its model beside the log
    (tmp_path / "stopped.eval.csv").write_text("episode,success_rate\n2,0.0\n")    # a stopped one: evaluations
    assert list(_logs(tmp_path)) == ["saved", "stopped"]      # the stray CSV is no training log
    assert [p.name for p in plot_training(tmp_path, window=2)] == [
        "training_reward.png", "training_error.png", "training_heldout.png"]
    assert [p.name for p in plot_training(tmp_path, window=2, prefix="mine_")] == [
        "mine_training_reward.png", "mine_training_error.png", "mine_training_heldout.png"]


def test_every_policy_gets_a_colour_however_many_runs_a_folder_holds():
    """models/eq7 holds more training logs than there are spare colours (`typist train` ended in a
    StopIteration traceback drawing its curves there): the spare colours go round again."""
    from typist.colours import POLICY_COLOURS, SPARE_COLOURS, colours_for
    names = ["hddpg", *[f"run-{i}" for i in range(26)]]
    colours = colours_for(names)
    assert colours["hddpg"] == POLICY_COLOURS["hddpg"] and set(colours) == set(names)
    assert colours["run-0"] == colours[f"run-{len(SPARE_COLOURS)}"] == SPARE_COLOURS[0]
