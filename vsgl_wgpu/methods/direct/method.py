"""Direct light only: the shared frame (G-buffer, RSM as shadow map, direct light) and no
indirect light."""

from ..base import Method

METHOD = Method("direct", "direct light only (indirect = 0)", lambda g, inputs, settings: None,
                needs_rsm=False)
