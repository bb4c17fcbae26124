"""grasp-harness from Python: runs, sweeps, robot reports and regression checks of robot
grasps in Rapier physics, on the Rust library (no subprocess).

>>> import grasp_harness as gh
>>> r = gh.run("scenes/default.toml", trials=20, mode="kinematic", out="/tmp/gh-doc", force=True)
>>> r.summary["success_rate"], r.trials.outcome.value_counts()

Trials run on the library's threads with the GIL released; Ctrl-C stops a run within a
fraction of a second, leaves a folder ``run(..., resume=True)`` continues, and raises
``KeyboardInterrupt``. Bad input raises :class:`HarnessError` with the command line's
one-line message. The bytes written are those of the command line for the same arguments.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import pandas as pd

from . import _native
from ._native import HarnessError

__all__ = [
    "HarnessError",
    "Run",
    "Sweep",
    "run",
    "load",
    "sweep",
    "merge",
    "robot",
    "check",
    "OUTCOMES",
    "COLUMN_KINDS",
    "__version__",
]

__version__: str = _native.version()

PathLike = Union[str, "os.PathLike[str]"]

#: Every outcome, in SPEC order: the categories of ``Run.trials.outcome``.
OUTCOMES: List[str] = list(_native.outcomes())

#: How each column of ``trials.csv`` is typed in ``Run.trials``: ``int`` (never empty),
#: ``Int64`` (an integer, empty where it was not measured), ``boolean`` (nullable),
#: ``float`` (SI units; NaN where not measured), ``category``, ``string``.
COLUMN_KINDS: Dict[str, str] = {
    "trial": "int", "seed": "int",
    "cyl_x": "float", "cyl_y": "float", "cyl_z": "float",
    "axis_x": "float", "axis_y": "float", "axis_z": "float",
    "radius": "float", "height": "float", "mass": "float",
    "candidate": "int", "candidate_kind": "category",
    "theta": "float", "standoff": "float",
    "candidates_tried": "int", "reject_ik": "int", "reject_limits": "int",
    "reject_table": "int", "reject_cylinder": "int", "reject_self": "int",
    "ik_iterations": "Int64", "ik_pos_err": "float", "ik_rot_err": "float",
    "reach_err": "float", "cyl_shift_before_close": "float", "cyl_tilt_before_close": "float",
    "contacts_after_close": "Int64", "contacts_after_hold": "Int64", "lift_dz": "float",
    "outcome": "category", "sim_steps": "Int64", "reach_rot_err": "float",
    "finger_gap_after_hold": "float", "unstable_reason": "string",
    "robust_slip_mm": "float", "robust_held": "boolean", "robust_max_accel": "float",
    "pad1_force": "float", "pad2_force": "float",
    "pad1_force_min": "float", "pad2_force_min": "float",
    "robust_creep_mm": "float", "robust_accel_dev": "float", "robust_not_done": "Int64",
    "culprit": "string", "culprit_step": "Int64", "rejected_by": "string",
}  # fmt: skip

_CATEGORIES: Dict[str, List[str]] = {
    "outcome": OUTCOMES,
    "candidate_kind": ["primary", "angle", "radius", "none"],
}

_READ_DTYPES: Dict[str, str] = {
    "int": "int64",
    "Int64": "Int64",
    "boolean": "boolean",
    "float": "float64",
    "category": "string",
    "string": "string",
}

Progress = Callable[[int, int], None]


def _trials_frame(csv_bytes: bytes) -> pd.DataFrame:
    """The verified bytes of ``trials.csv`` as a DataFrame with the dtypes of COLUMN_KINDS."""
    dtypes = {c: _READ_DTYPES[k] for c, k in COLUMN_KINDS.items()}
    df = pd.read_csv(
        io.BytesIO(csv_bytes), dtype=dtypes, keep_default_na=False, na_values={
            c: [""] for c, k in COLUMN_KINDS.items() if k != "string" and k != "category"
        }, true_values=["true"], false_values=["false"],
    )
    for c, cats in _CATEGORIES.items():
        df[c] = pd.Categorical(df[c].astype(str), categories=cats)
    for c, k in COLUMN_KINDS.items():
        if k == "string":
            df[c] = df[c].replace("", pd.NA)
    return df


@dataclass
class Run:
    """A run folder, verified as ``--resume`` verifies it.

    ``trials``: ``trials.csv`` as a DataFrame (integer counts, nullable booleans, a
    categorical ``outcome`` with every outcome as a category, floats in SI units);
    ``summary``: ``summary.json`` with the counts recounted from the verified rows (success
    rate, ``wilson95``, outcomes, rejections, ``complete``); ``settings``: ``run.json``;
    ``folder``: where it is.
    """

    folder: Path
    summary: Dict[str, Any]
    settings: Dict[str, Any]
    trials: pd.DataFrame = field(repr=False)

    @property
    def success_rate(self) -> float:
        """Successes / trials."""
        return float(self.summary["success_rate"])

    @property
    def wilson95(self) -> List[float]:
        """The Wilson 95 % interval of the success rate, [low, high]."""
        return [float(x) for x in self.summary["wilson95"]]

    def to_polars(self) -> Any:
        """``trials`` as a polars DataFrame (needs polars and pyarrow): Int64/UInt ints,
        Boolean, Categorical ``outcome``, Float64, String."""
        import polars as pl

        return pl.from_pandas(self.trials)


@dataclass
class Sweep:
    """A finished sweep: ``table`` is ``sweep.csv`` (one row per value), ``runs`` each
    value's :class:`Run` in the same order, ``folder`` the sweep folder."""

    folder: Path
    table: pd.DataFrame
    runs: List[Run] = field(repr=False)

    def trials(self) -> pd.DataFrame:
        """Every value's trials in one DataFrame, with a ``value`` column (the table's)."""
        frames = [r.trials.assign(value=i) for i, r in zip(self.table["value"], self.runs)]
        return pd.concat(frames, ignore_index=True)


def _sets(set: Optional[Mapping[str, Any]]) -> List[str]:
    """``{"physics.grip_force": 10}`` as ``--set`` arguments."""
    return [f"{k}={_value(v)}" for k, v in (set or {}).items()]


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) if not isinstance(x, str) else json.dumps(x) for x in v) + "]"
    return repr(v) if isinstance(v, float) else str(v)


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _int(name: str, v: Any, minimum: int = 0) -> int:
    """An integer argument, refused with the command line's kind of message."""
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise HarnessError(f"{name}: `{v}`: expected an integer >= {minimum}")
    return v


class _Bar:
    """A tqdm bar, made at the first progress report, when tqdm is installed and
    ``enabled``; else nothing."""

    def __init__(self, enabled: bool, desc: str) -> None:
        self.bar: Any = None
        self.tqdm: Any = None
        self.desc = desc
        self.value = 0
        self.last = -1
        if enabled:
            try:
                from tqdm.auto import tqdm  # type: ignore[import-untyped, unused-ignore]
            except ImportError:
                return
            self.tqdm = tqdm

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = self.tqdm(total=total, desc=self.desc, unit="trial")
        if done < self.last:  # a sweep's next value
            self.value += 1
            self.bar.set_description(f"{self.desc} value {self.value + 1}")
        self.last = done
        self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def callback(self) -> Optional[Progress]:
        return self if self.tqdm is not None else None

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(
    scene: Optional[PathLike] = None,
    trials: int = 1000,
    seed: int = 1,
    mode: str = "dynamic",
    set: Optional[Mapping[str, Any]] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    shard: Optional[str] = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
) -> Run:
    """Runs ``trials`` trials of ``scene`` (default ``scenes/default.toml``), as
    ``grasp-harness run`` does with the same arguments, and returns the :class:`Run`.

    ``set`` overrides scene fields by dotted path (``{"physics.grip_force": 10}``);
    ``out`` defaults to ``results/<scene>-<seed>-<trials>`` (``-kinematic`` appended);
    ``shard="I/N"`` runs one shard; ``resume`` continues an interrupted run; ``force``
    starts over in a folder holding a run; ``progress`` shows a tqdm bar if tqdm is
    installed. Raises :class:`HarnessError` for bad input and ``KeyboardInterrupt`` on
    Ctrl-C (the finished trials are written: continue with ``resume=True``).
    """
    bar = _Bar(progress, "trials")
    try:
        folder = _native.run(
            _path(scene), _int("--trials", trials), _int("--seed", seed), mode, _sets(set),
            None if threads is None else _int("--threads", threads), _path(out), shard,
            resume, force, bar.callback(),
        )
    finally:
        bar.close()
    return load(folder)


def load(folder: PathLike) -> Run:
    """The run in ``folder`` (finished, interrupted or a shard), verified as ``--resume``
    verifies it: its input files unchanged and ``trials.csv`` matching the SHA-256 in
    ``progress.json`` row for row. Raises :class:`HarnessError` naming what is wrong."""
    settings, summary, csv_bytes = _native.load(os.fspath(folder))
    return Run(
        folder=Path(folder),
        summary=json.loads(summary),
        settings=json.loads(settings),
        trials=_trials_frame(csv_bytes),
    )


def sweep(
    scene: Optional[PathLike] = None,
    vary: Optional[Mapping[str, Union[Sequence[Any], str]]] = None,
    reference: Optional[str] = None,
    trials: int = 1000,
    seed: int = 1,
    mode: str = "dynamic",
    set: Optional[Mapping[str, Any]] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    shard: Optional[str] = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
) -> Sweep:
    """Runs ``scene`` once per value of the fields in ``vary``, as ``grasp-harness sweep``:
    ``vary={"physics.grip_force": [5, 10, 20]}`` (a list of values, or the CLI's
    ``"START:STOP:COUNT"`` text); two fields make a grid, the first outermost. All values
    share the seed, so trial k samples the same cylinder in every value. Returns the
    :class:`Sweep` with ``sweep.csv`` as ``table`` and each value's run."""
    if not vary:
        raise HarnessError("--vary: give at least one field and its values")
    args = [f"{k}={v if isinstance(v, str) else ','.join(_value(x) for x in v)}"
            for k, v in vary.items()]
    bar = _Bar(progress, "sweep")
    try:
        folder, folders = _native.sweep(
            _path(scene), args, reference, _int("--trials", trials), _int("--seed", seed),
            mode, _sets(set), None if threads is None else _int("--threads", threads),
            _path(out), shard, resume, force, bar.callback(),
        )
    finally:
        bar.close()
    table = pd.read_csv(Path(folder) / "sweep.csv")
    return Sweep(folder=Path(folder), table=table, runs=[load(f) for f in folders])


def merge(out: PathLike, shards: Iterable[PathLike], force: bool = False) -> Run:
    """Merges the shard folders of one run (``run(..., shard="I/N")`` for every I) into
    ``out``, as ``grasp-harness merge``: the merged ``trials.csv`` has the bytes of the
    unsharded run. Refuses shards of different runs, missing or repeated shards, and rows
    that do not verify."""
    folder = _native.merge(os.fspath(out), [os.fspath(s) for s in shards], force)
    return load(folder)


def robot(
    scene: Optional[PathLike] = None,
    set: Optional[Mapping[str, Any]] = None,
    preview: Optional[int] = None,
    seed: int = 1,
) -> Dict[str, Any]:
    """What ``grasp-harness robot`` reports, as data: ``dof``, ``chain``, ``home_tcp``,
    ``gripper``, ``colliders``, the self-collision pairs, ``problems`` and ``warnings``
    (lists of the command's one-line messages; the command exits 2 when ``problems`` is not
    empty) and ``text``, what it prints. ``preview=N`` also runs N kinematic trials."""
    return dict(json.loads(_native.robot(_path(scene), _sets(set), preview, _int("--seed", seed))))


def check(
    baseline: PathLike,
    run: Optional[PathLike] = None,
    scene: Optional[PathLike] = None,
    mode: Optional[str] = None,
    set: Optional[Mapping[str, Any]] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    alpha: Optional[float] = None,
    min_rate: Optional[float] = None,
    sequential: bool = False,
    progress: bool = True,
) -> List[Dict[str, Any]]:
    """The regression gate, as ``grasp-harness check``: judges the finished run folder
    ``run``, or reruns the baseline's entries (those of ``scene``/``mode``) on their
    trials. ``alpha`` defaults to the command line's (0.01). Returns one verdict per entry (``regression``, the paired counts, p-value,
    ``text`` as the command prints it)."""
    bar = _Bar(progress, "check")
    try:
        text = _native.check(
            os.fspath(baseline), _path(run), _path(scene), mode, _sets(set),
            None if threads is None else _int("--threads", threads), _path(out), force,
            None if alpha is None else float(alpha), None if min_rate is None else float(min_rate), sequential,
            bar.callback(),
        )
    finally:
        bar.close()
    return list(json.loads(text))
