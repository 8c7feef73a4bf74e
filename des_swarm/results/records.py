"""One list of columns for each record type, and the nullable dtypes of every DataFrame.

The columns come from the record dataclasses themselves
(:class:`des_swarm.comm.radio.MessageRecord`,
:class:`des_swarm.sim.agent.EventRecord`, :class:`des_swarm.sim.agent.TargetRecord`),
so a field added to a record reaches ``messages.csv``, the DataFrames and the
readers at once.
"""

from __future__ import annotations

import dataclasses
import numbers
import operator
from typing import Any

import numpy as np
import pandas as pd

from ..comm.radio import MessageRecord
from ..sim.agent import EventRecord, TargetRecord


def _columns(record: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(record))


MESSAGE_COLUMNS = _columns(MessageRecord)
"""messages.csv: one row per message (or packet) and addressed receiver."""
EVENT_COLUMNS = _columns(EventRecord)
"""events.csv: circumnavigation modes, recognitions, received shapes."""
TARGET_COLUMNS = _columns(TargetRecord)
"""targets.csv: one row per target choice."""
TRACK_COLUMNS = ("t", "agent", "x", "y")
"""tracks.csv: agent positions at every time-series sample."""
TEXT_COLUMNS = ("reason", "detail", "kind", "outcome", "status", "error", "level")
"""Text fields: an empty value is the empty string, never NA."""


def records_frame(records: list[Any], columns: tuple[str, ...]) -> pd.DataFrame:
    """A DataFrame of dataclass records, one row each, with nullable dtypes."""
    row = operator.attrgetter(*columns)  # the fields are scalars: no astuple (a deep copy)
    frame = pd.DataFrame.from_records([row(r) for r in records], columns=list(columns))
    return nullable(frame)


def nullable(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with pandas' nullable dtypes: ``Float64``, ``Int64``, ``boolean``.

    A value that is missing (a time never reached, a latency of a dropped
    message, an obstacle that is not one) is ``<NA>`` in a numeric column,
    never a reason for an ``object`` column. Columns of text stay as they are.
    """
    out = frame.copy()
    for col in out.columns:
        s = out[col]
        kind = s.dtype.kind
        if isinstance(s.dtype, pd.api.extensions.ExtensionDtype):
            continue
        if kind == "b":
            out[col] = s.astype("boolean")
        elif kind in "iu":
            out[col] = s.astype("Int64")
        elif kind == "f":
            out[col] = s.astype("Float64")
        elif kind == "O" and col not in TEXT_COLUMNS:
            out[col] = _object_column(s)
    return out


def _object_column(s: pd.Series) -> pd.Series:
    values = [v for v in s if not _missing(v)]
    if all(isinstance(v, bool | np.bool_) for v in values) and values:
        return s.astype("boolean")
    if all(isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_) for v in values):
        data = [None if _missing(v) else v for v in s]
        if values and all(isinstance(v, numbers.Integral) for v in values):
            return pd.Series(pd.array(data, dtype="Int64"), index=s.index, name=s.name)
        return pd.Series(pd.array(data, dtype="Float64"), index=s.index, name=s.name)
    return s


def _missing(v: Any) -> bool:
    return v is None or v is pd.NA or (isinstance(v, float) and np.isnan(v))


__all__ = [
    "EVENT_COLUMNS",
    "MESSAGE_COLUMNS",
    "TARGET_COLUMNS",
    "TRACK_COLUMNS",
    "nullable",
    "records_frame",
]
