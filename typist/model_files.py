"""Trained weights on disk: one format for every model typist ships.

A model file is a plain dict saved by `torch.save` and read back with `torch.load(weights_only=True)`:
{"kind": str, "config": {str: int | float | str}, "state_dict": {...}, "meta": {...}}. Nothing in it is
executable, so a model file from anywhere is safe to load. (torch is imported only when a model is
read or written: every CLI command imports this module for its error type.)
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

MODELS_DIR = Path(__file__).resolve().parents[1] / "models"


class ModelFileError(RuntimeError):
    """A model file is missing, unreadable or of another kind."""


def model_path(name: str) -> Path:
    return MODELS_DIR / name


def save_model(path: str | Path, kind: str, config: dict, module: torch.nn.Module, meta: dict | None = None) -> None:
    import torch

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().clone() for k, v in module.state_dict().items()}
    torch.save({"kind": kind, "config": dict(config), "state_dict": state, "meta": dict(meta or {})}, path)


def load_model(path: str | Path, kind: str, how_to_get: str) -> dict:
    """The saved dict of a model of `kind`; `how_to_get` (a command) goes into the error message."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} not found; {how_to_get}")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means the same thing here
        raise ModelFileError(f"model file {path} is not a typist model ({type(exc).__name__}); {how_to_get}") from None
    if not isinstance(data, dict) or data.get("kind") != kind or "state_dict" not in data:
        raise ModelFileError(f"model file {path} is not a {kind} model; {how_to_get}")
    return data


class SavedNet:
    """A trained network wrapped for use, loaded from and saved to a model file. Subclasses name the
    file kind, the nn.Module class (which keeps its constructor arguments in `.config`), the default
    file in models/ and the command that makes one."""
    kind: str
    net_class: type
    default_file: str
    how_to_get: str

    def __init__(self, net: torch.nn.Module, meta: dict | None = None):
        self.net = net.eval()
        self.meta = meta or {}

    @classmethod
    def load(cls, path: str | Path | None = None):
        data = load_model(path or model_path(cls.default_file), cls.kind, cls.how_to_get)
        net = cls.net_class(**data["config"])
        net.load_state_dict(data["state_dict"])
        return cls(cls.for_inference(net.eval()), data["meta"])

    @staticmethod
    def for_inference(net: torch.nn.Module) -> torch.nn.Module:
        """A loaded network made ready for inference only (subclasses may fold layers)."""
        return net

    def save(self, path: str | Path, meta: dict) -> None:
        if getattr(self.net, "inference_only", False):
            raise RuntimeError("this network was folded for inference; save the trained one")
        save_model(path, self.kind, self.net.config, self.net, meta)
