"""Chapter 6 on the generated quadrupeds (cagelab.geometry.creatures): the dog as source,
the dachshund (other proportions) and the ring dog (a handle: genus 1) as targets, with
their shipped automatic cages. Corresponding points come from the shared skeleton: two
samples per bone (``bone_samples``), the same labels on the target (``at_labels``).

Tolerances: rigid motions and the rest pose exact (1e-8 of the size), whatever the
target's topology; the dog given as its surface, its tetrahedral volume or 3,000 points
inside it fits a rigid motion with the same map (1e-8) and a gallop with maps that move
the target alike within the largest of their fitting errors (seen 0.002-0.021 against
0.017-0.031); the gallop transferred to a target is near the target's own gallop (its
skinning with the same joint rotations): largest distance 0.08 of the size (seen 0.032 and
0.048), mean 0.03 (seen 0.015, 0.018), Jacobians at the corresponding points with
sigma_max / sigma_min <= 1.15 (seen 1.10); the dog's joints as marks carry its bone
samples to the dachshund's within 0.03 of the size (seen 0.008), left (+y) staying left.
"""
import numpy as np
import pytest

from cagelab.geometry import creatures
from cagelab.grading.checks import PropertyFailure, call, check_all, check_close

from .helpers import cached, fit, mapped, rigid_motion, size, transfer

ex = pytest.mark.exercise
PER_BONE = 2


def dog():
    return creatures.creature("dog")


def dog_source(impl, points=None, key="surface"):
    """The dog's source state (its shipped cage, two samples per bone), from its surface
    vertices or from other points of the dog."""
    c = dog()
    samples, _ = creatures.bone_samples(c, PER_BONE)
    P = c["V"] if points is None else points
    return cached(impl, ("dog source", key),
                  lambda: call(impl.transfer.prepare_source, *creatures.creature_cage("dog"), P, samples))


def creature_target(impl, name):
    """(creature, target state, cage): the corresponding points are the dog's bone samples'
    labels on this creature."""
    c = creatures.creature(name)
    _, labels = creatures.bone_samples(dog(), PER_BONE)
    Vc, Fc = creatures.creature_cage(name)
    target = cached(impl, ("creature target", name),
                    lambda: call(impl.transfer.prepare_target, Vc, Fc, creatures.at_labels(c, labels)))
    return c, target, Vc, Fc


@ex("6.6", points=0.5)
def test_rigid_motions_whatever_the_topology(impl):
    """The dog at rest and moved rigidly: the dachshund and the ring dog (genus 1) stay put,
    then move by the same rigid motion (1e-8 of the size); every 4th vertex checked."""
    c = dog()
    source = dog_source(impl)
    Q, t = rigid_motion(7)
    for name in ("dachshund", "ring_dog"):
        target_creature, target, Vc, Fc = creature_target(impl, name)
        P = target_creature["V"][::4]
        for what, V_posed, want in (("rest", c["V"], P), ("rigid motion", c["V"] @ Q.T + t, P @ Q.T + t)):
            At, Bt = transfer(impl, source, target, *fit(impl, source, V_posed)[:2])
            check_close(f"the dog's {what} carried to the {name}", mapped(impl, P, Vc, Fc, At, Bt) / size(P),
                        want / size(P), 1e-8, points=P)


@ex("6.6", points=0.5)
def test_the_gallop_reaches_the_targets_own_gallop(impl):
    """The dog's gallop carried to the dachshund and the ring dog lands near their own gallop
    (skinned with the same joint rotations): largest distance 0.08 of the size, mean 0.03;
    near-rigid Jacobians at the corresponding points (sigma_max / sigma_min <= 1.15)."""
    source = dog_source(impl)
    A, B, _ = fit(impl, source, creatures.pose(dog(), "gallop"))
    for name in ("dachshund", "ring_dog"):
        target_creature, target, Vc, Fc = creature_target(impl, name)
        P = target_creature["V"][::4]
        At, Bt = transfer(impl, source, target, A, B)
        want = creatures.pose(target_creature, "gallop", points=P)
        distance = np.linalg.norm(mapped(impl, P, Vc, Fc, At, Bt) - want, axis=1) / size(P)
        check_close(f"the {name}'s transferred gallop near its own (largest distance)", distance[:, None],
                    0.0, 0.08, points=P)
        check_close(f"the {name}'s transferred gallop near its own (mean distance)",
                    np.array([distance.mean()]), 0.0, 0.03)
        points = target["vhm"]["rigid_points"]
        g_phi, g_psi = call(impl.vhm.green_gradients, points, Vc, Fc)
        J = np.einsum("ia,pib->pab", At, g_phi) + np.einsum("ja,pjb->pab", Bt, g_psi)
        s = np.linalg.svd(J, compute_uv=False)
        ratio = s[:, 0] / s[:, 2]
        check_all(f"near-rigid Jacobians in the {name}: sigma_max / sigma_min <= 1.15", ratio <= 1.15, ratio,
                  points=points)


@ex("6.3", points=0.5)
def test_surface_volume_and_points_give_the_same_map(impl):
    """The dog as its surface, its tetrahedral volume's vertices or 3,000 points inside it:
    a rigid motion gives the same map (1e-8 of the size), and the gallop (skinned on each)
    maps that move the dachshund alike, within the largest of the three fitting errors."""
    c = dog()
    V_volume, _ = creatures.creature_volume("dog")
    V_points = creatures.creature_points("dog", 3000)
    Q, t = rigid_motion(8)
    _, target, Vc, Fc = creature_target(impl, "dachshund")
    P = creatures.creature("dachshund")["V"][::4]
    maps, moved, errors = {}, {}, {}
    for key, points in (("surface", c["V"]), ("volume", V_volume), ("points", V_points)):
        source = dog_source(impl, points, key)
        A, B, _ = fit(impl, source, points @ Q.T + t)
        maps[key] = np.vstack([A, B])
        A, B, errors[key] = fit(impl, source, creatures.pose(c, "gallop", points=points))
        moved[key] = mapped(impl, P, Vc, Fc, *transfer(impl, source, target, A, B))
    L = size(c["V"])
    for key in ("volume", "points"):
        check_close(f"a rigid motion of the dog's {key} gives the surface's map", maps[key] / L,
                    maps["surface"] / L, 1e-8)
    worst = max(errors.values())
    for key in ("volume", "points"):
        gap = np.linalg.norm(moved[key] - moved["surface"], axis=1)
        check_close(f"the gallop fitted on the dog's {key} moves the dachshund as the surface's does, within "
                    f"the largest fitting error {worst / L:.3g} of the size", gap[:, None] / L, 0.0, worst / L,
                    points=P)


@ex("6.5", points=0.5)
def test_the_dogs_joints_carry_it_to_the_dachshund(impl):
    """The dog's 19 joints marked on the dachshund: the dog's bone samples land within 0.03 of
    the size of the dachshund's (the exact correspondence, from the labels), and no sample
    changes sides (left is +y)."""
    c, d = dog(), creatures.creature("dachshund")
    samples, labels = creatures.bone_samples(c, PER_BONE)
    want = creatures.at_labels(d, labels)
    carried = call(impl.transfer.correspondence, c["joints"], d["joints"], samples)
    check_close("the dog's bone samples on the dachshund's bones", carried / size(d["V"]),
                want / size(d["V"]), 0.03, points=samples)
    side = np.abs(want[:, 1]) > 0.02 * size(d["V"])
    swapped = side & (np.sign(carried[:, 1]) != np.sign(want[:, 1]))
    if swapped.any():
        raise PropertyFailure(f"{swapped.sum()} bone samples change sides (left/right swapped)")
