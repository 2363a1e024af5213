#!/usr/bin/python3
"""bench_trainer.py MUSCLE EPOCHS - PyTorch baseline for bench_trainer: the same
network, loss, optimiser and batch as trainer/train.c, on one thread.

Network on normalised data: y = w3 . tanh(W2 tanh(W1 z + b1) + b2) + b3 (float32,
nn.Linear default init), widths as train_auto_hidden (8 / 12 / 16 for 1 / 2 / >= 3
coordinates). Loss per sample: (y - t)^2 + (lambda / nc) sum_k (dy/dz_{c_k} - g_k)^2
over the last nc inputs (the coordinates), mean over the batch, dy/dz by autograd
with create_graph=True, then loss.backward(); Adam lr 1e-3, betas 0.9/0.999, eps
1e-8; batch 64; rows shuffled every epoch with torch.randperm. Normalisation as in
train.c (z = (x - mean)/sd, t = (l - mean_l)/sd_l, g_k = -R_k sd_q / sd_l), here with
mean/sd over all rows used.

The first epoch is a warm-up; samples/s is measured over the remaining EPOCHS - 1
(so EPOCHS >= 2). Throughput is per sample, so --max-samples (a leading subset of
the rows, i.e. whole models) keeps the run short without changing the rate.

--mse: the plain MSE on l_mt only (no derivative term, no create_graph), the
overhead-dominated number for comparison.
"""
import argparse
import sys
import time

import h5py
import numpy as np
import torch


def auto_hidden(ncoord):
    h = 8 if ncoord <= 1 else (12 if ncoord == 2 else 16)
    return h, h


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("muscle")
    ap.add_argument("epochs", type=int, help="epochs incl. one warm-up epoch (>= 2)")
    ap.add_argument("--data", default="data/hamner_default.h5")
    ap.add_argument("--max-samples", type=int, default=0, help="use only the first N rows (0: all)")
    ap.add_argument("--hidden", default="", help="H1,H2 instead of the default widths")
    ap.add_argument("--lambda", dest="lam", type=float, default=1.0, help="weight of the derivative term")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--mse", action="store_true", help="plain MSE on l_mt only")
    a = ap.parse_args()
    if a.epochs < 2:
        ap.error("EPOCHS must be >= 2 (the first is a warm-up)")

    torch.set_num_threads(1)
    torch.manual_seed(1)
    with h5py.File(a.data, "r") as f:
        m = f["muscles/" + a.muscle]
        n = m["inputs"].shape[0]
        if a.max_samples > 0:
            n = min(n, a.max_samples)
        x = m["inputs"][:n]
        out = m["outputs"][:n]
    nin, nc = x.shape[1], out.shape[1] - 1
    nh1, nh2 = auto_hidden(nc)
    if a.hidden:
        nh1, nh2 = (int(v) for v in a.hidden.split(","))

    # Normalisation as train.c (constant inputs keep sd 1).
    mean = x.mean(axis=0)
    sd = x.std(axis=0)
    sd[sd <= 1e-12] = 1.0
    lm, ls = out[:, 0].mean(), out[:, 0].std()
    z = torch.from_numpy(((x - mean) / sd).astype(np.float32))
    t = torch.from_numpy(((out[:, 0] - lm) / ls).astype(np.float32))
    g = torch.from_numpy((-out[:, 1:] * sd[nin - nc:] / ls).astype(np.float32))

    net = torch.nn.Sequential(
        torch.nn.Linear(nin, nh1), torch.nn.Tanh(),
        torch.nn.Linear(nh1, nh2), torch.nn.Tanh(),
        torch.nn.Linear(nh2, 1))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, betas=(0.9, 0.999), eps=1e-8)
    wd = a.lam / nc if nc else 0.0
    B = a.batch

    def epoch():
        perm = torch.randperm(n)
        total = 0.0
        for r in range(0, n, B):
            idx = perm[r:r + B]
            zb, tb = z[idx], t[idx]
            opt.zero_grad()
            if a.mse:
                y = net(zb).squeeze(1)
                loss = ((y - tb) ** 2).mean()
            else:
                zb.requires_grad_(True)
                y = net(zb).squeeze(1)
                dy = torch.autograd.grad(y.sum(), zb, create_graph=True)[0][:, nin - nc:]
                loss = ((y - tb) ** 2 + wd * ((dy - g[idx]) ** 2).sum(dim=1)).mean()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        return total / n

    loss0 = epoch()  # warm-up
    t0 = time.perf_counter()
    for _ in range(a.epochs - 1):
        loss = epoch()
    sec = time.perf_counter() - t0
    rate = n * (a.epochs - 1) / sec
    shape = "%d-%d-%d-1" % (nin, nh1, nh2)
    kind = "mse" if a.mse else "sobolev"
    print("pytorch %s %s: shape %s, %d coordinates, %d samples, %d epochs (+1 warm-up), batch %d, "
          "1 thread: %.0f samples/s (loss %.4g -> %.4g)"
          % (torch.__version__, a.muscle, shape, nc, n, a.epochs - 1, B, rate, loss0, loss))
    print("RESULT torch muscle=%s shape=%s ncoord=%d loss=%s nsample=%d epochs=%d seconds=%.6f rate=%.1f"
          % (a.muscle, shape, nc, kind, n, a.epochs - 1, sec, rate))
    return 0


if __name__ == "__main__":
    sys.exit(main())
