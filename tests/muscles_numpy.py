#!/usr/bin/python3
"""muscles_numpy.py MODEL.osim SHARED IN.tsv OUT.tsv GEOM.tsv ZERO.tsv GENERIC.tsv GAIT

An independent evaluation of `optimizer muscles` (predictive-simulation.md
3.2-3.3, 4, 5) in numpy: muscle parameters and body masses read from the .osim
with xml.etree, sigma and slow-twitch ratios, joint-limit parameters from the
shared tables, the networks' geometry from `trainer eval` (GEOM: the rows' q
and factors; ZERO: q = 0 with the rows' factors; GENERIC: q = 0, factors 1),
every formula written out here. Prints the largest relative difference per
output kind and exits 1 if any exceeds 1e-9 (relative to max(1, |value|))."""
import sys
import xml.etree.ElementTree as ET

import numpy as np

model, shared, inp, outp, geomp, zerop, genp, gait = sys.argv[1:9]


def table(path):
    with open(path) as f:
        rows = [l.rstrip("\n").split("\t") for l in f if l.strip() and not l.startswith("#")]
    head = rows[0]
    return head, [dict(zip(head, r)) for r in rows[1:]]


root = ET.parse(model).getroot()
muscles, params = [], {}
for m in root.find(".//ForceSet/objects"):
    if not m.tag.endswith("Muscle"):
        continue
    name = m.get("name")
    muscles.append(name)
    params[name] = {k: float(m.find(k).text) for k in
                    ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                     "pennation_angle_at_optimal")}
masses = {b.get("name"): float(b.find("mass").text) for b in root.find(".//BodySet/objects")}
_, mp = table(shared + "/reference/muscle_parameters.tsv")
sigma = {r["muscle"]: 1e6 * float(r["specific_tension_MPa"]) for r in mp}
slow = {r["muscle"]: float(r["slow_twitch_ratio"]) for r in mp}
_, jl = table(shared + "/reference/joint_limit_torques.tsv")
limits = {r["coordinate"]: [float(r[k]) for k in ("k1", "k2", "k3", "k4", "theta_lower", "theta_upper")] for r in jl}

_, rows = table(inp)
ohead, outs = table(outp)
_, geom = table(geomp)
_, zero = table(zerop)
_, gen = table(genp)


def col(r, key, default):
    return float(r[key]) if key in r else default


B = [(0.814483478343008, 1.05503342897057, 0.162384573599574, 0.0633034484654646),
     (0.433004984392647, 0.716775413397760, -0.0299471169706956, 0.200356847296188),
     (0.1, 1.0, 0.5 * np.sqrt(0.5), 0.0)]
worst = {}


def compare(kind, got, want):
    e = abs(got - want) / max(1.0, abs(want))
    worst[kind] = max(worst.get(kind, 0.0), e)


bodies = [b for b in masses if b != "ground"]
m0 = sum(masses[b] for b in bodies)
k_spring, d_spring = (40.0, 0.4) if gait == "sprint" else (25.0, 1.9)
for i, r in enumerate(rows):
    o, g, z = outs[i], geom[i], zero[i]
    fac = {b: [col(r, "scale.%s.%s" % (b, a), 1.0) for a in "xyz"] for b in bodies}
    k_mass = sum(masses[b] * np.prod(fac[b]) for b in bodies) / m0
    torque = {}
    total_rate = 0.0
    for m in muscles:
        p = params[m]
        lam = float(z[m + ".length"]) / float(gen[0][m + ".length"])
        lmt = float(g[m + ".length"])
        arms = {k[len(m) + len(".moment_arm."):]: float(v) for k, v in g.items() if k.startswith(m + ".moment_arm.")}
        vmt = -sum(R * col(r, c + ".speed", 0.0) for c, R in arms.items())
        a = col(r, m + ".activation", 0.1)
        ft = col(r, m + ".tendon_force", 0.1)
        dft = col(r, m + ".tendon_force_rate", 0.0)
        cm = col(r, m + ".volume_factor", 1.0)
        lopt, lts = lam * p["optimal_fiber_length"], lam * p["tendon_slack_length"]
        vmax = 10 * lopt
        fiso = p["max_isometric_force"] * k_mass * cm / lam
        ltn = np.log(5 * (ft + 0.25)) / 35 + 0.995
        lt = lts * ltn
        w = lopt * np.sin(p["pennation_angle_at_optimal"])
        lm = np.sqrt((lmt - lt) ** 2 + w ** 2)
        lmn = lm / lopt
        ca = (lmt - lt) / lm
        vt = lts * dft / (0.2 * 35 * np.exp(35 * (ltn - 0.995)))
        vm = (vmt - vt) * ca
        vmn = vm / vmax
        fl = sum(b1 * np.exp(-0.5 * (lmn - b2) ** 2 / (b3 + b4 * lmn) ** 2) for b1, b2, b3, b4 in B)
        zz = -8.14915604347525 * vmn - 0.374121508647863
        fv = -0.318323436899127 * np.log(zz + np.sqrt(zz * zz + 1)) + 0.885644059915004
        fpas = (np.exp(4 * (lmn - 1) / 0.6) - 1 + 0.995172050006169) / 53.5981500331442
        fact = a * fl * fv + 0.01 * vmn
        res = (fact + fpas) * ca - ft
        V0 = p["max_isometric_force"] * p["optimal_fiber_length"] / sigma[m]
        mass = 1059.7 * k_mass * cm * V0
        us, uf = slow[m] * np.sin(np.pi * a / 2), (1 - slow[m]) * (1 - np.cos(np.pi * a / 2))
        A = mass * (40 * us + 133 * uf)
        M = mass * lmn * (74 * us + 111 * uf)
        Fa, Fp = fact * fiso, fpas * fiso
        Ftot = Fa + Fp
        pp = 0.5 + 0.5 * np.tanh(10 * vm)
        Fi = a * fiso * fl
        al = (0.16 * Fi + 0.18 * Ftot) * (1 - pp) + 0.157 * Ftot * pp
        S = -al * vm
        W = -Fa * vm * (1 - pp)
        E0 = A + M + S + W
        S = S - E0 * (0.5 + 0.5 * np.tanh(-10 * E0))
        h = (A + M + S) / mass
        h = h + (1 - h) * (0.5 + 0.5 * np.tanh(10 * (1 - h)))
        edot = h * mass + W
        total_rate += edot
        for kind, val in (("fiber_length", lm), ("fiber_velocity", vm), ("tendon_force", ft * fiso),
                          ("equilibrium_residual", res), ("metabolic_rate", edot)):
            compare(kind, float(o[m + "." + kind]), val)
        for c, R in arms.items():
            torque[c] = torque.get(c, 0.0) + R * ft * fiso
    compare("metabolic_rate (total)", float(o["metabolic_rate"]), total_rate)
    for key in o:
        if not key.endswith(".muscle_torque"):
            continue
        c = key[: -len(".muscle_torque")]
        q, qd = col(r, c, 0.0), col(r, c + ".speed", 0.0)
        mt = torque.get(c, 0.0)
        pas = 0.0
        if c in limits:
            k1, k2, k3, k4, lo, up = limits[c]
            pas = k1 * np.exp(k2 * (q - up)) + k3 * np.exp(k4 * (q - lo)) - 0.1 * qd
        mtp = c.startswith("mtp_angle")
        if mtp:
            pas += -k_spring * q - d_spring * qd
        compare("muscle_torque", float(o[key]), mt)
        compare("passive_torque", float(o[c + ".passive_torque"]), pas)
        compare("total_torque", float(o[c + ".total_torque"]), pas + (0.0 if mtp else mt))

bad = False
for kind, e in sorted(worst.items()):
    print("%-24s max relative difference %.2e" % (kind, e))
    bad |= e > 1e-9
print("%d rows, %d muscles: %s" % (len(rows), len(muscles), "FAIL" if bad else "ok"))
sys.exit(1 if bad else 0)
