"""The dashpot's share of the contact forces in snapshots: zero off contact, the rest of the
contact force is the springs' (the normal spring pushes j away, Coulomb bounds the tangential
spring), and it survives the results file."""

import numpy as np

import forcespace as fs
from forcespace import io, store


def test_snapshot_holds_the_dashpot_share_of_contact_forces(tmp_path):
    path = tmp_path / "r.h5"
    r = fs.simulate(
        phi=0.78, stress=10.0, n=60, strain=0.05, snapshot_strains=[0.04], seed=1, progress=False, results=path
    )
    s = r.snapshots[0]
    contact = s.contact_state > 0
    assert contact.sum() > 5
    assert np.all(s.contact_dashpot[~contact] == 0.0)
    d = s.pair_vectors()
    n = d / np.linalg.norm(d, axis=1)[:, None]
    spring = s.forces["contact_normal"] + s.forces["contact_tangential"] - s.contact_dashpot
    fn = np.einsum("mk,mk->m", spring, n)
    ft = np.linalg.norm(spring - fn[:, None] * n, axis=1)
    assert np.all(fn[contact] > 0), "the normal spring pushes j away from i"
    assert np.all(ft[contact] <= fn[contact] * (1 + 1e-9)), "Coulomb (mu_f = 1) on the springs"
    assert np.abs(s.contact_dashpot[contact]).max() > 0
    with io.open_results(path, "r") as f:
        g = io.point_group(f, 0.78, 10.0)["simulation"]["snapshots"]
        back = store.read_snapshot(g[store.list_snapshots(g)[0]])
    np.testing.assert_array_equal(back.contact_dashpot, s.contact_dashpot)
