"""Mesh files of a URDF, found only inside the package folders given.

A URDF names its meshes ``package://PKG/PATH``, by a path relative to its own folder,
by an absolute path or a ``file://`` URL.  Read as they are, such names reach any file
of the machine (``package://../secret/key.obj``, a symbolic link out of the package, an
absolute path), and the offline HTML page embeds what it reads.  Here a name is
resolved only inside the folders given, never through ``..`` or a link out of them, and
the URDF handed to Pinocchio carries the resolved real paths, so it opens those files
and no others.
"""

from __future__ import annotations

import os
import stat
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from ..errors import URDFError


def resolve_mesh(filename: str, package_dirs: Sequence[str | os.PathLike[str]]) -> Path:
    """The file a URDF mesh ``filename`` names, found only inside ``package_dirs``.

    ``package://PKG/PATH`` and a relative ``PATH`` are looked up under each folder in turn
    (``DIR/PKG/PATH``, ``DIR/PATH``); ``file:///ABS`` and an absolute path are taken as
    they are.  Whatever the form, the file must be a regular file whose real path (every
    symbolic link followed) lies inside one of the folders, and the name may not step up
    with ``..``; other schemes (``http://``, ``model://``) are refused.

    Raises:
        URDFError: the mesh cannot be resolved inside the folders (the message says why).
    """
    scheme, sep, rest = filename.partition("://")
    if not sep:
        scheme, rest = "", filename
    if scheme not in ("", "package", "file"):
        raise URDFError(f"mesh {filename!r}: the scheme '{scheme}://' is not supported (package://, file:// "
                        "or a path)", element=filename)
    if not rest:
        raise URDFError(f"mesh {filename!r}: the mesh has no file name", element=filename)
    if ".." in rest.replace("\\", "/").split("/"):
        raise URDFError(f"mesh {filename!r}: a mesh path may not step up with '..' (meshes are read only "
                        "inside the package folders)", element=filename)
    roots = [Path(os.path.realpath(d)) for d in package_dirs]
    if not roots:
        raise URDFError(f"mesh {filename!r}: no package folders to look in (pass package_dirs=)", element=filename)
    if scheme == "file" or (scheme == "" and os.path.isabs(rest)):
        if not os.path.isabs(rest):
            raise URDFError(f"mesh {filename!r}: a file:// mesh needs an absolute path", element=filename)
        candidates = [Path(rest)]
    else:
        candidates = [Path(d) / rest.lstrip("/") for d in package_dirs]
    for candidate in candidates:
        if not os.path.lexists(candidate):
            continue
        real = Path(os.path.realpath(candidate))
        if not any(real == r or r in real.parents for r in roots):
            raise URDFError(f"mesh {filename!r}: {candidate} lies outside the package folders "
                            f"({', '.join(map(str, roots))}), through a symbolic link or an absolute path; "
                            "it is not read", element=filename)
        try:
            info = real.stat()
        except OSError as err:
            raise URDFError(f"mesh {filename!r}: {candidate} cannot be read ({err.strerror})",
                            element=filename) from err
        if not stat.S_ISREG(info.st_mode):
            raise URDFError(f"mesh {filename!r}: {candidate} is not a regular file", element=filename)
        return real
    raise URDFError(f"mesh {filename!r}: not found in the package folders ({', '.join(map(str, roots))})",
                    element=filename)


def resolve_meshes(root: ET.Element, package_dirs: Sequence[str | os.PathLike[str]]) -> list[str]:
    """Give every mesh of a ``<visual>`` or ``<collision>`` of the URDF tree ``root`` the
    real path :func:`resolve_mesh` finds, so Pinocchio reads that file and no other (in
    place); a visual or collision whose mesh it refuses is removed.  Returns one message
    per removal, naming the link and the mesh."""
    messages = []
    for link in root.findall("link"):
        for shape_el in [e for e in link if e.tag in ("visual", "collision")]:
            geometry = shape_el.find("geometry")
            mesh = None if geometry is None else geometry.find("mesh")
            if mesh is None:
                continue
            filename = mesh.get("filename", "")
            try:
                mesh.set("filename", str(resolve_mesh(filename, package_dirs)))
            except URDFError as err:
                link.remove(shape_el)
                messages.append(f"link '{link.get('name')}' {shape_el.tag}: {err}; that {shape_el.tag} is left out")
    return messages
