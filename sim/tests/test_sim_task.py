"""The whole assembly is solvable in the plant: a ground-truth scripted run (not a controller)
inserts B into A, carries the joined tube to the pedestal and releases it; the success
criteria of docs/architecture.md section 8 hold."""

from pbd_sim.plant import Plant
from pbd_sim.scripted import run_assembly


def test_scripted_assembly_meets_the_success_criteria():
    p = Plant()
    r = run_assembly(p)
    assert r.ik_error < 1e-6
    assert r.inserted_at_release and r.latched
    ins = p.insertion()
    assert ins.depth_ratio >= 0.9 and ins.misalignment_deg <= 2.0  # relative peg-in-hole
    seat = p.seat()
    assert seat.success and abs(seat.height_error) <= 0.003, seat  # absolute peg-in-hole
    assert not p.holding("left") and not p.holding("right")
    assert p.limits.ok, (p.limits.joint_violations, p.limits.torque_violations)
    assert p.limits.velocity_violations == 0
    peaks = p.contacts.peak
    assert 0.0 < peaks[("tube_a", "tube_b")] < 200.0
    assert 0.0 < peaks[("pedestal", "tube_a")] < 200.0
    print("\npeak contact forces [N]:", {"/".join(k): round(v, 1) for k, v in peaks.items()})
