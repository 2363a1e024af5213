#!/usr/bin/python3
"""coordinate_rule.py - add_mag2's networks before and after the coordinate
rule changed (issue 10): l_mt and moment-arm RMSE against the native
geometry on random poses where every coordinate of the hip moves together
(uniform in the running ranges) and random scale factors U(0.8, 1.2).

  /usr/bin/python3 bench/coordinate_rule.py [--rows 5000] [--old COMMIT]

"before": the networks committed at COMMIT (default 8385c84, trained under
the paper's rule: inputs without hip_rotation), evaluated with numpy from
the file (weights/README.md formula); "after": weights/Hamner_modified/
through `trainer eval`; reference: `sampler eval` (core geometry, equal to
OpenSim 4.3 to 5e-15 m). Run from the repository root after the build."""
import argparse, math, os, subprocess, sys, tempfile

import h5py
import numpy as np

DEG = math.pi / 180
RANGES = {"hip_flexion": (-30, 70), "hip_adduction": (-20, 20), "hip_rotation": (-20, 35)}


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def old_network(commit, muscle, tmp):
    path = os.path.join(tmp, f"{muscle}.old.h5")
    with open(path, "wb") as f:
        f.write(subprocess.run(["git", "show", f"{commit}:weights/Hamner_modified/{muscle}.h5"],
                               check=True, capture_output=True).stdout)
    with h5py.File(path, "r") as f:
        net = {k: np.asarray(f[k][()], dtype=float) for k in
               ("in_mean", "in_scale", "out_mean", "out_scale", "w1", "b1", "w2", "b2", "w3", "b3")}
        net["inputs"] = [text(s) for s in f["input_names"][()]]
    return net


def old_length(net, row):
    z = (np.array([row[n] for n in net["inputs"]]) - net["in_mean"]) / net["in_scale"]
    h2 = np.tanh(net["w2"] @ np.tanh(net["w1"] @ z + net["b1"]) + net["b2"])
    return net["out_mean"].item() + net["out_scale"].item() * (np.ravel(net["w3"]) @ h2 + net["b3"].item())


def read_tsv(path):
    lines = open(path).read().split("\n")
    head = lines[0].split("\t")
    rows = [list(map(float, l.split("\t"))) for l in lines[1:] if l]
    return head, np.array(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=5000)
    ap.add_argument("--old", default="8385c84")
    ap.add_argument("--seed", type=int, default=10)
    a = ap.parse_args()
    shared = os.environ.get("MSK_SHARED", "../shared")
    model = f"{shared}/models/Hamner_modified.osim"
    rng = np.random.default_rng(a.seed)
    with tempfile.TemporaryDirectory() as tmp:
        cols, data = [], []
        for side in "rl":
            for c, (lo, hi) in RANGES.items():
                cols.append(f"{c}_{side}")
                data.append(rng.uniform(lo * DEG, hi * DEG, a.rows))
            for body in ("pelvis", f"femur_{side}"):
                for ax in "xyz":
                    if body == "pelvis" and side == "l":
                        continue
                    cols.append(f"scale.{body}.{ax}")
                    data.append(rng.uniform(0.8, 1.2, a.rows))
        data = np.array(data).T
        inp = os.path.join(tmp, "in.tsv")
        with open(inp, "w") as f:
            f.write("\t".join(cols) + "\n")
            for r in data:
                f.write("\t".join(repr(float(v)) for v in r) + "\n")
        muscles = "add_mag2_r,add_mag2_l"
        ref = os.path.join(tmp, "ref.tsv")
        new = os.path.join(tmp, "new.tsv")
        with open(ref, "w") as f:
            subprocess.run(["build/sampler/sampler", "eval", "--model", model, "--input", inp,
                            "--muscles", muscles], check=True, stdout=f)
        with open(new, "w") as f:
            subprocess.run(["build/trainer/trainer", "eval", "--weights", "weights/Hamner_modified",
                            "--input", inp, "--muscles", muscles, "--strict"], check=True, stdout=f)
        rh, rv = read_tsv(ref)
        nh, nv = read_tsv(new)
        print(f"{a.rows} random poses, hip_flexion, hip_adduction and hip_rotation moving together in "
              f"the running ranges, factors U(0.8, 1.2), seed {a.seed}")
        print("muscle\tinputs before\tl_mt RMSE before (mm)\tinputs after\tl_mt RMSE after (mm)\t"
              "hip_rotation moment arm: reference |R| median / max (mm), after RMSE (mm)")
        for m in muscles.split(","):
            net = old_network(a.old, m, tmp)
            rows = [dict(zip(cols, r)) for r in data]
            lref = rv[:, rh.index(f"{m}.length")]
            lold = np.array([old_length(net, r) for r in rows])
            lnew = nv[:, nh.index(f"{m}.length")]
            rot = f"{m}.moment_arm.hip_rotation_{m[-1]}"
            rref = rv[:, rh.index(rot)]
            rnew = nv[:, nh.index(rot)]
            rmse = lambda e: 1e3 * math.sqrt(float(np.mean(e ** 2)))
            with h5py.File(f"weights/Hamner_modified/{m}.h5", "r") as f:
                nin_new = len(f["input_names"][()])
            print(f"{m}\t{len(net['inputs'])}\t{rmse(lold - lref):.3f}\t{nin_new}\t"
                  f"{rmse(lnew - lref):.3f}\t{1e3 * np.median(abs(rref)):.2f} / {1e3 * np.max(abs(rref)):.2f}, "
                  f"{rmse(rnew - rref):.3f}")


if __name__ == "__main__":
    sys.exit(main())
