"""Reading a replay back: the one decoder of ``replay.npz``'s team-map changes.

:class:`des_swarm.sim.replay.ReplayRecorder` writes the team map as the cells
that changed at each sample (``offsets``, ``index``, ``value``; the format is
in its module docstring). Everything that reads a replay (``des-swarm
animate``, tests, notebooks) decodes it here: :func:`maps` in order,
:func:`team_map` at one sample, :class:`MapCursor` by time.
:func:`changes` turns a list of full maps (e.g. a run's snapshots, when it
kept no replay) into the same format.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from ..sim.replay import KEYS, MODES

__all__ = ["KEYS", "MODES", "MapCursor", "changes", "load", "maps", "team_map"]


def load(path: str | Path) -> dict[str, np.ndarray]:
    """Read a ``replay.npz``.

    Raises:
        ValueError: The file lacks one of the arrays of the format.
    """
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    missing = [k for k in KEYS if k not in data]
    if missing:
        raise ValueError(f"{path} is not a replay: it lacks {', '.join(missing)}")
    return data


def changes(frames: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(offsets, index, value)`` of a sequence of full maps, from an empty (all 0) map."""
    prev = np.zeros(frames[0].size if len(frames) else 0, dtype=np.int8)
    index, value, offsets = [], [], [0]
    for m in frames:
        flat = m.ravel()
        changed = np.flatnonzero(flat != prev)
        index.append(changed)
        value.append(flat[changed])
        offsets.append(offsets[-1] + len(changed))
        prev = flat
    return (
        np.array(offsets, dtype=np.int64),
        np.concatenate(index).astype(np.int32) if index else np.zeros(0, np.int32),
        np.concatenate(value).astype(np.int8) if value else np.zeros(0, np.int8),
    )


class MapCursor:
    """The team map as its change frames are applied in time order.

    Args:
        times: Time of each frame (s), non-decreasing.
        shape: The map's shape.
        offsets, index, value: The changes (:func:`changes`, or a replay's arrays).
    """

    def __init__(
        self,
        times: np.ndarray,
        shape: tuple[int, ...],
        offsets: np.ndarray,
        index: np.ndarray,
        value: np.ndarray,
    ):
        self.times = np.asarray(times, dtype=float)
        self.shape = tuple(int(s) for s in shape)
        self.offsets, self.index, self.value = offsets, index, value
        self.k = 0
        self.flat = np.zeros(int(np.prod(self.shape)), dtype=np.int8)

    @classmethod
    def of(cls, replay: dict[str, np.ndarray]) -> MapCursor:
        """A cursor over a replay's arrays."""
        return cls(
            replay["t"], replay["shape"], replay["offsets"], replay["index"], replay["value"]
        )

    def step(self) -> None:
        """Apply the next frame."""
        a, b = self.offsets[self.k], self.offsets[self.k + 1]
        self.flat[self.index[a:b]] = self.value[a:b]
        self.k += 1

    def advance(self, t: float) -> bool:
        """Apply every frame at or before ``t``; whether the map changed."""
        changed = False
        while self.k < len(self.times) and self.times[self.k] <= t + 1e-9:
            changed |= bool(self.offsets[self.k + 1] > self.offsets[self.k])
            self.step()
        return changed

    @property
    def map(self) -> np.ndarray:
        """The map after the frames applied so far (a view: copy to keep)."""
        return self.flat.reshape(self.shape)


def maps(replay: dict[str, np.ndarray]) -> Iterator[np.ndarray]:
    """The team map after each sample, in order (one array, updated in place: copy to keep)."""
    cursor = MapCursor.of(replay)
    for _ in range(len(cursor.offsets) - 1):
        cursor.step()
        yield cursor.map


def team_map(replay: dict[str, np.ndarray], upto: int | None = None) -> np.ndarray:
    """The team map after sample ``upto`` (default: the last one), rebuilt from the changes."""
    upto = len(replay["t"]) - 1 if upto is None else upto
    m = np.zeros(int(np.prod(replay["shape"])), dtype=np.int8)
    stop = int(replay["offsets"][upto + 1])
    index, value = replay["index"][:stop], replay["value"][:stop]
    # A cell may change more than once: keep its last change (numpy does not promise
    # which of repeated indices wins an assignment).
    cells, first_from_end = np.unique(index[::-1], return_index=True)
    m[cells] = value[stop - 1 - first_from_end]
    return m.reshape(tuple(int(s) for s in replay["shape"]))
