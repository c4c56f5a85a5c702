#!/usr/bin/env python3
"""A training-loop sketch: the engine as a regulariser and a resampler inside the loop.

A stand-in "network" predicts per-vertex offsets for the head template; each step
  * adds the paper's Laplacian regularisation loss and its exact gradient (meshlam.LaplacianLoss,
    built once for the topology, evaluated on the batch);
  * runs the topology correction on the deformed head and resamples a per-vertex feature (here,
    the predicted colour) onto the corrected mesh with P (a scipy CSR matrix; with torch,
    `torch.sparse_csr_tensor(P.indptr, P.indices, P.data, P.shape)` does the same product).
With torch installed the offsets are a torch tensor handed over by DLPack, without a copy.

    python netbridge/python/examples/training_loop.py [--steps N]
"""

import argparse

import numpy as np

import meshlam


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args()

    head = meshlam.load_model("builtin")
    template, faces = head.template, head.faces
    n = head.n_vertices
    loss = meshlam.LaplacianLoss(faces, n_vertices=n)
    try:
        import torch  # noqa: F401

        have_torch = True
    except ImportError:
        have_torch = False

    rng = np.random.default_rng(0)
    weights = np.zeros((n, 3))  # the "network": one free offset per vertex
    hair = head.synthetic_hair_offsets(0.05)
    lr = 0.05
    for step in range(args.steps):
        offsets = hair + weights
        batch = (template + offsets)[None]  # (B=1, N, 3)
        if have_torch:
            import torch

            batch = torch.from_numpy(batch)  # the engine views it through DLPack
        values, grad = loss(batch)
        weights -= lr * np.asarray(grad)[0]  # one gradient step on the regulariser
        corr = meshlam.correct_topology(template + offsets, faces, 0.01, reference=template)
        colour = rng.random((n, 3))
        resampled = corr.provenance @ colour  # per-vertex features follow the new vertices
        assert resampled.shape == (len(corr.vertices), 3)
        print(
            f"step {step}: laplacian loss {float(values[0]):.6f}, "
            f"{n} -> {len(corr.vertices)} vertices, {corr.report['splits']} splits"
        )


if __name__ == "__main__":
    main()
