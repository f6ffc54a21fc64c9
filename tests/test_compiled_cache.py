"""numba's cache of the compiled kernels: a per-user folder, never the installed package,
and running uncached with one warning where no folder can be written."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import twolink_pin

PACKAGE = Path(twolink_pin.__file__).resolve().parent

#: Compiles (or loads) one small kernel (the batched accelerations: a few seconds to
#: compile, where the whole batch integrator takes minutes) and checks it against
#: Pinocchio's ABA.
RUN_KERNEL = textwrap.dedent("""
    import warnings
    warnings.simplefilter("always")
    import numpy as np
    from twolink_pin import TwoLinkParameters, load_arm
    from twolink_pin.simulation.compiled.batch import batch_accelerations
    from twolink_pin.simulation.compiled.two_link import packed_arm
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    q, v = np.array([[0.3, -0.2]]), np.array([[0.5, 1.0]])
    a = batch_accelerations(packed_arm(arm), q, v)[0]
    expected = arm.forward_dynamics(q[0], v[0])  # Pinocchio's ABA, independent of the kernel
    assert np.allclose(a, expected, rtol=1e-12, atol=0), (a, expected)
    from twolink_pin.simulation.compiled import _cache
    print("CACHE", _cache.CACHE)
""")


def _run(code: str, env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def _cache_files(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc")]


def test_kernels_are_cached_in_the_folder_named_by_the_environment(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    before = set(_cache_files(PACKAGE))
    done = _run(RUN_KERNEL, {"TWOLINK_PIN_CACHE_DIR": str(cache)}, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "CACHE True" in done.stdout
    assert any(p.suffix == ".nbi" for p in _cache_files(cache))
    assert set(_cache_files(PACKAGE)) == before  # nothing written inside the package


def test_an_unwritable_cache_folder_runs_uncached_with_one_warning(tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    done = _run(RUN_KERNEL, {"TWOLINK_PIN_CACHE_DIR": str(blocker / "cache")}, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "CACHE False" in done.stdout
    assert done.stderr.count("PerformanceWarning") == 1, done.stderr
    assert f"cache folder {blocker / 'cache'}" in done.stderr and "TWOLINK_PIN_CACHE_DIR" in done.stderr


def test_the_default_folder_is_the_users_cache_folder(tmp_path: Path) -> None:
    code = "from twolink_pin.simulation.compiled._cache import user_cache_dir; print(user_cache_dir())"
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    env_without = {k: v for k, v in os.environ.items() if k != "TWOLINK_PIN_CACHE_DIR"} | env
    done = subprocess.run([sys.executable, "-c", code], env=env_without, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    if sys.platform.startswith("linux"):
        assert done.stdout.strip() == str(tmp_path / "xdg" / "twolink-pin" / "numba")


def test_the_users_own_numba_code_keeps_numbas_cache_location(tmp_path: Path) -> None:
    """Importing the library must not move the cache of numba functions of other files."""
    user_module = tmp_path / "mine.py"
    user_module.write_text(textwrap.dedent("""
        import numba
        @numba.njit(cache=True)
        def twice(x):
            return 2.0 * x
    """))
    code = "import twolink_pin.simulation.compiled.two_link, mine; assert mine.twice(2.0) == 4.0"
    ours = tmp_path / "ours"
    done = _run(code, {"TWOLINK_PIN_CACHE_DIR": str(ours), "PYTHONPATH": str(tmp_path)}, tmp_path)
    assert done.returncode == 0, done.stderr
    assert any(p.name.startswith("mine.twice") for p in _cache_files(tmp_path / "__pycache__"))
    assert not any(p.name.startswith("mine.") for p in _cache_files(ours))
