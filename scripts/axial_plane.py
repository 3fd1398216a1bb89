"""A tube's axial plane from a `granflow cg` fields.h5 (its axial_plane/ group: the fields
averaged over the azimuth about the tube's axis), mirrored about the axis for drawing: one place
for plot_maps.py and plot_study.py."""
import numpy as np


def mirrored_axial_plane(f):
    """x and y (mm), volume fraction, speed and the in-plane velocity (v_x, v_y) of an open
    h5py file holding axial_plane/: x = axis -+ r, the radial velocity pointing away from it."""
    ap = f["axial_plane"]
    r = ap["r"][:] * 1e3
    axis = 0.5 * f.attrs["channel_width_m"] * 1e3

    def mirrored(v):
        return np.concatenate([v[:, ::-1], v], axis=1)

    v = ap["velocity"][:]
    vx = np.concatenate([-v[:, ::-1, 0], v[:, :, 0]], axis=1)
    return (np.concatenate([axis - r[::-1], axis + r]), ap["y"][:] * 1e3,
            mirrored(ap["volume_fraction"][:]), mirrored(ap["speed"][:]),
            np.stack([vx, mirrored(v[:, :, 1])], axis=-1))
