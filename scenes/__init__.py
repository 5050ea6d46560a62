"""Shipped data: this folder is installed as a package of vsgl_wgpu (pyproject.toml package-dir), so that
importlib.resources finds it in a wheel and in an editable install alike (vsgl_wgpu/core/data.py)."""
