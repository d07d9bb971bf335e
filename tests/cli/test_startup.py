"""The CLI loads only what a command needs: ``instruct`` and ``act`` never import
scikit-learn, pandas, matplotlib or the web stack.

Each check runs in a fresh interpreter (a subprocess), so what this test process has
imported already cannot hide an import, and reads ``sys.modules`` at the end. The
times themselves are measured by ``benchmarks/bench_startup.py``, not asserted here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.helpers import IN_CI, ROOT

#: Loaded by neither command: fitting perception, tables, figures, reports, the web service, speech.
NEVER = ("sklearn", "pandas", "matplotlib", "joblib", "jinja2", "fastapi", "pocketsphinx", "gymnasium")
#: Also not by ``instruct``: the physics world and SciPy (a model loads and answers with numpy).
NOT_FOR_INSTRUCT = (*NEVER, "scipy", "mujoco", "skimage", "imageio", "PIL")
#: Also not by ``act`` without --video: the parts of SciPy that only fitting and statistics use.
NOT_FOR_ACT = (*NEVER, "scipy.optimize", "scipy.stats", "imageio", "PIL")
#: Also not by ``act`` when it writes no experience (--record): SciPy and scikit-image at all
#: (its blur and its regions are numpy; the object's own descriptors are not computed).
NOT_FOR_ACT_WITHOUT_RECORD = (*NOT_FOR_ACT, "scipy", "skimage")

#: Runs the langboot command of argv[2:] as ``python -m langboot`` does, then writes the
#: names of the loaded modules to argv[1].
_RUN_COMMAND = """
import json, runpy, sys
out, sys.argv = sys.argv[1], ["langboot", *sys.argv[2:]]
code = 0
try:
    runpy.run_module("langboot", run_name="__main__", alter_sys=True)
except SystemExit as e:
    code = e.code
with open(out, "w") as f:
    json.dump({"exit": code, "modules": sorted(sys.modules)}, f)
"""


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env.setdefault("MUJOCO_GL", "egl")
    return env


def loaded_after_import(*modules: str) -> set[str]:
    """The modules a fresh interpreter has loaded after importing ``modules``."""
    code = "import json, sys\n" + "".join(f"import {m}\n" for m in modules) + "print(json.dumps(sorted(sys.modules)))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), check=False)
    assert proc.returncode == 0, proc.stderr
    return set(json.loads(proc.stdout.splitlines()[-1]))


def loaded_after_command(tmp_path, *args: str) -> set[str]:
    """The modules a fresh interpreter has loaded after running ``langboot ARGS``."""
    out = tmp_path / "modules.json"
    proc = subprocess.run([sys.executable, "-c", _RUN_COMMAND, str(out), *args], capture_output=True, text=True,
                          env=_env(), check=False)
    assert proc.returncode == 0 and out.is_file(), proc.stderr
    result = json.loads(out.read_text())
    assert result["exit"] in (0, None), proc.stdout + proc.stderr
    return set(result["modules"])


def heavy(loaded: set[str], packages: tuple[str, ...]) -> list[str]:
    """The names of ``packages`` that are loaded."""
    return [p for p in packages if p in loaded]


# What each command imports before it runs: the whole command line (every command is
# registered at start-up), then the modules its body imports.
INSTRUCT_MODULES = ("langboot.cli", "langboot.bn.model", "langboot.tasks", "langboot.tasks.instruct",
                    "langboot.cli._words", "langboot.data.lexicon")
ACT_MODULES = ("langboot.cli", "langboot.bn", "langboot.experiments.act", "langboot.world.physics.world",
               "langboot.world.physics.objects", "langboot.world.physics.errors", "langboot.perception",
               "langboot.perception.symbols", "langboot.perception.vision", "langboot.data.descriptors")


def test_the_modules_of_instruct_load_neither_scipy_nor_the_physics():
    assert heavy(loaded_after_import(*INSTRUCT_MODULES), NOT_FOR_INSTRUCT) == []


def test_the_modules_of_act_load_no_scikit_learn():
    loaded = loaded_after_import(*ACT_MODULES)
    assert heavy(loaded, NOT_FOR_ACT) == []
    # The fitted perception that act perceives with is there, with numpy alone.
    assert "langboot.perception.symbols" in loaded and "langboot.perception.clustering" not in loaded


def test_the_check_sees_a_heavy_import():
    """The same check on the module that fits the clusters finds scikit-learn (so the
    checks above would fail if act's modules imported it)."""
    assert heavy(loaded_after_import("langboot.perception.clustering"), NOT_FOR_ACT)[:1] == ["sklearn"]


def test_the_perception_package_loads_names_when_first_used():
    loaded = loaded_after_import("langboot.perception")
    assert "sklearn" not in loaded
    code = ("import sys, langboot.perception as p; p.Perception; a = 'sklearn' in sys.modules; p.perceive; "
            "print(a, 'sklearn' in sys.modules, sorted(set(dir(p)) - set(p.__all__)))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), check=True)
    assert proc.stdout.split() == ["False", "True", "[]"]


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    from langboot.experiments.demo import run_demo

    path = tmp_path_factory.mktemp("startup") / "model.json"
    run_demo(n_experiments=254, seed=0).conditions.model("labeled").save(path)
    return path


@pytest.mark.slow
def test_instruct_runs_without_scipy(model_file, tmp_path):
    loaded = loaded_after_command(tmp_path, "instruct", "--model", str(model_file), "--object", "small yellow circle",
                                  "--object", "medium green1 box", "rolls the ball")
    assert "langboot.tasks.instruct" in loaded  # the command ran
    assert heavy(loaded, NOT_FOR_INSTRUCT) == []


@pytest.mark.slow
def test_act_simulates_without_scikit_learn(model_file, tmp_path):
    try:
        import mujoco  # noqa: F401
    except ImportError:
        if IN_CI:
            pytest.fail("CI needs mujoco (pip install 'langboot[physics]')")
        pytest.skip("mujoco is not installed (pip install 'langboot[physics]')")
    loaded = loaded_after_command(tmp_path, "act", "--model", str(model_file), "--object", "small yellow ball",
                                  "--object", "medium green1 box", "rolls the ball")
    assert {"mujoco", "langboot.perception.vision"} <= loaded  # it simulated and looked
    assert heavy(loaded, NOT_FOR_ACT_WITHOUT_RECORD) == []


def test_the_benchmark_reads_an_importtime_log(monkeypatch):
    """benchmarks/bench_startup.py sums a real ``-X importtime`` log per package."""
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    import bench_startup

    proc = subprocess.run([sys.executable, "-X", "importtime", "-c", "import json, langboot.errors"],
                          capture_output=True, text=True, env=_env(), check=True)
    own = bench_startup.parse_importtime(proc.stderr)
    assert {"json", "json.decoder", "langboot", "langboot.errors"} <= set(own)
    packages = bench_startup.by_package(own)
    assert packages["json"] == sum(us for m, us in own.items() if m == "json" or m.startswith("json."))
    # langboot is split one level down, so its own __init__ is counted apart from langboot.errors
    assert packages["langboot.errors"] == own["langboot.errors"] and packages["langboot"] == own["langboot"]
    assert sum(packages.values()) == sum(own.values())
    sys.modules.pop("bench_startup", None)
