"""Finding a fish rig's spine, caudal fin and pectoral fins from its bones.

Plain data in (each bone's name, parent's name and rest head and tail in
the armature's space), so the finder runs and is tested without Blender.

- Names are read without the usual prefixes (``DEF-``, ``ORG-``, ``MCH-``)
  and case. A bone is on a side when a part of its name is ``L``/``R`` or
  ``left``/``right`` (``fin.L``, ``fin_R``, ``side_fin.L.001``).
- The spine is the longest chain (by bone length) of bones on the body's
  midline, of at least two bones besides the caudal fin: no side, not named
  as a fin (a ``tail`` or ``caudal`` bone belongs to it), not an eye, jaw or
  control bone. Of chains not joined to each other, one holding a tail
  comes first. A branching chain (the Rigify shark roots its spine
  mid-body) is followed end to end along its longest path; of equally long
  paths, one holding a tail (ties are broken the same way in every session).
- Its head end is, first, the end nearer a bone named head, neck or skull
  or away from one named tail or caudal; then the end nearer the pectoral
  fins; then the end away from fins hanging off the other; then the end
  higher in the hierarchy.
- The caudal fin is the midline fin bones hanging off the chain's tail
  end (the shark's two lobes), or else the chain's last bone itself (a
  plain chain, or one ending in ``tail``). A side fin is never the tail.
- The pectorals are the left-right pair named ``pec``/``pectoral``/
  ``side_fin``; failing that, the side pair named ``fin`` nearest the head.
- The forward axis is the armature axis closest to the chain's direction
  from tail to head.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

PREFIXES = ("def-", "org-", "mch-", "ctrl-", "def_", "org_", "mch_")
"""Name prefixes of generated rigs, read past when matching names."""
PECTORAL_WORDS = ("pec", "side_fin", "sidefin")
FIN_WORDS = ("fin",)
TAIL_WORDS = ("tail", "caudal")
HEAD_WORDS = ("head", "neck", "skull", "snout")
OFF_MIDLINE_WORDS = ("eye", "jaw", "lip", "teeth", "tongue", "gill", "lid", "brow",
                     "barbel", "whisker", "root", "master", "ctrl", "control", "pole",
                     "target", "properties", "torso")
"""Midline bones that are not the body's spine."""
MIN_SPINE_BONES = 2
"""Fewer bones cannot trace a wave: a single bone would only turn the whole
body about its root."""


@dataclass(frozen=True)
class BoneData:
    """One bone as the finder sees it (armature space, rest pose)."""

    name: str
    parent: str | None
    head: tuple[float, float, float]
    tail: tuple[float, float, float]


@dataclass
class RigFind:
    """What was found on a rig."""

    spine: tuple[str, ...] = ()
    """The spine bones from head to tail (without the caudal fin)."""
    spine_parent: tuple[int, ...] = ()
    """Each spine bone's parent as an index into ``spine``; -1 for the root."""
    caudal: tuple[str, ...] = ()
    """The caudal-fin bones at the spine's tail end."""
    pectoral_left: str = ""
    pectoral_right: str = ""
    forward_axis: str = ""
    """The armature axis pointing from tail to head ('' without a spine)."""
    joint_along_m: tuple[float, ...] = ()
    """Distance of each spine joint behind the chain's front, head to tail
    (len(spine) + 1 values, armature units)."""
    warnings: tuple[str, ...] = field(default=())

    @property
    def chain_length(self) -> float:
        """Front of the spine to the end of its last bone (armature units)."""
        return self.joint_along_m[-1] if self.joint_along_m else 0.0


def base_name(name: str) -> str:
    """The name lower-cased, without a generated rig's prefix."""
    lowered = name.lower()
    for prefix in PREFIXES:
        if lowered.startswith(prefix):
            return lowered[len(prefix):]
    return lowered


def _parts(name: str) -> list[str]:
    return [part for part in re.split(r"[._\-\s]+", base_name(name)) if part]


def side_of(name: str) -> str:
    """'L', 'R' or '' from the bone's name."""
    parts = _parts(name)
    if any(part in ("l", "left") for part in parts):
        return "L"
    if any(part in ("r", "right") for part in parts):
        return "R"
    return ""


def _unsided(name: str) -> str:
    return ".".join(part for part in _parts(name) if part not in ("l", "r", "left", "right"))


def _has(name: str, words) -> bool:
    base = base_name(name)
    return any(word in base for word in words)


def is_tail_name(name: str) -> bool:
    return _has(name, TAIL_WORDS) and not side_of(name)


def is_fin_name(name: str) -> bool:
    return _has(name, FIN_WORDS + PECTORAL_WORDS)


def _on_midline(name: str) -> bool:
    if side_of(name):
        return False
    if is_tail_name(name):
        return True
    return not is_fin_name(name) and not any(part.startswith(OFF_MIDLINE_WORDS)
                                             for part in _parts(name))


def find_rig(bones: list[BoneData]) -> RigFind:
    """Spine, caudal fin and pectorals of a rig (see the module's notes)."""
    by_name = {bone.name: bone for bone in bones}
    children: dict[str, list[str]] = {bone.name: [] for bone in bones}
    for bone in bones:
        if bone.parent in children:
            children[bone.parent].append(bone.name)
    chain = _longest_midline_chain(bones, by_name)
    left, right = _pectorals(bones, by_name, children, chain)
    if not chain:
        return RigFind(pectoral_left=left, pectoral_right=right,
                       warnings=("no spine: no chain of bones along the body's midline",))
    chain = _head_first(chain, by_name, children, (left, right))
    tip = chain[-1]
    caudal = tuple(child for child in children[tip]
                   if not side_of(child) and is_fin_name(child) and child not in chain)
    spine = chain if caudal else chain[:-1]
    if not caudal:
        caudal = (tip,)
    warnings = []
    if len(spine) < MIN_SPINE_BONES:
        warnings.append(f"no spine: {len(spine)} bone{'s' if len(spine) != 1 else ''} "
                        f"before the caudal fin '{caudal[0]}' along the midline, too few "
                        f"to bend")
        spine = []
    if not left and not right:
        warnings.append("no pectoral fins found")
    forward_axis, along = _axis_and_joints(chain, spine, by_name)
    index = {name: number for number, name in enumerate(spine)}
    parents = tuple(index.get(by_name[name].parent, -1) for name in spine)
    return RigFind(spine=tuple(spine), spine_parent=parents, caudal=caudal,
                   pectoral_left=left, pectoral_right=right, forward_axis=forward_axis,
                   joint_along_m=along, warnings=tuple(warnings))


def _length(bone: BoneData) -> float:
    return float(np.linalg.norm(np.subtract(bone.tail, bone.head)))


def _longest_midline_chain(bones, by_name) -> list[str]:
    """The heaviest path (sum of bone lengths) through the midline bones,
    parent-child links taken both ways."""
    midline = {bone.name for bone in bones if _on_midline(bone.name)}
    # Sorted, so that ties between equally heavy paths are broken the same way
    # in every session (a set's order follows Python's per-process string hashes).
    links: dict[str, list[str]] = {name: [] for name in sorted(midline)}
    for name in sorted(midline):
        parent = by_name[name].parent
        if parent in midline:
            links[name].append(parent)
            links[parent].append(name)
    best: list[str] = []
    best_weight = None
    seen: set[str] = set()
    for start in sorted(midline):
        if start in seen:
            continue
        far, _, component = _farthest(start, links, by_name)
        seen |= component
        _, path, _ = _farthest(far, links, by_name)
        # A chain with a tail in it wins over one without (single bones not
        # parented to each other: the one named tail is the fin).
        weight = (any(is_tail_name(name) for name in path),
                  sum(_length(by_name[name]) for name in path))
        if best_weight is None or weight[0] > best_weight[0] or (
                weight[0] == best_weight[0] and weight[1] > best_weight[1] + 1e-12):
            best, best_weight = path, weight
    return best


def _farthest(start: str, links, by_name) -> tuple[str, list[str], set[str]]:
    """The far end of the heaviest path from ``start``, that path, and the
    component visited; of equally heavy paths, one holding a tail."""
    best_path = [start]
    best_weight = _length(by_name[start])
    best_tail = is_tail_name(start)
    stack = [(start, [start], best_weight, best_tail)]
    visited = {start}
    while stack:
        name, path, weight, tail = stack.pop()
        if weight > best_weight + 1e-12 or (
                tail and not best_tail and weight >= best_weight - 1e-12):
            best_path, best_weight, best_tail = path, weight, tail
        for other in links[name]:
            if other not in visited:
                visited.add(other)
                stack.append((other, path + [other], weight + _length(by_name[other]),
                              tail or is_tail_name(other)))
    return best_path[-1], best_path, visited


def _ends(chain, by_name) -> tuple[np.ndarray, np.ndarray]:
    """The chain's two outer points: the first bone's end away from the
    second, and the last bone's end away from the one before."""
    def outer(name, neighbour):
        bone = by_name[name]
        head, tail = np.array(bone.head, float), np.array(bone.tail, float)
        if neighbour is None:
            return head
        other = by_name[neighbour]
        inner = np.array(other.head if other.parent == name else other.tail, float)
        return head if np.linalg.norm(head - inner) > np.linalg.norm(tail - inner) else tail
    if len(chain) == 1:
        bone = by_name[chain[0]]
        return np.array(bone.head, float), np.array(bone.tail, float)
    return outer(chain[0], chain[1]), outer(chain[-1], chain[-2])


def _head_first(chain, by_name, children, pectorals) -> list[str]:
    reverse = chain[::-1]
    count = len(chain)
    named_head = [i for i, name in enumerate(chain) if _has(name, HEAD_WORDS)]
    named_tail = [i for i, name in enumerate(chain) if is_tail_name(name)]
    if named_head or named_tail:
        score = (sum(count - 1 - 2 * i for i in named_head)
                 - sum(count - 1 - 2 * i for i in named_tail))
        if score != 0:
            return chain if score > 0 else reverse
    first, last = _ends(chain, by_name)
    fins = [np.array(by_name[name].head, float) for name in pectorals if name]
    if fins:
        centre = np.mean(fins, axis=0)
        to_first, to_last = np.linalg.norm(centre - first), np.linalg.norm(centre - last)
        if abs(to_first - to_last) > 1e-9:
            return chain if to_first < to_last else reverse

    def hangs_fins(name):
        return any(not side_of(child) and is_fin_name(child) for child in children[name])
    if hangs_fins(chain[0]) != hangs_fins(chain[-1]):
        return reverse if hangs_fins(chain[0]) else chain
    return chain if _depth(chain[0], by_name) <= _depth(chain[-1], by_name) else reverse


def _depth(name: str, by_name) -> int:
    depth = 0
    parent = by_name[name].parent
    while parent in by_name:
        depth += 1
        parent = by_name[parent].parent
    return depth


def _pectorals(bones, by_name, children, chain) -> tuple[str, str]:
    """The topmost left and right bones of the best pectoral pair."""
    def pair(words):
        sided = [bone.name for bone in bones if side_of(bone.name) and _has(bone.name, words)]
        # Topmost: a fin bone whose parent is not itself a fin of the same side.
        top = [name for name in sided if by_name[name].parent not in sided]
        left = {_unsided(name): name for name in top if side_of(name) == "L"}
        right = {_unsided(name): name for name in top if side_of(name) == "R"}
        keys = sorted(set(left) | set(right), key=lambda key: (key not in left or
                                                               key not in right, key))
        return [(left.get(key, ""), right.get(key, "")) for key in keys]
    named = pair(PECTORAL_WORDS)
    if named:
        return named[0]
    fins = pair(FIN_WORDS)
    if not fins:
        return "", ""
    if len(fins) == 1:
        return fins[0]
    # Several side fins and none named pectoral: the pair nearest the head.
    if not chain:
        return fins[0]
    front, _ = _ends(_head_first(chain, by_name, children, ("", "")), by_name)
    return min(fins, key=lambda names: min(
        np.linalg.norm(np.array(by_name[n].head) - front) for n in names if n))


def _axis_and_joints(chain, spine, by_name) -> tuple[str, tuple[float, ...]]:
    front, back = _ends(chain, by_name)
    direction = front - back
    axis_index = int(np.argmax(np.abs(direction)))
    forward_axis = ("-" if direction[axis_index] < 0 else "") + "XYZ"[axis_index]
    unit = direction / max(np.linalg.norm(direction), 1e-12)

    def behind(point):
        return float(np.dot(front - np.asarray(point, float), unit))
    if not spine:
        return forward_axis, ()
    joints = [min(behind(by_name[name].head), behind(by_name[name].tail)) for name in spine]
    last = by_name[spine[-1]]
    joints.append(max(behind(last.head), behind(last.tail)))
    return forward_axis, tuple(joints)
