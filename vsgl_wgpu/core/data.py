"""Where the package finds what it ships and where it keeps what it caches; it never reads or
writes the repository's folders by path.

Shipped: the repository's `wgsl/`, `scenes/` and the sweep's measurements (`docs/sweep/*.json`)
are installed as the packages `vsgl_wgpu.wgsl`, `vsgl_wgpu.scenes` and `vsgl_wgpu.sweep`
(`pyproject.toml` maps them), the budget chooser's error model lives in `vsgl_wgpu/data/`;
all are read through `importlib.resources`, in an editable install as in a wheel. Cached: reference images and the like go to the user's cache directory
(`platformdirs`), or to `$VSGL_CACHE_DIR`.
"""

from __future__ import annotations

import os
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

CACHE_ENV = "VSGL_CACHE_DIR"


def shipped(package: str) -> Traversable:
    """The root of one shipped data package: "wgsl", "scenes" or "sweep"."""
    return files(f"vsgl_wgpu.{package}")


def shipped_path(package: str, rel: str) -> Path:
    """A shipped file as a filesystem path (a scene's meshes are found beside it). The package
    is installed as plain files, never zipped (pyproject.toml: zip-safe = false)."""
    return Path(str(shipped(package).joinpath(rel)))


def cache_dir(*parts: str) -> Path:
    """A folder under the user's cache directory, created on first use."""
    root = os.environ.get(CACHE_ENV)
    if root is None:
        import platformdirs

        root = platformdirs.user_cache_dir("vsgl_wgpu")
    path = Path(root, *parts)
    path.mkdir(parents=True, exist_ok=True)
    return path


def scene_path(arg: str | os.PathLike) -> Path:
    """A scene argument as a path: the file if it exists, else the shipped scene of that name
    (`vsgl-wgpu render cornell_box.json` from any directory, after a wheel install)."""
    path = Path(arg)
    if path.exists() or path.is_absolute():
        return path
    candidate = shipped_path("scenes", str(path).removeprefix("scenes/"))
    return candidate if candidate.is_file() else path
