"""Per-flap-span cost of a sweep's periodic plants: shared against unshared step maps.

The plants of one rotor and flight condition share the flap-independent block of their step
maps (:class:`hhc.models.ltp.SharedBlock`, seeded by the rotor file's flaps).  Timed here, in
CPU time (``time.process_time``), best of 4 runs interleaved with the baseline of
``bench_sweep.py`` (one open-loop ``control.forced_response`` over 500 revolutions x 64 steps):

* ``build``: the LTI and the periodic plant of a span (``make_plant``, ``PeriodicPlant.of``);
* ``shared``: its discretization with the kept block (what a sweep pays per span);
* ``unshared``: its own full discretization.

Run: ``python benchmarks/bench_span_maps.py`` (about 20 s).
"""

from __future__ import annotations

import time

from bench_sweep import _baseline

from hhc.core.discrete import discretize, shared_block
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.models import FlightCondition, build_model, rotor_structure

SPANS = [[0.35 + 0.05 * k, 0.55 + 0.05 * k] for k in range(8)]


def main(mu: float = 0.3, repeat: int = 4) -> dict:
    st = rotor_structure("ch47-model")
    base = _baseline()
    best = {"baseline": 9e9, "build": 9e9, "shared": 9e9, "unshared": 9e9}
    for r in range(repeat):
        fl = FlightCondition(mu=mu, ct_sigma=0.1 + 1e-6 * r)  # nothing kept from a run before
        seed = PeriodicPlant.of(make_plant(build_model(st, fl), actuators="both"))
        block = shared_block(seed)
        discretize(seed, 64, shared=block)
        block.seeding = False
        best["baseline"] = min(best["baseline"], base()[1])
        c = time.process_time()
        plants = [
            PeriodicPlant.of(make_plant(build_model(st, fl, flaps=[s]), actuators="both"))
            for s in SPANS
        ]
        best["build"] = min(best["build"], (time.process_time() - c) / len(SPANS))
        for key in ("shared", "unshared"):
            c = time.process_time()
            for p in plants:
                discretize(p, 64, shared=block if key == "shared" else None)
            best[key] = min(best[key], (time.process_time() - c) / len(SPANS))
    b = best["baseline"]
    print(f"baseline  {1e3 * b:7.2f} ms CPU (one forced response)")
    for k in ("build", "shared", "unshared"):
        v = best[k]
        print(f"{k:9s} {1e3 * v:7.2f} ms CPU per span  {v / b:.4f} x baseline")
    return best


if __name__ == "__main__":
    main()
