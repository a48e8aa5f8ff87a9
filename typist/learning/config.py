"""Training configurations: one yaml per algorithm in learning/configs/, the paper's values as defaults.

`load_config("hddpg")` reads configs/hddpg.yaml; a user's yaml (`--config FILE`) may set any of its keys
and no others, so a typo is an error rather than a silently ignored setting.
"""
from __future__ import annotations

from pathlib import Path

import yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ALGOS = tuple(sorted(p.stem for p in CONFIG_DIR.glob("*.yaml")))


class ConfigError(ValueError):
    """An unknown algorithm or a bad configuration file."""


def load_config(algo: str, override: str | Path | None = None) -> dict:
    path = CONFIG_DIR / f"{algo}.yaml"
    if not path.is_file():
        raise ConfigError(f"unknown algorithm '{algo}'; choose from {', '.join(ALGOS)}")
    cfg = yaml.safe_load(path.read_text())
    if override is not None:
        try:
            extra = yaml.safe_load(Path(override).read_text()) or {}
        except (OSError, UnicodeDecodeError) as e:
            raise ConfigError(f"cannot read config {override}: {e}") from None
        except yaml.YAMLError as e:
            raise ConfigError(f"cannot read config {override}: {_one_line(e)}") from None
        if not isinstance(extra, dict):
            raise ConfigError(f"config {override} must be a mapping of settings")
        unknown = sorted(set(extra) - set(cfg))
        if unknown:
            raise ConfigError(f"config {override}: unknown setting(s) {', '.join(unknown)} for {algo}")
        cfg.update(extra)
    cfg["algo"] = algo
    return cfg


def _one_line(e: yaml.YAMLError) -> str:
    """PyYAML's message spans lines (the text quoted, a caret under it); an error is one line."""
    mark = getattr(e, "problem_mark", None)
    problem = getattr(e, "problem", None) or str(e).splitlines()[0]
    return f"line {mark.line + 1}, column {mark.column + 1}: {problem}" if mark else " ".join(str(e).split())
