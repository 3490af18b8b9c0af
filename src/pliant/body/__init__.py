"""pliant.body: the ground floor, pure data: ISO/TS 15066 body regions and the plain values a run log stores.

Nothing here imports numba, Pinocchio, MuJoCo or any other pliant layer, so reading a saved log needs only this.
"""
