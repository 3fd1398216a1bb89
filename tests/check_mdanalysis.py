"""Opens a 3D granflow trajectory written with output.slots = by_id in MDAnalysis 2.4 (Debian's
python3-mdanalysis) and checks it against h5py's reading of the same file: the frame count and
times, the box of every frame, the observables paired with each frame, and the positions of
grains followed by their id over the frames. MDAnalysis 2.4 knows no metre: the length unit's
name is registered and the file read with convert_units=False (README, "Open your results in").
Usage: check_mdanalysis.py GRANFLOW_BINARY SCENE WORKDIR"""
import os
import subprocess
import sys
import warnings

import h5py
import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)
import MDAnalysis as mda  # noqa: E402
from MDAnalysis.coordinates.H5MD import H5MDReader  # noqa: E402

binary, scene, workdir = sys.argv[1:4]
os.makedirs(workdir, exist_ok=True)
out = os.path.join(workdir, "mda_3d.h5")
subprocess.run([binary, "run", scene, "-q", "-o", out, "--set", "scene.dimension=3",
                "--set", "contact.stiffness_scale=100", "--set", "run.duration_s=0.32",
                "--set", "output.frame_interval_s=0.02", "--set", "observers.count_interval_s=0.02",
                "--set", "observers.outflow_interval_s=0.02", "--set", "output.slots=by_id",
                "--set", "run.threads=1"], check=True, stdout=subprocess.DEVNULL)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


H5MDReader._unit_translation["length"].setdefault("m", "m")
with h5py.File(out, "r") as f:
    ids = f["particles/all/id/value"][:]
    x = f["particles/all/position/value"][:]
    times = f["particles/all/position/time"][:]
    edges = f["particles/all/box/edges/value"][:]
    count = f["observables/particle_count/value"][:]
u = mda.Universe.empty(ids.shape[1], trajectory=True)
u.load_new(out, format="H5MD", convert_units=False)
check(u.trajectory.n_frames == len(times) == 17, f"frames: {u.trajectory.n_frames}, {len(times)}")
# Grains followed by id: the ones present in the most frames, and one that left.
present = (ids >= 0).sum(axis=0)
followed = [int(g) for g in np.argsort(-present, kind="stable")[:3]]
left = [g for g in range(ids.shape[1]) if ids[0, g] < 0 and (ids[:, g] >= 0).any() and ids[-1, g] < 0]
check(len(left) > 0, "some grain entered and left during the run")
followed += left[:1]
for ts in u.trajectory:
    k = ts.frame
    check(abs(ts.time - times[k]) == 0, f"frame {k}: time {ts.time} vs {times[k]}")
    check(np.allclose(ts.dimensions[:3], np.diag(edges[k]), rtol=1e-6, atol=0),
          f"frame {k}: box {ts.dimensions[:3]}")
    check(ts.data["particle_count"] == count[k] == (ids[k] >= 0).sum(),
          f"frame {k}: particle_count {ts.data['particle_count']}")
    for g in followed:
        # h5py: the slot that holds grain g in frame k, found from the id element.
        slot = np.nonzero(ids[k] == g)[0]
        got = u.atoms.positions[g]  # MDAnalysis: atom index g
        if len(slot) == 0:
            check(np.isnan(got).all(), f"frame {k}: grain {g} absent, yet at {got}")
        else:
            # MDAnalysis holds positions in float32.
            check(np.allclose(got, x[k, slot[0]], rtol=1e-6, atol=1e-9),
                  f"frame {k}: grain {g} at {got}, h5py {x[k, slot[0]]}")

if failures:
    print("MDAnalysis check failed:\n  " + "\n  ".join(failures))
    sys.exit(1)
print(f"MDAnalysis: {u.trajectory.n_frames} frames, grains {followed} followed by id")
