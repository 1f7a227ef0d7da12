"""Array layout and integer codes shared by the far-field kernels."""
H, HU = 0, 1  # rows of q
NG = 2  # ghost cells per side

# Boundary kinds (ints passed to kernels).
WALL, OPEN, DISCHARGE, LEVEL, WAVE, EXTERNAL = 0, 1, 2, 3, 4, 5
BOUNDARY_KINDS = {"wall": WALL, "open": OPEN, "discharge": DISCHARGE,
                  "level": LEVEL, "wave": WAVE, "external": EXTERNAL}
