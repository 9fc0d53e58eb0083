"""Vehicle-vehicle contact: which of several vehicles' boxes touch after a physics step (pure).

Each vehicle's collision box is axis-aligned in NED at its centre, as the world's contact model
treats it against the blocks (sim/quadrotor/contact.py); two boxes that touch or overlap on
all three axes are in contact, and a contact is a crash for both.
"""

from collections.abc import Sequence

from sim.vec3 import Vec3


def touching_pairs(centres_ned_m: Sequence[Vec3], half_extents_m: Sequence[Vec3]) -> list[tuple[int, int]]:
    """Every pair (i, j), i < j, of boxes (centre NED m, half extents in ENU x, y, z m) in contact.

    Half extents are in the map's axes, as VehicleParams.box_half_extents_m and the world's contact
    model read them: x is east, y north, z up."""
    pairs = []
    for i in range(len(centres_ned_m)):
        n_i, e_i, d_i = centres_ned_m[i]
        hx_i, hy_i, hz_i = half_extents_m[i]
        for j in range(i + 1, len(centres_ned_m)):
            n_j, e_j, d_j = centres_ned_m[j]
            hx_j, hy_j, hz_j = half_extents_m[j]
            if (abs(n_i - n_j) <= hy_i + hy_j and abs(e_i - e_j) <= hx_i + hx_j
                    and abs(d_i - d_j) <= hz_i + hz_j):
                pairs.append((i, j))
    return pairs
