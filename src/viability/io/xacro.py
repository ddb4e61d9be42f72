"""Expand xacro files to URDF text with :mod:`xacrodoc` (the ``xacro`` extra), without ROS.

Both xacro namespaces are read: ROS 1's ``http://www.ros.org/wiki/xacro`` and ROS 2's
``http://wiki.ros.org/xacro``. ``$(find pkg)`` resolves, in this order, the folders given in
``packages``, then any package found by walking up from the file (a folder with a
``package.xml`` naming it, as in a ROS workspace), then ``ament`` / ``rospkg`` if installed.
``xacro.load_yaml`` understands MoveIt's ``!degrees`` / ``!radians`` tags. ``package://``
mesh paths are left as written (no mesh is read).

Every failure is one :class:`~viability.errors.DescriptionError` line naming the file and
the fix: a package that cannot be found, an argument without a value (``$(arg name)``), any
other xacro error (its first line).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from viability.errors import DescriptionError

__all__ = ["XACRO_EXTRA", "expand_xacro"]

#: The install line printed when :mod:`xacrodoc` is missing.
XACRO_EXTRA = "pip install 'viability[xacro]'"

_PACKAGE = re.compile(r"Package not found: ([\w-]+)")
_ARG = re.compile(r"Undefined substitution argument (\w+)")


def _xacrodoc(path: Path) -> Any:
    try:
        import xacrodoc
    except ImportError as e:
        raise DescriptionError(f"{path}: is a xacro file; expanding it needs xacrodoc: "
                               f"{XACRO_EXTRA} (or expand it yourself: xacro FILE > "
                               f"robot.urdf)") from e
    return xacrodoc


def _message(path: Path, err: Exception) -> str:
    text = str(err)
    pkg = _PACKAGE.search(text)
    if pkg:
        name = pkg.group(1)
        return (f"{path}: xacro cannot find package {name!r} ($(find {name})); give its folder "
                f"with --package {name}=DIR (packages={{'{name}': DIR}})")
    arg = _ARG.search(text)
    if arg:
        name = arg.group(1)
        return (f"{path}: xacro argument {name!r} has no value; give it with --xacro-arg "
                f"{name}=VALUE (xacro_args={{'{name}': VALUE}})")
    first = text.strip().splitlines()[0].strip() if text.strip() else type(err).__name__
    return f"{path}: xacro expansion failed: {first}"


def expand_xacro(path: str | Path, args: Mapping[str, str] | None = None,
                 packages: Mapping[str, str | Path] | None = None) -> str:
    """The URDF text of a xacro file.

    Args:
        path: The ``.xacro`` file.
        args: xacro arguments, as ``name:=value`` on xacro's command line.
        packages: ROS package name -> folder, for ``$(find pkg)``.

    Returns:
        The expanded URDF document.

    Raises:
        DescriptionError: xacrodoc is not installed, a package or an argument is missing,
            or xacro fails (one line naming the file).
    """
    p = Path(path)
    xd = _xacrodoc(p)
    xd.packages.reset()  # xacrodoc caches package folders process-wide: start clean each time
    if packages:
        for name, folder in packages.items():
            if not Path(folder).is_dir():
                raise DescriptionError(f"package {name!r}: folder not found: {folder}")
        xd.packages.update_package_cache({k: str(v) for k, v in packages.items()})
    try:
        doc = xd.XacroDoc.from_file(str(p), resolve_packages=False,
                                    subargs={str(k): str(v) for k, v in (args or {}).items()})
        return str(doc.to_urdf_string(use_protocols=False, pretty=False))
    except Exception as e:  # xacro raises bare Exceptions of many kinds: report them as one line
        raise DescriptionError(_message(p, e)) from e
