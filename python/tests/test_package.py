"""The Python package against the command line: dtypes, the same bytes for the same
arguments, verification on load, sweeps, robot problems as data, the check verdict, errors
with the command line's messages, a real SIGINT mid-run that `resume=True` completes
byte-identically, and the README's Python section. Kinematic runs of a few trials; dynamic
only where the columns or the interrupt need it (at most 10 trials)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

import grasp_harness as gh
from grasp_harness import _native

from conftest import REPO, SCENE, cli, error_line


def files_equal(a: Path, b: Path, names=("trials.csv", "progress.json")) -> None:
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n


def test_columns_and_dtypes_kinematic(tmp_path: Path) -> None:
    r = gh.run(SCENE, trials=10, mode="kinematic", out=tmp_path / "k", progress=False)
    assert list(r.trials.columns) == _native.columns() == list(gh.COLUMN_KINDS)
    assert len(r.trials) == 10 and r.summary["trials"] == 10 and r.summary["complete"]
    d = r.trials.dtypes
    assert d["trial"] == "int64" and d["reject_ik"] == "int64" and d["candidate"] == "int64"
    assert d["radius"] == "float64" and d["theta"] == "float64"
    assert str(d["ik_iterations"]) == "Int64" and str(d["robust_held"]) == "boolean"
    assert isinstance(d["outcome"], pd.CategoricalDtype)
    assert list(r.trials.outcome.cat.categories) == gh.OUTCOMES
    assert "no_candidate" in gh.OUTCOMES and "unstable" in gh.OUTCOMES
    # Counts agree with the summary.
    assert (r.trials.outcome == "success").sum() == r.summary["successes"]
    assert r.folder == tmp_path / "k"
    lo, hi = r.wilson95
    assert lo <= r.success_rate <= hi


def test_dynamic_bytes_equal_cli_and_dtypes(tmp_path: Path) -> None:
    py, c = tmp_path / "py", tmp_path / "cli"
    r = gh.run(SCENE, trials=5, seed=3, threads=2, out=py, progress=False,
               set={"physics.grip_force": 15})
    cli("--scene", str(SCENE), "--trials", "5", "--seed", "3", "--threads", "2",
        "--set", "physics.grip_force=15", "--out", str(c), "--quiet")
    files_equal(py, c)
    rj = [json.loads((d / "run.json").read_text()) for d in (py, c)]
    assert rj[0] == rj[1]
    t = r.trials
    assert str(t.contacts_after_close.dtype) == "Int64" and t.contacts_after_close.notna().any()
    assert str(t.sim_steps.dtype) == "Int64" and t.lift_dz.dtype == "float64"
    assert r.summary["overrides"] == ["physics.grip_force=15"]


def test_polars_types_line_up(tmp_path: Path) -> None:
    pl = pytest.importorskip("polars")
    r = gh.run(SCENE, trials=5, mode="kinematic", out=tmp_path / "k", progress=False)
    s = r.to_polars().schema
    assert s["trial"] == pl.Int64 and s["radius"] == pl.Float64
    assert s["robust_held"] == pl.Boolean and s["ik_iterations"] == pl.Int64
    assert s["outcome"] == pl.Categorical and s["culprit"] == pl.String


def test_load_verifies_and_refuses_an_edited_folder(tmp_path: Path) -> None:
    out = tmp_path / "k"
    r = gh.run(SCENE, trials=8, mode="kinematic", out=out, progress=False)
    again = gh.load(out)
    pd.testing.assert_frame_equal(r.trials, again.trials)
    assert again.summary["successes"] == r.summary["successes"]
    csv = out / "trials.csv"
    lines = csv.read_text().splitlines(keepends=True)
    # One digit of the first row's cylinder x changed: same length, different bytes.
    head, x, rest = lines[1].split(",", 3)[:2] + [lines[1].split(",", 2)[2]]
    digit = x[-1]
    lines[1] = f"{head},{x[:-1]}{'1' if digit != '1' else '2'},{rest}"
    csv.write_text("".join(lines))
    with pytest.raises(gh.HarnessError) as e:
        gh.load(out)
    assert "trials.csv" in str(e.value) and "SHA-256" in str(e.value)
    # The same refusal as the command line's --resume.
    p = cli("--scene", str(SCENE), "--trials", "8", "--mode", "kinematic", "--out", str(out),
            "--resume", "--quiet", ok=False)
    assert error_line(p) == str(e.value)


def test_sweep_table_and_runs_match_cli(tmp_path: Path) -> None:
    py, c = tmp_path / "py", tmp_path / "cli"
    s = gh.sweep(SCENE, vary={"acceptance.margin": [0.005, 0.02]}, trials=10,
                 mode="kinematic", out=py, progress=False)
    cli("sweep", "--scene", str(SCENE), "--vary", "acceptance.margin=0.005,0.02",
        "--trials", "10", "--mode", "kinematic", "--out", str(c), "--quiet")
    assert (py / "sweep.csv").read_bytes() == (c / "sweep.csv").read_bytes()
    assert len(s.table) == 2 and len(s.runs) == 2
    assert list(s.table["successes"]) == [r.summary["successes"] for r in s.runs]
    assert all(len(r.trials) == 10 for r in s.runs)
    both = s.trials()
    assert len(both) == 20 and set(both["value"]) == set(s.table["value"])


def test_robot_report_as_data_with_problems() -> None:
    rep = gh.robot(SCENE)
    p = cli("robot", "--scene", str(SCENE), ok=False)
    cli_problems = [x[len("problem: "):] for x in p.stderr.splitlines() if x.startswith("problem: ")]
    assert rep["problems"] == cli_problems
    assert p.returncode == (2 if cli_problems else 0)
    assert rep["text"] == p.stdout
    assert rep["dof"] == 7 and len([c for c in rep["chain"] if c["arm_joint"] is not None]) == 7
    # A problem made on purpose: the home TCP below the table top.
    bad = gh.robot(SCENE, set={"robot.base_xyz": [0.0, 0.0, -2.0]})
    assert any("below the table top" in x for x in bad["problems"])
    assert bad["home_tcp"]["position"][2] < 0


def test_check_verdict_as_data(tmp_path: Path) -> None:
    baseline = tmp_path / "baseline.json"
    cli("check", "--baseline", str(baseline), "--write", "--scene", str(SCENE), "--mode",
        "kinematic", "--trials", "10", "--out", str(tmp_path / "rec"), "--quiet")
    v = gh.check(baseline, scene=SCENE, mode="kinematic", out=tmp_path / "now", progress=False)
    assert len(v) == 1 and v[0]["regression"] is False and "text" in v[0]
    with pytest.raises(gh.HarnessError) as e:
        gh.check(baseline, alpha=2.0)
    p = cli("check", "--baseline", str(baseline), "--alpha", "2", ok=False)
    assert error_line(p) == str(e.value)


@pytest.mark.parametrize("kwargs,args", [
    ({"trials": 0}, {"--trials": "0"}),
    ({"threads": 0}, {"--threads": "0"}),
    ({"shard": "3/2"}, {"--shard": "3/2"}),
    ({"set": {"cylinder.nope": 1}}, {"--set": "cylinder.nope=1"}),
    ({"set": {"physics.grip_force": -5}}, {"--set": "physics.grip_force=-5"}),
    ({"scene": "scenes/missing.toml"}, {"--scene": "scenes/missing.toml"}),
])
def test_bad_input_raises_the_cli_message(tmp_path: Path, kwargs, args) -> None:
    out = str(tmp_path / "x")
    kw = {"scene": SCENE, "trials": 5, "mode": "kinematic", "out": out, "progress": False,
          **kwargs}
    a = {"--scene": str(SCENE), "--trials": "5", "--mode": "kinematic", "--out": out, **args}
    os.chdir(REPO)
    with pytest.raises(gh.HarnessError) as e:
        gh.run(**kw)
    p = cli(*[x for kv in a.items() for x in kv], "--quiet", ok=False)
    assert str(e.value) == error_line(p)
    assert "\n" not in str(e.value)


def test_bad_mode_and_types_raise() -> None:
    with pytest.raises(gh.HarnessError, match="--mode"):
        gh.run(SCENE, mode="fast")
    with pytest.raises(gh.HarnessError, match="--trials"):
        gh.run(SCENE, trials=-1)


def test_gil_is_released_while_trials_run(tmp_path: Path) -> None:
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    start = time.monotonic()
    gh.run(SCENE, trials=3, threads=1, out=tmp_path / "d", progress=False)
    took = time.monotonic() - start
    stop.set()
    t.join()
    # A Python thread kept running through the run (it would not with the GIL held).
    assert took > 0.1 and ticks > took * 100


CHILD = """
import sys, grasp_harness as gh
from grasp_harness import _native
def report(done, total):
    print(done, flush=True)
_native.run(sys.argv[1], 10, 1, "dynamic", [], 1, sys.argv[2], None, False, False, report)
"""


def test_sigint_mid_run_leaves_a_folder_that_resumes_byte_identically(tmp_path: Path) -> None:
    out, full = tmp_path / "int", tmp_path / "full"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(SCENE), str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout is not None
    for line in child.stdout:
        if int(line) >= 2:
            break
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    child.communicate(timeout=30)
    stopped_in = time.monotonic() - sent
    assert child.returncode != 0
    summary = json.loads((out / "summary.json").read_text())
    assert 2 <= summary["trials"] < 10 and not summary["complete"]
    assert stopped_in < 1.0, f"stopped {stopped_in:.2f} s after SIGINT"
    partial = gh.load(out)
    assert len(partial.trials) == summary["trials"] and not partial.summary["complete"]
    r = gh.run(SCENE, trials=10, threads=1, out=out, resume=True, progress=False)
    assert r.summary["complete"] and len(r.trials) == 10
    cli("--scene", str(SCENE), "--trials", "10", "--threads", "1", "--out", str(full), "--quiet")
    files_equal(out, full)


def test_readme_python_section_runs() -> None:
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Python"):]
    section = section[: section.index("\n## ", 1)]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "no python block in the README's Python section"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, "-c", "\n".join(blocks)], cwd=REPO, env=env,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_shards_merged_equal_the_whole_run(tmp_path: Path) -> None:
    shards = [gh.run(SCENE, trials=12, mode="kinematic", shard=f"{i}/3", threads=1,
                     out=tmp_path / f"s{i}", progress=False).folder for i in (2, 0, 1)]
    merged = gh.merge(tmp_path / "merged", shards)
    whole = gh.run(SCENE, trials=12, mode="kinematic", out=tmp_path / "whole", progress=False)
    assert (merged.folder / "trials.csv").read_bytes() == (whole.folder / "trials.csv").read_bytes()
    assert merged.summary["successes"] == whole.summary["successes"]
    with pytest.raises(gh.HarnessError):
        gh.merge(tmp_path / "m2", shards[:2])


@pytest.mark.parametrize("script,args,wrote", [
    ("python_sweep.py", ["4"], "examples/out/python_sweep.png"),
    ("python_shards.py", ["6", "2"], "results/py-shards/merged/trials.csv"),
])
def test_examples_run(script: str, args, wrote: str) -> None:
    pytest.importorskip("matplotlib")
    target = REPO / wrote
    target.unlink(missing_ok=True)
    p = subprocess.run([sys.executable, str(REPO / "examples" / script), *args], cwd=REPO,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert target.stat().st_size > 0
