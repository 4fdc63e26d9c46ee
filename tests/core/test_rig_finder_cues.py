"""The rig finder's rules one at a time, on small made-up rigs: which chain is
the spine, which end is the head (names, pectorals, hanging fins, the
hierarchy), the chain's outer ends, the pectoral pair, and the warnings."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lifefish_addon.core.rig_finder import find_rig
from test_rig_finder import bone, chain

STEP_X = np.array([0.1, 0.0, 0.0])


def line(names, root, start=(0.0, 0.0, 0.0), step=STEP_X):
    """Bones end to end from ``start`` by ``step`` (``names[0]`` first), the
    hierarchy rooted at ``names[0]`` (root 0) or at ``names[-1]`` (root -1)."""
    if root == 0:
        return chain(names, start, step)
    end = np.asarray(start, float) + len(names) * step
    return chain(names[::-1], end, -step)


@pytest.mark.parametrize("count, warning", [
    (1, "no spine: 0 bones before the caudal fin 'b0' along the midline, too few to bend"),
    (2, "no spine: 1 bone before the caudal fin 'b1' along the midline, too few to bend"),
    (3, None)])
def test_a_spine_needs_two_bones_before_the_caudal_fin(count, warning):
    names = [f"b{i}" for i in range(count)]
    found = find_rig(line(names, root=0, step=np.array([0.0, 0.1, 0.0])))
    assert found.caudal == (names[-1],)
    assert found.forward_axis == "-Y"
    if warning:
        assert found.warnings == (warning, "no pectoral fins found")
        assert found.spine == () and found.joint_along_m == ()
    else:
        assert found.warnings == ("no pectoral fins found",)
        assert found.spine == ("b0", "b1")
        assert found.joint_along_m == pytest.approx([0.0, 0.1, 0.2])


@pytest.mark.parametrize("root, forward_axis", [("A", "-Y"), ("B", "Y")])
def test_a_chain_bent_double_keeps_its_outer_ends(root, forward_axis):
    """A two-bone body folded past a right angle at rest, from (0, 0, 0) to
    the bend at (1, 0, 0) and back to (0.1, 0.2, 0): its ends are the points
    away from the bend, whichever bone is the parent."""
    start, bend, end = (0, 0, 0), (1, 0, 0), (0.1, 0.2, 0)
    if root == "A":
        bones = [bone("A", None, start, bend), bone("B", "A", bend, end)]
    else:
        bones = [bone("B", None, end, bend), bone("A", "B", bend, start)]
    found = find_rig(bones)
    assert found.forward_axis == forward_axis
    assert found.caudal == ("B" if root == "A" else "A",)


def test_joints_are_measured_from_the_front_when_the_hierarchy_starts_at_the_tail():
    """Issue 10's chain moved off the origin and rooted at its tail end: the
    front is the head bone's tail, and each joint lies a bone further back."""
    offset = np.array([1.0, 2.0, 0.5])
    bones = chain(["b5", "b4", "b3", "b2", "b1", "b0"], offset + (0, 0.15, 0),
                  np.array([0, -0.05, 0]))
    bones += [bone("pec.L", "b1", offset + (0.02, -0.1, 0), offset + (0.05, -0.08, 0)),
              bone("pec.R", "b1", offset + (-0.02, -0.1, 0), offset + (-0.05, -0.08, 0))]
    found = find_rig(bones)
    assert found.spine == ("b0", "b1", "b2", "b3", "b4")
    assert found.joint_along_m == pytest.approx([0.0, 0.05, 0.1, 0.15, 0.2, 0.25])
    assert found.chain_length == pytest.approx(0.25)


def named_cases():
    for count in (4, 5):
        for word in ("head", "tail"):
            for position in range(count):
                for root in (0, -1):
                    yield count, word, position, root


@pytest.mark.parametrize("count, word, position, root", list(named_cases()))
def test_a_bone_named_head_or_tail_says_which_end_is_the_head(count, word, position, root):
    """The head end is the one nearer a bone named head, or farther from one
    named tail, whichever end the hierarchy starts from; a named bone exactly
    mid-chain says nothing, and the hierarchy's root end is the head."""
    names = [f"b{i}" for i in range(count)]
    names[position] = f"b{position}_{word}"
    middle = (count - 1) / 2
    if position == middle:
        head = names[root]
    elif (position < middle) == (word == "head"):
        head = names[0]
    else:
        head = names[-1]
    found = find_rig(line(names, root))
    assert (found.spine[0], found.caudal[0]) == (head, names[-1] if head == names[0]
                                                 else names[0])


@pytest.mark.parametrize("root", [0, -1])
def test_pectorals_midway_leave_the_head_to_the_hierarchy(root):
    names = [f"b{i}" for i in range(5)]
    bones = line(names, root)
    bones += [bone("pec.L", names[2], (0.25, 0.05, 0), (0.25, 0.1, 0)),
              bone("pec.R", names[2], (0.25, -0.05, 0), (0.25, -0.1, 0))]
    found = find_rig(bones)
    assert found.spine[0] == names[root]


@pytest.mark.parametrize("root", [0, -1])
@pytest.mark.parametrize("fin_end", [0, -1])
def test_the_end_midline_fins_hang_off_is_the_tail(root, fin_end):
    names = [f"b{i}" for i in range(5)]
    bones = line(names, root)
    tip = next(item for item in bones if item.name == names[fin_end])
    bones.append(bone("fin_lobe", tip.name, tip.tail, np.add(tip.tail, (0, 0, 0.05))))
    found = find_rig(bones)
    assert found.caudal == ("fin_lobe",)
    assert found.spine[-1] == names[fin_end]
    assert found.spine[0] == names[-1 - fin_end]


@pytest.mark.parametrize("front_names", [("a1", "a2"), ("z1", "z2")])
def test_the_end_nearer_the_hierarchys_root_is_the_head_when_it_roots_mid_body(front_names):
    """Rooted mid-body like Rigify's shark, two bones forward of the root and
    three back; nothing else to go by: the front end is two bones from the
    root, the back end three, so the front is the head (whatever the names'
    order, which decides the order the chain is walked in)."""
    first, second = front_names
    bones = [bone("m", None, (0, 0, 0), (0.1, 0, 0)),
             bone(first, "m", (0, 0, 0), (-0.1, 0, 0)),
             bone(second, first, (-0.1, 0, 0), (-0.2, 0, 0))]
    bones += chain(["k1", "k2", "k3"], (0.1, 0, 0), STEP_X, parent="m")
    found = find_rig(bones)
    assert found.spine == (second, first, "m", "k1", "k2")
    assert found.caudal == ("k3",)
    assert found.forward_axis == "-X"
    assert found.spine_parent == (1, 2, -1, 2, 3)


def separate_chain(prefix, count, bone_length, tail=False):
    names = [f"{prefix}{i}" for i in range(count)]
    if tail:
        names[-1] = f"{prefix}_tail"
    return chain(names, (0.0, 5.0 if prefix == "z" else 0.0, 0.0),
                 np.array([bone_length, 0.0, 0.0]))


@pytest.mark.parametrize("a, z, winner", [
    ((3, 0.1, False), (5, 0.1, False), "z"),
    ((5, 0.1, False), (3, 0.1, False), "a"),
    ((4, 0.5, False), (3, 0.1, True), "z"),
    ((3, 0.1, True), (4, 0.5, False), "a"),
    ((4, 0.1, False), (4, 0.1, False), "a")])
def test_of_separate_chains_the_one_with_a_tail_then_the_longest_is_the_spine(a, z, winner):
    """Two chains in one armature, 'a' and 'z': a chain holding a tail wins,
    then the longer one; two equal chains (two copies of one fish) give the
    first by name."""
    bones = separate_chain("a", *a) + separate_chain("z", *z)
    found = find_rig(bones)
    assert all(name.startswith(winner) for name in found.spine + found.caudal)
    assert len(found.spine) + len(found.caudal) == (a if winner == "a" else z)[0]
    assert find_rig(bones[::-1]).spine == found.spine


def test_a_control_bone_off_the_tail_tip_is_not_the_caudal_fin():
    names = [f"b{i}" for i in range(5)]
    bones = line(names, 0) + [bone("b4_ctrl", "b4", (0.5, 0, 0), (0.5, 0, 0.1))]
    found = find_rig(bones)
    assert found.spine == tuple(names[:-1]) and found.caudal == ("b4",)


@pytest.mark.parametrize("side", ["L", "R"])
def test_a_lone_pectoral_is_found_on_its_side(side):
    bones = line([f"b{i}" for i in range(5)], 0)
    bones.append(bone(f"pec.{side}", "b1", (0.15, 0.05, 0), (0.15, 0.1, 0)))
    found = find_rig(bones)
    expected = (f"pec.{side}", "") if side == "L" else ("", f"pec.{side}")
    assert (found.pectoral_left, found.pectoral_right) == expected
    assert found.warnings == ()


@pytest.mark.parametrize("lone_side", ["L", "R"])
def test_a_left_right_pair_wins_over_a_lone_pectoral(lone_side):
    bones = line([f"b{i}" for i in range(5)], 0)
    bones += [bone(f"pec_a.{lone_side}", "b1", (0.15, 0.05, 0), (0.15, 0.1, 0)),
              bone("pec_b.L", "b1", (0.15, 0.05, 0), (0.15, 0.1, 0)),
              bone("pec_b.R", "b1", (0.15, -0.05, 0), (0.15, -0.1, 0))]
    found = find_rig(bones)
    assert (found.pectoral_left, found.pectoral_right) == ("pec_b.L", "pec_b.R")


@pytest.mark.parametrize("word", ["Pectoral", "Fin"])
def test_sides_spelled_left_and_right_make_a_pair(word):
    bones = line([f"b{i}" for i in range(5)], 0)
    bones += [bone(f"{word}_Left", "b1", (0.15, 0.05, 0), (0.15, 0.1, 0)),
              bone(f"{word}_Right", "b1", (0.15, -0.05, 0), (0.15, -0.1, 0))]
    found = find_rig(bones)
    assert (found.pectoral_left, found.pectoral_right) == (f"{word}_Left", f"{word}_Right")


def test_of_several_side_fin_pairs_the_one_nearest_the_head_is_the_pectorals():
    """A body from its head at x = 1 back to x = 0.5, rooted at the head, no
    bone named: fin_b beside the head, fin_a (first by name) by the tail."""
    names = [f"b{i}" for i in range(5)]
    bones = line(names, 0, start=(1.0, 0.0, 0.0), step=-STEP_X)
    for pair, x, parent in (("fin_a", 0.55, "b4"), ("fin_b", 0.95, "b0")):
        bones += [bone(f"{pair}.L", parent, (x, 0.05, 0), (x - 0.02, 0.1, 0)),
                  bone(f"{pair}.R", parent, (x, -0.05, 0), (x - 0.02, -0.1, 0))]
    found = find_rig(bones)
    assert (found.pectoral_left, found.pectoral_right) == ("fin_b.L", "fin_b.R")
    assert found.spine[0] == "b0" and found.forward_axis == "X"


def test_without_a_spine_the_side_fin_pair_first_by_name_is_taken():
    """No head to measure from: the pairs go by name."""
    bones = [bone(f"fin_{pair}.{side}", None, (0, y, 0), (0, 2 * y, 0))
             for pair in ("b", "a") for side, y in (("L", 0.1), ("R", -0.1))]
    found = find_rig(bones)
    assert (found.pectoral_left, found.pectoral_right) == ("fin_a.L", "fin_a.R")
    assert found.spine == ()


def three_branches(names, lengths=(3, 3, 3)):
    """A midline bone 'hub' with three chains of 0.1-m bones branching off its
    end, one chain per name, of so many bones: with equal lengths every path
    through the hub is as heavy."""
    bones = [bone("hub", None, (0, 0, 0), (0, 0.1, 0))]
    for name, count, direction in zip(names, lengths,
                                      ((0, 0.1, 0), (0.1, 0, 0), (-0.1, 0, 0))):
        bones += chain([f"{name}{k}" for k in range(count)], (0, 0.1, 0),
                       np.array(direction), parent="hub")
    return bones


@pytest.mark.parametrize("names", [("c_tail", "a", "b"), ("a", "b", "w_tail"),
                                   ("a", "w_tail", "b"), ("m", "z", "c_tail")])
def test_of_equally_heavy_branches_the_spine_runs_into_the_one_named_tail(names):
    tail = next(name for name in names if "tail" in name)
    found = find_rig(three_branches(names))
    assert found.caudal == (f"{tail}2",)
    assert found.spine[-2:] == (f"{tail}0", f"{tail}1")


@pytest.mark.parametrize("names, lengths, body", [
    (("m", "z", "c_tail"), (2, 3, 3), "z"),
    (("z", "a", "w_tail"), (3, 2, 3), "z"),
    (("b", "a", "tail"), (3, 2, 3), "b")])
def test_the_spine_is_the_longest_path_through_the_tail_branch(names, lengths, body):
    """Of the paths holding the tail, the longest: the spine runs from the
    longer untailed branch through the hub into the tail, not into the
    shorter branch found on the way."""
    tail = names[2]
    found = find_rig(three_branches(names, lengths))
    count = lengths[names.index(body)]
    assert found.spine == (tuple(f"{body}{k}" for k in reversed(range(count)))
                           + ("hub", f"{tail}0", f"{tail}1"))
    assert found.caudal == (f"{tail}2",)


def test_a_short_branch_named_tail_does_not_cut_a_longer_body_short():
    """Within one branching chain length comes first: a one-bone 'c_tail' off
    the hub loses to the path through the two three-bone branches."""
    found = find_rig(three_branches(("a", "m", "c_tail"), (3, 3, 1)))
    assert "c_tail0" not in found.spine + found.caudal
    assert len(found.spine) + len(found.caudal) == 7


PROBE = """
import sys
sys.path[:0] = [{root!r}, {tests!r}]
from test_rig_finder_cues import three_branches
from lifefish_addon.core.rig_finder import find_rig
found = find_rig(three_branches(("a", "b", "c")))
print(found.spine, found.caudal)
"""


def test_a_tie_between_branches_is_broken_the_same_way_in_every_session():
    """Python orders a set of names by per-process string hashes; the spine of
    a rig with equally heavy branches must not follow them."""
    tests = Path(__file__).resolve().parent
    code = PROBE.format(root=str(tests.parents[1]), tests=str(tests))
    results = {subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                              text=True, env={**os.environ, "PYTHONHASHSEED": str(seed)}
                              ).stdout for seed in (1, 2, 3, 4, 5)}
    assert len(results) == 1, results
