"""Writing float images (.npy, .exr) and the tone-mapped PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_exr(path: Path, rgb: np.ndarray) -> None:
    """Float32 RGB OpenEXR through the `openexr` package (imageio's FreeImage plugin would
    download a binary at run time, which fails offline)."""
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {"RGB": np.ascontiguousarray(rgb, dtype=np.float32)}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


def read_exr(path: Path) -> np.ndarray:
    import OpenEXR

    with OpenEXR.File(str(path)) as f:
        return np.asarray(f.channels()["RGB"].pixels, dtype=np.float32)


def have_exr() -> bool:
    try:
        import OpenEXR  # noqa: F401
    except ImportError:
        return False
    return True


def write_png(path: Path, rgb8: np.ndarray) -> None:
    import imageio.v3 as iio

    iio.imwrite(path, np.ascontiguousarray(rgb8, dtype=np.uint8))


def tonemap(rgb: np.ndarray, exposure: float | str = 1.0, operator: str = "clamp") -> np.ndarray:
    """The PNG's pixels (apps/tonemap.py): clamp is the composite pass's own tone map."""
    from .tonemap import to_display

    return to_display(rgb, exposure, operator)


def save_radiance(out_dir: Path, images: dict[str, np.ndarray], display: np.ndarray | None,
                  exposure: float | str = 1.0, operator: str = "clamp") -> list[Path]:
    """Write NAME.npy, NAME.exr and NAME.png for each float image (total.png from `display`
    when given: the GPU's own tone map); return the paths. `exposure` "auto" exposes every PNG
    with the total's automatic exposure, so the three pictures compare."""
    if exposure == "auto":
        from .tonemap import auto_exposure

        exposure = auto_exposure(images.get("total", next(iter(images.values()))))
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    exr = have_exr()
    for name, img in images.items():
        img = np.ascontiguousarray(img, dtype=np.float32)
        np.save(out_dir / f"{name}.npy", img)
        written.append(out_dir / f"{name}.npy")
        if exr:
            write_exr(out_dir / f"{name}.exr", img)
            written.append(out_dir / f"{name}.exr")
        png = out_dir / f"{name}.png"
        if name == "total" and display is not None:
            write_png(png, display)
        else:
            write_png(png, tonemap(img, exposure, operator))
        written.append(png)
    return written
