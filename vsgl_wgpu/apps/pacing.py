"""Frame pacing for the demo: which resolution to render at while the view moves, so that a
frame stays within a time target on any adapter (issue #17: VSGL at 320×240 ran at 0.8–0.9 fps
on lavapipe, one second between an input and its picture).

A feedback controller on the measured frame time picks the render scale from a small fixed
ladder (each step halves the pixel count, so one step roughly halves the per-pixel passes' time;
the renderers of the ladder's sizes are built when first needed and kept, never per frame):
- too slow: the median of the last `window` frames over the target steps down one level; a
  median over twice the target steps down after two frames already, by as many levels as
  halvings of the pixel count would bring it to the target (a window far too large for the
  adapter should not cost five frames per level: VSGL's defaults at 320×240 took 270 ms a
  frame on lavapipe, three levels above its 33 ms);
- headroom: when one level up is predicted within `headroom` × the target (the time scaled by
  the pixel count), it steps up.
Frames rendered while refining (the view still: full resolution, the given settings) do not
count: the controller only sees frames of the moving state it controls.
"""

from __future__ import annotations

import math

import numpy as np

LADDER = (1.0, 0.71, 0.5, 0.35, 0.25)  # fractions of the window's side: ½ the pixels per step


class Pacer:
    def __init__(self, target_ms: float, ladder: tuple[float, ...] = LADDER, window: int = 5,
                 headroom: float = 0.7, level: int = 0):
        if not target_ms > 0:
            raise ValueError(f"the frame-time target must be > 0 ms, got {target_ms}")
        self.target_ms, self.ladder, self.window, self.headroom = target_ms, ladder, window, headroom
        self.level = level
        self._ms = np.full(window, math.nan)  # the last frames at this level, a ring
        self._count = 0

    @property
    def scale(self) -> float:
        return self.ladder[self.level]

    def median_ms(self) -> float:
        """The median of the frames measured at this level (nan before the first)."""
        n = min(self._count, self.window)
        return float(np.median(self._ms[:n])) if n else math.nan

    def _set(self, level: int) -> None:
        self.level = level
        self._ms[:] = math.nan
        self._count = 0

    def record(self, frame_ms: float) -> bool:
        """One frame at the current level took `frame_ms`; whether the level changed."""
        self._ms[self._count % self.window] = frame_ms
        self._count += 1
        m = self.median_ms()
        last = len(self.ladder) - 1
        if self.level < last and self._count >= 2 and m > 2 * self.target_ms:
            self._set(min(self.level + math.ceil(math.log2(m / self.target_ms)), last))
            return True
        if self.level < last and self._count >= self.window and m > self.target_ms:
            self._set(self.level + 1)
            return True
        if self.level > 0 and self._count >= self.window:
            up = self.ladder[self.level - 1] / self.scale
            if m * up * up <= self.headroom * self.target_ms:
                self._set(self.level - 1)
                return True
        return False
