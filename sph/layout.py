"""The near field's particle layout: kinds, state rows, check codes (one home; ``kernels`` and
``particles`` import them).

State ``S[NV_STATE, capacity]`` (rows below, sorted by cell), work ``SW[NV_WORK, capacity]``
(the next state, unsorted), ``kind`` and ``pid`` (persistent particle number) for both.
"""
# particle kinds (one int8 per slot)
FLUID, WALL, BUFFER, FREE = 0, 1, 2, 3
KIND_NAMES = ("fluid", "wall", "buffer", "free")

# state rows; the first NV_WORK are carried from step to step
# (GRX, GRZ: the renormalised density gradient of the last step, Antuono's diffusion only)
# (NUT: the particle's kinematic viscosity of the last step, the mixing-length model only, or
#  its breaker marker B in [0, 1], the breaking switch's; 0 on a new particle)
X, Z, U, W, RHO, U1, W1, RHO1, ADX, ADZ, DD, LXX, LXZ, LZZ, GRX, GRZ, NUT = range(17)
NV_WORK = 17
P, PR, IRHO = 17, 18, 19  # pressure, p/rho^2 and 1/rho, derived each step
NV_STATE = 20

# check() codes
OK, NOT_FINITE, LEFT_WALL, RIGHT_WALL, BED, DENSITY = 0, 1, 2, 3, 4, 5
CHECK_NAMES = ("ok", "not finite", "crossed the left wall", "crossed the right wall",
               "crossed the bed", "density out of range")

GAMMA = 7.0
