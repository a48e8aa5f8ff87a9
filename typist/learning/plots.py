"""Training curves like the paper's Fig. 7, from the CSV logs that training writes beside each model.

Fig. 7a: accumulated reward per episode, every algorithm whose log is present on one plot; Fig. 7b:
average press error per episode. Raw values are faint, a moving average over `window` episodes on top.
The training episodes explore (noise, epsilon, the fovea student's teacher), so a third plot shows the
held-out evaluations of the greedy policies (success on the same 56 scenes for every agent).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..colours import colours_for
from .train import read_log

PAPER_ALGOS = ("hddpg", "ddpg", "dql")


def _moving(values: np.ndarray, window: int) -> np.ndarray:
    out = np.full(len(values), np.nan)
    ok = ~np.isnan(values)
    for i in range(len(values)):
        lo = max(0, i - window + 1)
        seg = values[lo:i + 1][ok[lo:i + 1]]
        if len(seg):
            out[i] = seg.mean()
    return out


def _logs(folder: Path) -> dict[str, list[dict]]:
    found = {}
    for csv_path in sorted(folder.glob("*.csv")):
        name = csv_path.stem
        # a training log: its model beside it, or its evaluations (a run stopped before it saved one)
        if name.endswith(".eval") or not (csv_path.with_suffix(".pt").exists()
                                          or csv_path.with_suffix(".eval.csv").exists()):
            continue
        rows = read_log(csv_path)
        if rows and "reward" in rows[0]:
            found[name] = rows
    order = [a for a in PAPER_ALGOS if a in found] + sorted(set(found) - set(PAPER_ALGOS))
    return {a: found[a] for a in order}


def plot_training(folder: Path, window: int = 100, prefix: str = "") -> list[Path]:
    """Writes training_reward.png (Fig. 7a), training_error.png (Fig. 7b) and training_heldout.png into
    `folder`, each name after `prefix`; every training log in the folder is drawn."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    logs = _logs(Path(folder))
    if not logs:
        return []
    colours = colours_for(logs)
    written = []
    for column, ylabel, name, title in (
            ("reward", "accumulated reward per episode (Eq. 8)", prefix + "training_reward.png", "Fig. 7a: reward"),
            ("mean_error_mm", "average press error (mm)", prefix + "training_error.png", "Fig. 7b: press error")):
        fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
        top = 25.0
        for algo, rows in logs.items():
            ep = np.array([int(r["episode"]) for r in rows])
            val = np.array([float(r[column]) if r[column] not in ("", None) else np.nan for r in rows])
            colour = colours[algo]
            mean = _moving(val, window)
            ax.plot(ep, val, color=colour, alpha=0.12, linewidth=0.6)
            ax.plot(ep, mean, color=colour, linewidth=1.8, label=f"{algo} ({window}-episode mean)")
            if not np.isnan(mean).all():
                top = max(top, 1.15 * float(np.nanmax(mean)))
        ax.set_xlabel("episode")
        ax.set_ylabel(ylabel)
        if column == "mean_error_mm":      # the misses' raw values off the top; every mean on the chart
            ax.set_ylim(0, top)
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = Path(folder) / name
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    for algo in logs:
        ev_path = Path(folder) / f"{algo}.eval.csv"
        if ev_path.exists():
            rows = read_log(ev_path)
            ax.plot([int(r["episode"]) for r in rows], [100 * float(r["success_rate"]) for r in rows], "o-",
                    color=colours[algo], label=algo)
    ax.axhline(96.14, color="grey", linestyle="--", linewidth=1, label="paper: HDDPG 96.14%")
    ax.set_xlabel("episode")
    ax.set_ylabel("held-out success (%), greedy policy")
    ax.set_ylim(-2, 102)
    ax.set_title("held-out evaluations (56 scenes, randomised looks)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = Path(folder) / (prefix + "training_heldout.png")
    fig.savefig(path)
    plt.close(fig)
    written.append(path)
    return written
