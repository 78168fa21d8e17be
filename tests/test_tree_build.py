"""The tree build on Z-order node keys against the readable row-major build it replaced:
the same leaves, the same split decisions asked of the rules."""

from itertools import product

import numpy as np
import pytest

from phasetumour.grid.morton import (morton_children, morton_key, morton_position,
                                     morton_step, sorted_union, sorted_unique)
from phasetumour.grid.tree import build_tree, from_leaves


# -- the reference: nodes held by row-major keys -------------------------------------

def _decode(keys, level, dim):
    n = 1 << level
    position = []
    for _ in range(dim):
        position.append(keys % n)
        keys = keys // n
    return tuple(reversed(position))


def _encode(position, level):
    n = 1 << level
    key = np.zeros(np.shape(position[0]), dtype=np.int64)
    for p in position:
        key = key * n + p
    return key


def _families(position, level):
    dim = len(position)
    if level == 0:
        return np.zeros(min(np.size(position[0]), 1), dtype=np.int64)
    parents = sorted_unique(_encode(tuple(p >> 1 for p in position), level - 1))
    first = tuple(2 * p for p in _decode(parents, level - 1, dim))
    keys = np.concatenate([_encode(tuple(f + o for f, o in zip(first, offset)), level)
                           for offset in product((0, 1), repeat=dim)])
    return np.sort(keys, kind="stable")


def reference_leaves(base_level, max_level, rules, dim):
    """(level, position) of the leaves, in Morton order, by the row-major build."""
    nodes = {base_level: np.arange((1 << base_level) ** dim, dtype=np.int64)}
    current = nodes[base_level]
    for level in range(base_level, max_level):
        split = rules(_decode(current, level, dim), level)
        current = (_families(tuple(2 * p for p in _decode(current[split], level, dim)),
                             level + 1) if split.any() else current[:0])
        nodes[level + 1] = current
    for level in range(max_level, base_level, -1):
        if nodes[level].size == 0:
            continue
        parent = tuple(p // 2 for p in _decode(nodes[level], level, dim))
        n = 1 << (level - 1)
        shifted = [parent] + [tuple(p + s * (a == axis) for a, p in enumerate(parent))
                              for axis in range(dim) for s in (1, -1)]
        cells = tuple(np.concatenate([c[a] for c in shifted]) for a in range(dim))
        inside = np.ones(cells[0].size, dtype=bool)
        for c in cells:
            inside &= (c >= 0) & (c < n)
        required = _families(tuple(c[inside] for c in cells), level - 1)
        nodes[level - 1] = sorted_union(nodes[level - 1], required)
    levels, keys = [], []
    for level in range(base_level, max_level + 1):
        k = nodes[level]
        if level < max_level and nodes[level + 1].size:
            first_child = _encode(tuple(2 * p for p in _decode(k, level, dim)), level + 1)
            pos = np.minimum(np.searchsorted(nodes[level + 1], first_child),
                             nodes[level + 1].size - 1)
            k = k[nodes[level + 1][pos] != first_child]
        keys.append(k)
        levels.append(np.full(k.size, level, dtype=np.int64))
    level = np.concatenate(levels)
    position = _decode(np.concatenate(keys), level, dim)
    order = np.argsort(morton_key(*(p << (max_level - level) for p in position)),
                       kind="stable")
    return level[order], tuple(p[order] for p in position)


# -- the comparison -------------------------------------------------------------------

def hashed_rules(seed, deepest):
    """Split about a third of the nodes, each by a hash of its own position and level
    (the decisions cannot depend on the order the nodes are asked in)."""
    def rules(centre, h, level):
        code = np.zeros(centre[0].shape, dtype=np.int64)
        for axis, c in enumerate(centre):
            p = np.rint((c + 1.0) / h - 0.5).astype(np.int64)
            code = code * 1_000_003 + p * (7919 + axis)
        code = (code + seed * 104_729 + level * 31) % 7
        return (code < 3) & (level < deepest)
    return rules


def sphere_band(radius, width):
    def rules(centre, h, level):
        r = np.sqrt(sum(c * c for c in centre))
        return np.abs(r - radius) < width + h * np.sqrt(len(centre)) / 2
    return rules


CASES = [(2, 0, 6, hashed_rules(1, 6)), (2, 2, 8, hashed_rules(2, 7)),
         (2, 3, 3, hashed_rules(3, 3)), (2, 1, 9, sphere_band(0.5, 0.02)),
         (3, 0, 5, hashed_rules(4, 5)), (3, 1, 6, hashed_rules(5, 6)),
         (3, 2, 6, sphere_band(0.6, 0.05)), (2, 2, 7, lambda c, h, lev: c[0] > 2.0)]


@pytest.mark.parametrize("dim, base, deepest, rules", CASES)
def test_the_z_order_build_gives_the_leaves_of_the_row_major_build(dim, base, deepest,
                                                                   rules):
    asked = {"tree": set(), "reference": set()}

    def recorded(log):
        def wrapped(centre, h, level):
            decided = np.asarray(rules(centre, h, level), bool)
            log.update(zip([level] * decided.size, *(c.tolist() for c in centre),
                           decided.tolist()))
            return decided
        return wrapped

    def split(position, level):
        h = 2.0 / 2**level
        centre = tuple(-1.0 + (p + 0.5) * h for p in position)
        return recorded(asked["reference"])(centre, h, level)

    tree = build_tree(1.0, base, deepest, recorded(asked["tree"]), dim)
    level, position = reference_leaves(base, deepest, split, dim)
    assert asked["tree"] == asked["reference"]  # the same nodes, the same decisions
    assert np.array_equal(tree.level, level)
    assert all(np.array_equal(a, b) for a, b in zip(tree.position, position))
    again = from_leaves(1.0, deepest, level, position)
    assert np.array_equal(again.morton, tree.morton)
    assert np.array_equal(again.faces.a, tree.faces.a)


def test_morton_helpers_invert_and_step_as_positions_do():
    rng = np.random.default_rng(0)
    for dim in (2, 3):
        for level in (0, 1, 5, 15):
            n = 1 << level
            p = tuple(rng.integers(0, n, 500) for _ in range(dim))
            key = morton_key(*p)
            assert all(np.array_equal(a, b) for a, b in zip(morton_position(key, dim), p))
            for axis in range(dim):
                for sign in (1, -1):
                    q = tuple(x + sign * (a == axis) for a, x in enumerate(p))
                    inside = (q[axis] >= 0) & (q[axis] < n)
                    moved, found = morton_step(key, level, dim, axis, sign)
                    assert np.array_equal(found, inside)
                    assert np.array_equal(moved[inside], morton_key(*(x[inside] for x in q)))
            offsets = np.tile(np.arange(1 << dim), key.size)
            children = morton_key(*(np.repeat(2 * x, 1 << dim) + ((offsets >> a) & 1)
                                    for a, x in enumerate(p)))
            assert np.array_equal(morton_children(key, dim), children)
