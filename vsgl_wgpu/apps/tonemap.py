"""Tone maps and automatic exposure for the PNG files, in numpy: the formulas of
wgsl/common/tonemap.wgsl (the demo's present shader), constant for constant, which explains
their origins (ACES: Stephen Hill's fit of the RRT + ODT; AgX: Benjamin Wrensch's minimal AgX).
tests/test_tonemap.py checks that both agree on a ramp. Float images are never tone mapped."""

from __future__ import annotations

import numpy as np

TONEMAPS = ("clamp", "aces", "agx")  # index = the WGSL TONEMAP_* constant

# Rows as Hill writes them: out = M @ v
_ACES_IN = np.array([[0.59719, 0.35458, 0.04823],
                     [0.07600, 0.90834, 0.01566],
                     [0.02840, 0.13383, 0.83777]])
_ACES_OUT = np.array([[1.60475, -0.53108, -0.07367],
                      [-0.10208, 1.10813, -0.00605],
                      [-0.00327, -0.07276, 1.07602]])
# Columns as Wrensch's GLSL mat3 constructors list them: out = M @ v with M = these.T
_AGX_IN = np.array([[0.842479062253094, 0.0423282422610123, 0.0423756549057051],
                    [0.0784335999999992, 0.878468636469772, 0.0784336],
                    [0.0792237451477643, 0.0791661274605434, 0.879142973793104]]).T
_AGX_OUT = np.array([[1.19687900512017, -0.0528968517574562, -0.0529716355144438],
                     [-0.0980208811401368, 1.15190312990417, -0.0980434501171241],
                     [-0.0990297440797205, -0.0989611768448433, 1.15107367264116]]).T
_AGX_MIN_EV, _AGX_MAX_EV = -12.47393, 4.026069

AUTO_KEY = 0.18  # middle grey: Reinhard et al. 2002, "Photographic tone reproduction"
_LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 luminance


def _aces(x: np.ndarray) -> np.ndarray:
    v = x @ _ACES_IN.T
    a = v * (v + 0.0245786) - 0.000090537
    b = v * (0.983729 * v + 0.4329510) + 0.238081
    return np.clip((a / b) @ _ACES_OUT.T, 0.0, 1.0)


def _agx(x: np.ndarray) -> np.ndarray:
    v = np.maximum(x, 1e-10) @ _AGX_IN.T
    t = (np.clip(np.log2(v), _AGX_MIN_EV, _AGX_MAX_EV) - _AGX_MIN_EV) / (_AGX_MAX_EV - _AGX_MIN_EV)
    t2 = t * t
    t4 = t2 * t2
    s = (15.5 * t4 * t2 - 40.14 * t4 * t + 31.96 * t4 - 6.868 * t2 * t + 0.4298 * t2
         + 0.1191 * t - 0.00232)
    return np.clip(np.maximum(s @ _AGX_OUT.T, 0.0) ** 2.2, 0.0, 1.0)


def tone_map(rgb: np.ndarray, operator: str = "clamp") -> np.ndarray:
    """Linear radiance (already × exposure) → linear display values in [0, 1]."""
    x = np.maximum(np.asarray(rgb, np.float64), 0.0)
    if operator == "aces":
        return _aces(x)
    if operator == "agx":
        return _agx(x)
    if operator != "clamp":
        raise ValueError(f"tone map must be one of {', '.join(TONEMAPS)}, got {operator!r}")
    return np.clip(x, 0.0, 1.0)


def srgb_encode(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def auto_exposure(rgb: np.ndarray, key: float = AUTO_KEY) -> float:
    """The exposure that maps the log-average luminance of the lit pixels to `key` (Reinhard et
    al. 2002, eq. 1 with δ = 1e-6). Black pixels (the background: no environment light) are left
    out, else a scene framed in black would be over-exposed; an all-black image gets 1."""
    lum = np.asarray(rgb, np.float64)[..., :3] @ _LUMA
    lit = lum[lum > 0]
    if lit.size == 0:
        return 1.0
    return float(key / np.exp(np.mean(np.log(1e-6 + lit))))


def to_display(rgb: np.ndarray, exposure: float | str = 1.0, operator: str = "clamp") -> np.ndarray:
    """The PNG's pixels: uint8 sRGB of tone_map(exposure × radiance); exposure "auto" is
    auto_exposure of this image."""
    if exposure == "auto":
        exposure = auto_exposure(rgb)
    c = tone_map(np.asarray(rgb, np.float64)[..., :3] * float(exposure), operator)
    return np.round(srgb_encode(c) * 255).astype(np.uint8)


# --- the command line's display options (render and demo) --------------------------------------

def add_display_arguments(parser) -> None:
    """`--tonemap`, and `--exposure auto` besides a number: the settings dataclass generates
    `--exposure` as a float flag (RenderSettings.exposure, the composite's), so its type is
    widened here rather than the dataclass made to hold a string."""
    parser.add_argument("--tonemap", default="clamp", choices=TONEMAPS,
                        help="PNG / window tone map: clamp (exposure, clamp, sRGB), aces (Hill's "
                        "ACES fit) or agx (Wrensch's minimal AgX); float images stay linear "
                        "(default clamp)")
    for action in parser._actions:
        if action.dest == "exposure":
            action.type = _exposure
            action.help = ("display exposure, a number or 'auto' (log-average luminance of the "
                           "lit pixels to 0.18) (default 1.0)")


def _exposure(text: str) -> float | str:
    """'auto' or a finite number (NaN would write black pictures; settings.finite_float)."""
    if text == "auto":
        return text
    from ..core.settings import finite_float

    return finite_float(text)


def display_from_arguments(args) -> tuple[float | str, str]:
    """(exposure or "auto", tone map); an "auto" exposure is taken off `args` so that the
    settings dataclass keeps its numeric default."""
    exposure = args.exposure
    if exposure == "auto":
        args.exposure = None
    return (1.0 if exposure is None else exposure), args.tonemap
