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


def tonemap(rgb: np.ndarray, exposure: float = 1.0) -> np.ndarray:
    """The composite pass's tone map (clamp, sRGB) in numpy, for images made off the GPU."""
    c = np.clip(rgb * exposure, 0.0, 1.0)
    srgb = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.round(srgb * 255).astype(np.uint8)


def save_radiance(out_dir: Path, images: dict[str, np.ndarray], display: np.ndarray | None,
                  exposure: float = 1.0) -> list[Path]:
    """Write NAME.npy, NAME.exr and NAME.png for each float image (total.png from `display`
    when given: the GPU's own tone map); return the paths."""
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
            write_png(png, tonemap(img, exposure))
        written.append(png)
    return written
