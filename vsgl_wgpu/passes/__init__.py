"""The frame's passes, one module each; `base` holds the two pass shapes they share."""
