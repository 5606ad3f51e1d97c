"""The full-belief EMD of a tomteach save by POT, for a side-by-side with
`tomteach inspect SAVE --emd-points full`.

For each seat with a model: POT's `ot.emd2` between the model's and the learner's
positive-weight particles (weights normalised), with the geodesic cost
`arccos(clip(A·Bᵀ, -1, 1))` as a dense f64 matrix. Prints the value (to compare with
inspect's `model_emd`) and the seconds for the matrix and for `ot.emd2`.

    python3 -m venv venv && venv/bin/pip install pot numpy
    OMP_NUM_THREADS=1 venv/bin/python benches/pot_full_emd.py SAVE
"""
import json
import sys
import time

import numpy as np
import ot


def live(belief, d):
    w = np.asarray(belief["weights"], dtype=np.float64)
    p = np.asarray(belief["particles"], dtype=np.float64).reshape(-1, d)
    keep = w > 0
    return p[keep], w[keep]


def main(path):
    save = json.load(open(path))
    d = save["settings"]["d"]
    B, wb = live(save["learner"], d)
    total = 0.0
    for k, seat in enumerate(save["seats"]):
        if seat.get("model") is None:
            continue
        A, wa = live(seat["model"], d)
        t0 = time.perf_counter()
        M = np.arccos(np.clip(A @ B.T, -1.0, 1.0))
        t1 = time.perf_counter()
        value = ot.emd2(wa / wa.sum(), wb / wb.sum(), M, numItermax=10**9)
        t2 = time.perf_counter()
        total += t2 - t0
        print(f"seat {k + 1}: {A.shape[0]} x {B.shape[0]}  emd2 = {value!r}  "
              f"matrix {t1 - t0:.2f} s  emd2 {t2 - t1:.2f} s", flush=True)
    print(f"total {total:.2f} s")


if __name__ == "__main__":
    main(sys.argv[1])
