"""Mesh files are read only inside the package folders (issue 12 item 9): never through
``..``, a symbolic link, an absolute path or a ``file://`` name out of them.  A visual
whose mesh is elsewhere is left out with a URDFWarning naming it, and the offline page
carries none of its bytes."""

from __future__ import annotations

import base64
import json
import os
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from twolink_pin import URDFError, URDFWarning, load_arm
from twolink_pin.simulation.motion import simulate
from twolink_pin.urdf_io.meshes import resolve_mesh

MARKER = b"not-for-the-page-5b0e"
TRIANGLE = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n"


def _arm_urdf(*filenames: str) -> str:
    """A one-joint arm whose link carries one visual per mesh filename."""
    visuals = "".join(f'<visual name="v{i}"><geometry><mesh filename="{f}"/></geometry></visual>'
                      for i, f in enumerate(filenames))
    return ('<robot name="meshy"><link name="base"/>'
            '<link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>'
            f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>{visuals}</link>'
            '<joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>'
            "</robot>")


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """tmp/robot/{arm.urdf, meshes/part.obj}, tmp/secret/key.obj (outside)."""
    (tmp_path / "robot" / "meshes").mkdir(parents=True)
    (tmp_path / "robot" / "meshes" / "part.obj").write_text(TRIANGLE)
    (tmp_path / "secret").mkdir()
    (tmp_path / "secret" / "key.obj").write_bytes(TRIANGLE.encode() + b"# " + MARKER + b"\n")
    return tmp_path


def _load(tree: Path, *filenames: str, **kwargs) -> tuple[object, list[str]]:  # noqa: ANN003
    path = tree / "robot" / "arm.urdf"
    path.write_text(_arm_urdf(*filenames))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arm = load_arm(path, **kwargs)
    return arm, [str(w.message) for w in caught if issubclass(w.category, URDFWarning)]


@pytest.mark.parametrize("name", [
    "package://../secret/key.obj",
    "meshes/../../secret/key.obj",
    "{tree}/secret/key.obj",
    "file://{tree}/secret/key.obj",
    "meshes/link.obj",  # a symbolic link to ../../secret/key.obj
])
def test_a_mesh_outside_the_package_is_left_out_by_name(tree: Path, name: str) -> None:
    os.symlink(tree / "secret" / "key.obj", tree / "robot" / "meshes" / "link.obj")
    filename = name.format(tree=tree)
    arm, messages = _load(tree, "meshes/part.obj", filename)
    assert len(messages) == 1 and f"mesh {filename!r}" in messages[0] and "left out" in messages[0], messages
    assert "secret" not in arm.pinocchio_urdf.replace(filename, "")  # Pinocchio is never told of it
    assert str(tree / "robot" / "meshes" / "part.obj") in arm.pinocchio_urdf


def test_the_page_embeds_the_package_mesh_and_not_the_outside_one(tree: Path) -> None:
    from twolink_pin.viz import export_html

    arm, messages = _load(tree, "meshes/part.obj", "package://../secret/key.obj")
    assert messages
    run = simulate(arm, [0.3], [0.0], 0.2, samples=5)
    page = tree / "page.html"
    export_html(arm, run, page)
    text = page.read_text(encoding="utf-8")
    payload = re.search(r'<script id="twolink-data" type="application/json">(.*?)</script>', text, re.DOTALL)
    assert payload is not None
    commands = [base64.b64decode(c) for c in json.loads(payload.group(1).replace("<\\/", "</"))["commands"]]
    assert any(TRIANGLE.encode() in c for c in commands)  # the package's mesh is drawn
    assert not any(MARKER in c for c in commands) and MARKER.decode() not in text


def test_package_names_resolve_in_the_folders_given(tree: Path) -> None:
    arm, messages = _load(tree, "package://robot/meshes/part.obj", package_dirs=[tree])
    assert messages == []
    assert f'filename="{tree / "robot" / "meshes" / "part.obj"}"' in arm.pinocchio_urdf
    # Without the folder that holds the package, the mesh is not found (and not looked for elsewhere).
    _, missing = _load(tree, "package://robot/meshes/part.obj")
    assert len(missing) == 1 and "not found in the package folders" in missing[0]


def test_urdf_text_has_no_package_folder_unless_given(tree: Path) -> None:
    with pytest.warns(URDFWarning, match=r"no package folders to look in"):
        arm = load_arm(_arm_urdf(str(tree / "robot" / "meshes" / "part.obj")))
    assert "part.obj" not in arm.pinocchio_urdf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arm = load_arm(_arm_urdf(str(tree / "robot" / "meshes" / "part.obj")), package_dirs=[tree / "robot"])
    assert "part.obj" in arm.pinocchio_urdf


def test_resolve_mesh_refuses_each_way_out(tree: Path) -> None:
    dirs = [tree / "robot"]
    assert resolve_mesh("meshes/part.obj", dirs) == (tree / "robot" / "meshes" / "part.obj").resolve()
    os.mkfifo(tree / "robot" / "meshes" / "pipe.obj")
    os.symlink("/dev/zero", tree / "robot" / "meshes" / "zero.obj")
    (tree / "robot" / "meshes" / "folder.obj").mkdir()
    refusals = {
        "meshes/pipe.obj": "is not a regular file",
        "meshes/zero.obj": "lies outside the package folders",
        "meshes/folder.obj": "is not a regular file",
        "http://example.org/x.obj": "the scheme 'http://' is not supported",
        "model://robot/meshes/part.obj": "the scheme 'model://' is not supported",
        "package://robot/../robot/meshes/part.obj": "may not step up with '..'",
        "meshes\\..\\..\\secret\\key.obj": "may not step up with '..'",
        "file://meshes/part.obj": "needs an absolute path",
        "": "has no file name",
        "meshes/none.obj": "not found in the package folders",
    }
    for filename, reason in refusals.items():
        with pytest.raises(URDFError, match=re.escape(reason)):
            resolve_mesh(filename, dirs)
    with pytest.raises(URDFError, match="no package folders"):
        resolve_mesh("meshes/part.obj", [])


def test_erd_meshes_still_resolve() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arm = load_arm("erd:ur5")
    assert not [w for w in caught if "mesh" in str(w.message)]
    assert arm.pinocchio_urdf.count(".dae") >= 7 and "package://" not in arm.pinocchio_urdf
    assert np.isfinite(arm.total_mass())
