"""The vertex gas's image sum (issue 31, item 4a) at a box narrower than twice the range: the
refusal without images, the energy with them (the running sum against a full recomputation), and
the cost per sweep against the minimum image. The potential is a stand-in (an anisotropic
Gaussian V2 of range 10 ⟨|f|⟩, amplitude 1.2 k_BT), not a point's g2 potential; μ is the
shipped N = 500 study's μ_obs at (0.70, 1σ0), the box the supplement's σ = 15.

    python studies/vertexgas_images.py [--smoke]
"""

import sys
import time

import _smoke

from forcespace.errors import ParameterError
from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas


def main(argv=None):
    # --smoke: 60 vertices instead of 750 (the box, and so the refusal, does not depend on N_v)
    smoke = _smoke.requested(sys.argv[1:] if argv is None else argv)
    pot = PairPotential.anisotropic_gaussian(1.2, 4.0, 1.5, 0.7, 10.0, h_hc=0.02, h_co=10.0)
    mu, nv = 0.8574084277453351, 60 if smoke else 750
    try:
        VertexGas(pot, mu, nv, sigma_box=15.0, seed=1)
    except ParameterError as e:
        print("without images:", e)
    for m, images in ((mu, True), (0.45, False), (0.45, True)):
        vg = VertexGas(pot, m, nv, sigma_box=15.0, seed=1, images=images, box_every=0, threads=1)
        e0 = vg.energy
        vg.run(2, sample_every=1, progress=False)
        t = time.perf_counter()
        vg.run(10, sample_every=10, progress=False)
        dt = (time.perf_counter() - t) / 10
        print(
            f"mu {m:.4f} images={images}: U0 = {e0:.6g} k_BT, full {vg.full_energy():.6g} vs incremental "
            f"{vg.energy:.6g}, {dt * 1e3:.1f} ms per sweep"
        )


if __name__ == "__main__":
    main()
