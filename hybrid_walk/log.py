"""Run logs: what a closed-loop run computed, saved to and loaded from one ``.npz`` file.

The keys and units are documented in README.md ("Log format"). ``t`` and ``q`` (one row per
sample, Pinocchio's configuration order, free flyer first) let outside tools read a walk.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Per-sample keys, with the shape of one sample.
SAMPLE_KEYS: dict[str, tuple[int, ...]] = {
    "t": (),
    "q": (19,),
    "v": (18,),
    "tau": (12,),
    "trunk_ref": (3,),
    "trunk_ref_vel": (3,),
    "trunk_ref_rpy": (3,),
    "corner_force": (8, 3),
    "corner_contact": (8,),
    "phase": (),
    "qp_status": (),
    "qp_solve_time": (),
    "swing_gravity": (3,),
    "sole_pos": (2, 3),
    "saturated": (12,),
}

#: Keys added after the first logs were written: filled with zeros when an older log lacks
#: them (``saturated``: no clipping was recorded).
LATER_KEYS: dict[str, type] = {"saturated": int}


@dataclass
class RunLog:
    """Samples of a run (appended one at a time) and its metadata."""

    joint_names: list[str]
    meta: dict[str, Any] = field(default_factory=dict)
    _rows: dict[str, list[np.ndarray]] = field(default_factory=dict, repr=False)
    _arrays: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def append(self, **sample: Any) -> None:
        """Add one sample; every key of :data:`SAMPLE_KEYS` must be given."""
        missing = SAMPLE_KEYS.keys() - sample.keys()
        if missing:
            raise KeyError(f"log sample misses {sorted(missing)}")
        for key in SAMPLE_KEYS:
            self._rows.setdefault(key, []).append(np.array(sample[key], copy=True))
        self._arrays.clear()

    def __len__(self) -> int:
        return len(self._rows.get("t", ()))

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in SAMPLE_KEYS:
            raise KeyError(f"no log key '{key}'; keys: {', '.join(SAMPLE_KEYS)}")
        if key not in self._arrays:
            rows = self._rows.get(key, [])
            shape = (0, *SAMPLE_KEYS[key])
            self._arrays[key] = np.stack(rows) if rows else np.zeros(shape)
        return self._arrays[key]

    def save(self, path: str | Path) -> Path:
        """Write the log to ``path`` (.npz); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {key: self[key] for key in SAMPLE_KEYS}
        np.savez_compressed(
            path,
            **arrays,
            joint_names=np.array(self.joint_names),
            meta=np.array(json.dumps(self.meta, default=_jsonable)),
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"log not found: {path}")
        with np.load(path, allow_pickle=False) as data:
            missing = (SAMPLE_KEYS.keys() | {"joint_names", "meta"}) - set(data.files)
            missing -= LATER_KEYS.keys()
            if missing:
                raise ValueError(f"{path} is not a hybrid-walk log: no {sorted(missing)}")
            log = cls([str(n) for n in data["joint_names"]], json.loads(str(data["meta"])))
            n = len(data["t"])
            log._rows = {
                key: list(data[key])
                if key in data.files
                else list(np.zeros((n, *SAMPLE_KEYS[key]), LATER_KEYS[key]))
                for key in SAMPLE_KEYS
            }
        return log


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return str(x)
