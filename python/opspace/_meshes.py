"""Where the mesh files a robot description names are: ``package://NAME/rest`` URIs,
``file://`` URIs and relative paths resolved against a search path, with the rule that
keeps a description from making a recording embed any other file of the machine.

The search path of ``package://NAME/rest`` (one or more ``/`` after ``package:``, as
example-robot-data writes ``package:///example-robot-data/…``), in order:

1. each ``mesh_paths`` folder ``D``: ``D/NAME/rest``, then ``D/rest``;
2. each folder ``D`` of the ``ROS_PACKAGE_PATH`` environment variable (``:``-separated,
   as ROS reads it): ``D/NAME/rest``, then ``D/rest`` when ``D/package.xml`` names
   ``NAME``;
3. the description's own folder tree: walking up from its folder, each folder ``A``
   named ``NAME`` or whose ``package.xml`` names ``NAME`` (``A/rest``), then each folder
   ``A/NAME`` whose ``package.xml`` names ``NAME`` (a sibling package of a workspace).

A relative path is resolved against the description's folder; a ``file://`` URI is taken
as it is. Each candidate has the folder it was found through (the package folder, the
``mesh_paths`` or ``ROS_PACKAGE_PATH`` folder, the description's folder): it resolves
only when its real path, after symlinks, lies inside that folder's real path, is a file,
and has a mesh extension (:data:`MESH_EXTENSIONS`); any other is skipped with a warning
naming it. ``file://`` URIs resolve only inside the description's folder or a
``mesh_paths`` folder.

The resolver knows nothing of the description's format: a URDF's ``<visual>`` meshes
use it (``opspace.viz``), and an MJCF file's mesh files, located by MuJoCo's own rules
(``meshdir``), pass its folder check through ``resolve_file``.
"""

from __future__ import annotations

import os
import pathlib
import re
import warnings
from collections.abc import Iterator, Sequence

#: The mesh formats a recording embeds; any other file a description names is skipped.
MESH_EXTENSIONS = (".stl", ".obj", ".dae", ".glb", ".gltf", ".ply")

_PACKAGE_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")


def _package_name(folder: pathlib.Path) -> str | None:
    """The name ``folder/package.xml`` declares, or ``None`` (no readable file)."""
    try:
        with open(folder / "package.xml", encoding="utf-8", errors="replace") as f:
            head = f.read(65536)
    except OSError:
        return None
    m = _PACKAGE_NAME.search(head)
    return m.group(1) if m else None


def ros_package_path() -> list[pathlib.Path]:
    """The folders of the ``ROS_PACKAGE_PATH`` environment variable, in order."""
    return [pathlib.Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(":") if p]


class MeshResolver:
    """Resolves the mesh references of one robot description (see the module's text):
    ``base`` is the description's folder, ``mesh_paths`` the caller's folders, and
    ``ros_paths`` the ``ROS_PACKAGE_PATH`` folders (read from the environment when
    ``None``)."""

    def __init__(
        self,
        base: str | os.PathLike[str],
        mesh_paths: Sequence[str | os.PathLike[str]] = (),
        ros_paths: Sequence[str | os.PathLike[str]] | None = None,
    ) -> None:
        self.base = pathlib.Path(base)
        self.mesh_paths = [pathlib.Path(p) for p in mesh_paths]
        self.ros_paths = ros_package_path() if ros_paths is None else [pathlib.Path(p) for p in ros_paths]
        self._packages: dict[str, list[pathlib.Path]] = {}

    def package_folders(self, name: str) -> list[pathlib.Path]:
        """The folders of the description's own tree that hold package ``name`` (step 3
        of the search path), nearest first."""
        if name not in self._packages:
            found: list[pathlib.Path] = []
            siblings: list[pathlib.Path] = []
            try:
                start = self.base.resolve()
            except (OSError, RuntimeError):
                start = self.base.absolute()
            for a in (start, *start.parents):
                if a.name == name or _package_name(a) == name:
                    found.append(a)
                s = a / name
                if s.is_dir() and _package_name(s) == name:
                    siblings.append(s)
            self._packages[name] = list(dict.fromkeys(found + siblings))
        return self._packages[name]

    def candidates(self, uri: str) -> Iterator[tuple[pathlib.Path, pathlib.Path]]:
        """Each ``(candidate file, folder it must lie inside)`` for ``uri``, in the order of
        the search path."""
        if uri.startswith("package://"):
            name, _, rest = uri[len("package://"):].lstrip("/").partition("/")
            if not name or not rest:
                return
            for d in self.mesh_paths:
                yield d / name / rest, d
                yield d / rest, d
            for d in self.ros_paths:
                yield d / name / rest, d
                if _package_name(d) == name:
                    yield d / rest, d
            for a in self.package_folders(name):
                yield a / rest, a
        elif uri.startswith("file://"):
            path = pathlib.Path(uri[len("file://"):])
            for root in (self.base, *self.mesh_paths):
                yield path, root
        elif "://" not in uri:
            yield self.base / uri, self.base

    def resolve(self, uri: str) -> pathlib.Path | None:
        """The real path of the mesh file ``uri`` names, or ``None`` with a warning naming
        it when no candidate is a mesh file inside the folder it was found through."""
        return self._first(uri, self.candidates(uri))

    def resolve_file(self, path: str | os.PathLike[str]) -> pathlib.Path | None:
        """The real path of a mesh file the description's own rules located (an MJCF
        mesh under the compiler's ``meshdir``), as for ``file://`` URIs: only inside the
        description's folder or a ``mesh_paths`` folder; else ``None`` with a warning."""
        p = pathlib.Path(path)
        return self._first(str(path), ((p, root) for root in (self.base, *self.mesh_paths)))

    def _first(self, uri: str, candidates: Iterator[tuple[pathlib.Path, pathlib.Path]]) -> pathlib.Path | None:
        for cand, root in candidates:
            try:
                real, top = cand.resolve(), root.resolve()
            except (OSError, RuntimeError):
                continue
            inside = real == top or top in real.parents
            if inside and real.suffix.lower() in MESH_EXTENSIONS and real.is_file():
                return real
        warnings.warn(
            f"mesh '{uri}' skipped: not a {'/'.join(MESH_EXTENSIONS)} file inside the description's folder, "
            "a mesh_paths or ROS_PACKAGE_PATH folder or the package's folder",
            stacklevel=5,
        )
        return None
