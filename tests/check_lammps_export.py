"""The LAMMPS bridge (issue 14), end to end: `granflow export lammps` writes a deck for
tests/data/lammps_export/small_dense.ini (a pile forms above a 10 mm exit fed 1500 grains/s),
Debian's LAMMPS runs it, and granflow runs the same scene. Checks, each with its tolerance:
  - both achieve the scene's inflow (LAMMPS: atoms + deleted over time) within 1 %, and LAMMPS's
    fix deposit never gave up on a grain;
  - the outflow rate over the second half of the run (10 blocks, standard error of the block
    mean) agrees within 3 combined standard errors: the exit-limited (dense) outflow depends on
    the contact law, so this tests the law, wall and exit mapping, not only the inflow;
  - granflow cg reads LAMMPS's dump with no --dt (the time step and channel from the
    DUMP.granflow sidecar), fields.h5 records the scene's channel, and the pile's packing
    fraction above the exit agrees with granflow's within 3 combined standard errors (each the
    mean of its cells' block standard errors, an upper bound on the region mean's);
  - granflow fit pile takes the exit width from the sidecar;
  - in 3D (a 10 mm deep channel, 0.3 s) the grains removed agree within 3 Poisson errors.
Usage: check_lammps_export.py GRANFLOW_BINARY SOURCE_DIR WORKDIR"""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

binary, source, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
scene = os.path.join(source, "tests/data/lammps_export/small_dense.ini")
deck = os.path.join(work, "deck")
env = dict(os.environ, OMP_NUM_THREADS="1")
failures = []
DURATION_S, RATE_PER_S, BLOCKS = 0.8, 1500.0, 10


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(*args, cwd=None):
    r = subprocess.run(list(args), cwd=cwd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(args)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    return r


exported = run(binary, "export", "lammps", scene, "-o", deck)
check("friction" in exported.stderr, "export lists the friction mapping as a difference")
for name in ("in.granflow", "grain.mol", "scene.ini", "dump.lammpstrj.granflow"):
    check(os.path.isfile(os.path.join(deck, name)), f"export wrote {name}")
run("lmp", "-in", "in.granflow", "-log", "log.lammps", "-screen", "none", cwd=deck)
trajectory = os.path.join(work, "granflow.h5")
run(binary, "run", scene, "-o", trajectory, "--set", "run.threads=1", "-q")

# LAMMPS's thermo rows: time, atoms present, atoms deleted below the exit so far.
rows, on, deposit_failures = [], False, 0
for line in open(os.path.join(deck, "log.lammps")):
    deposit_failures += "deposition was unsuccessful" in line
    if line.startswith("Step Time Atoms f_outflow"):
        on = True
    elif on and line.startswith("Loop time"):
        on = False
    elif on and len(line.split()) == 4 and line.split()[0].isdigit():
        rows.append([float(v) for v in line.split()[1:]])
lmp = np.array(rows)
lmp_t, lmp_n, lmp_out = lmp[:, 0], lmp[:, 1], lmp[:, 2]
check(deposit_failures == 0, f"LAMMPS inserted every grain ({deposit_failures} deposit failures)")
lmp_inflow = (lmp_n[-1] + lmp_out[-1]) / lmp_t[-1]
check(abs(lmp_inflow / RATE_PER_S - 1) < 0.01, f"LAMMPS inflow {lmp_inflow:.1f} /s vs 1500")

with h5py.File(trajectory) as f:
    gf_t = f["series/removed_count/time"][()]
    gf_out = f["series/removed_count/value"][()]
    gf_inserted = f["series/inserted_count/value"][-1]
gf_inflow = gf_inserted / gf_t[-1]
check(abs(gf_inflow / RATE_PER_S - 1) < 0.01, f"granflow inflow {gf_inflow:.1f} /s vs 1500")


def block_rate(times, cumulative):
    edges = np.linspace(DURATION_S / 2, DURATION_S, BLOCKS + 1)
    c = np.interp(edges, times, cumulative)
    r = np.diff(c) / np.diff(edges)
    return r.mean(), r.std(ddof=1) / np.sqrt(BLOCKS)


lr, le = block_rate(lmp_t, lmp_out)
gr, ge = block_rate(gf_t, gf_out)
check(abs(lr - gr) < 3 * np.hypot(le, ge),
      f"outflow over the second half: LAMMPS {lr:.0f} +- {le:.0f} /s, granflow {gr:.0f} +- "
      f"{ge:.0f} /s (limit 3 combined errors = {3 * np.hypot(le, ge):.0f} /s)")
check(max(lr, gr) < 0.7 * RATE_PER_S, "the flow is exit-limited (outflow < 0.7 inflow): dense")

# Coarse-grained, on the same grid and window: the pile above the exit.
window = ["--lo", "0,0", "--hi", "0.04,0.1", "--from", "0.59", "--to", "0.8"]
fields = {}
for name, path in (("lammps", os.path.join(deck, "dump.lammpstrj")), ("granflow", trajectory)):
    out = os.path.join(work, name + "_fields.h5")
    run(binary, "cg", path, *window, "-o", out)
    with h5py.File(out) as f:
        key = "volume_fraction" if "volume_fraction" in f["fields"] else "area_fraction"
        # rows y = 2..29 mm, columns x = 5..34 mm: the pile's core above the exit
        mean = f[f"fields/{key}/mean"][2:30, 5:35]
        err = f[f"fields/{key}/stderr"][2:30, 5:35]
        fields[name] = (float(mean.mean()), float(err.mean()), dict(f.attrs))
(pl, el, attrs), (pg, eg, _) = fields["lammps"], fields["granflow"]
check(attrs.get("exit_lo_x_m") == 0.015 and attrs.get("exit_hi_x_m") == 0.025 and
      attrs.get("channel_width_m") == 0.04,
      "fields.h5 of the LAMMPS dump records the scene's channel (from the sidecar)")
check(pl > 0.6 and pg > 0.6, f"a dense pile in both (packing {pl:.3f}, {pg:.3f})")
check(abs(pl - pg) < 3 * np.hypot(el, eg),
      f"pile packing fraction: LAMMPS {pl:.3f} +- {el:.3f}, granflow {pg:.3f} +- {eg:.3f}")

pile = run(binary, "fit", "pile", os.path.join(deck, "dump.lammpstrj"), "--speed", "1.7",
           "--from", "0.3")
check("D = 10 mm" in pile.stdout, "fit pile takes the exit (D = 10 mm) from the sidecar")

# 3D: the same channel 10 mm deep, 0.3 s; the grains removed by then agree within 3 Poisson
# errors of the two counts.
three_d = ["--set", "scene.dimension=3", "--set", "channel.depth_m=0.01", "--set",
           "run.duration_s=0.3"]
deck3 = os.path.join(work, "deck3")
run(binary, "export", "lammps", scene, *three_d, "-o", deck3)
check("zplane 0 0.01" in open(os.path.join(deck3, "in.granflow")).read(),
      "the 3D deck has front and back walls")
run("lmp", "-in", "in.granflow", "-log", "log.lammps", "-screen", "none", cwd=deck3)
removed3 = None
for line in open(os.path.join(deck3, "log.lammps")):
    p = line.split()
    if len(p) == 4 and p[0].isdigit():
        removed3 = float(p[3])
gf3 = run(binary, "run", scene, *three_d, "-o", os.path.join(work, "g3.h5"), "--set",
          "run.threads=1", "-q").stdout
gf_removed3 = float(gf3.split("inserted, ")[1].split()[0])
check(removed3 > 50 and abs(removed3 - gf_removed3) < 3 * np.sqrt(removed3 + gf_removed3),
      f"3D: removed by 0.3 s: LAMMPS {removed3:.0f}, granflow {gf_removed3:.0f}")
cg3 = run(binary, "cg", os.path.join(deck3, "dump.lammpstrj"), "--from", "0.2", "-o",
          os.path.join(work, "fields3.h5"))
with h5py.File(os.path.join(work, "fields3.h5")) as f:
    check(f["fields/number_density/mean"].ndim == 3 and f.attrs["channel_dimension"] == 3,
          "granflow cg reads the 3D dump as 3D, with its channel")

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
print("all checks passed")
