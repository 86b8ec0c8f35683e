"""Schoenflies names of finite symmetry groups from their multiplication table.

A group of surface isometries is named like the point group it would be in
3D: its orientation-preserving elements form a rotation group (Cₙ, Dₙ, T, O or
I), and the orientation-reversing ones, when there are any, make one of the
improper groups built on it. Where two improper groups share a table and the
set of reversing elements (Cₙₕ and S₂ₙ for odd n, C₂ᵥ and C₂ₕ), the one whose
reversing involution has fixed points (a mirror, not an inversion) is named.
"""

from __future__ import annotations

import numpy as np


def element_orders(table: np.ndarray, identity: int = 0) -> np.ndarray:
    """Order of each element of a group table (0 when no power returns to the identity).

    Examples
    --------
    >>> element_orders(np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])).tolist()
    [1, 3, 3]
    """
    g = len(table)
    orders = np.zeros(g, dtype=np.int64)
    for e in range(g):
        power = e
        for k in range(1, g + 1):
            if power == identity:
                orders[e] = k
                break
            power = table[e, power]
    return orders


def is_group_table(table: np.ndarray) -> bool:
    """Whether ``table`` is a group's multiplication table with element 0 the identity.

    Every row and column a permutation (a Latin square), 0 the neutral element, and associative.

    Examples
    --------
    >>> is_group_table(np.array([[0, 1], [1, 0]])), is_group_table(np.array([[0, 1], [1, 1]]))
    (True, False)
    """
    g = len(table)
    every = np.arange(g)
    if not (np.array_equal(table[0], every) and np.array_equal(table[:, 0], every)):
        return False
    if any(len(set(row)) != g for row in table) or any(len(set(col)) != g for col in table.T):
        return False
    return all(np.array_equal(table[table[a], :], table[a][table]) for a in range(g))  # (ab)c = a(bc)


def rotation_group_name(table: np.ndarray, members: np.ndarray) -> str:
    """Name of the subgroup ``members`` (element ids, the identity among them) as a rotation group.

    Examples
    --------
    >>> cyclic3 = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])
    >>> rotation_group_name(cyclic3, np.arange(3))
    'C3'
    """
    orders = element_orders(table)[members]
    size = len(members)
    if orders.max() == size:
        return f"C{size}"
    if size % 2 == 0 and orders.max() == size // 2 and np.sum(orders == 2) >= size // 2:
        return f"D{size // 2}"
    if size == 12 and set(orders.tolist()) == {1, 2, 3}:
        return "T"
    if size == 24 and set(orders.tolist()) == {1, 2, 3, 4}:
        return "O"
    if size == 60 and set(orders.tolist()) == {1, 2, 3, 5}:
        return "I"
    return "unknown"


def point_group_name(table: np.ndarray, reverses: np.ndarray, has_fixed_points: np.ndarray) -> str:
    """Schoenflies name of a finite group of surface isometries, or ``"unknown"``.

    Parameters
    ----------
    table : (g, g) int array, ``table[a, b]`` the product ``a ∘ b``, element 0 the identity
    reverses : (g,) bool array, which elements reverse orientation
    has_fixed_points : (g,) bool array, which elements fix some point of the surface

    Examples
    --------
    >>> point_group_name(np.array([[0, 1], [1, 0]]), np.array([False, True]), np.array([True, True]))
    'Cs'
    >>> point_group_name(np.array([[0, 1], [1, 0]]), np.array([False, True]), np.array([True, False]))
    'Ci'
    >>> point_group_name(np.array([[0]]), np.array([False]), np.array([True]))
    'C1'
    """
    g = len(table)
    reverses = np.asarray(reverses, dtype=bool)
    fixed = np.asarray(has_fixed_points, dtype=bool)
    if not is_group_table(table):
        return "unknown"
    proper = np.flatnonzero(~reverses)
    rotations = rotation_group_name(table, proper)
    if not reverses.any() or rotations == "unknown":
        return rotations
    if 2 * len(proper) != g or reverses[table[np.ix_(proper, proper)]].any():
        return "unknown"
    orders = element_orders(table)
    improper = np.flatnonzero(reverses)
    involutions = improper[orders[improper] == 2]
    central = [e for e in involutions if np.array_equal(table[e], table[:, e])]
    if rotations.startswith("C"):
        n = len(proper)
        if orders.max() == g:  # cyclic: a single reversing involution
            mirror = bool(fixed[involutions].all())
            if n % 2 == 1 and mirror:
                return "Cs" if n == 1 else f"C{n}h"
            return "Ci" if n == 1 else f"S{2 * n}"
        if len(involutions) == len(improper) and fixed[improper].all():
            return f"C{n}v"
        return f"C{n}h"
    if rotations.startswith("D"):
        n = int(rotations[1:])
        return f"D{n}h" if any(fixed[e] for e in central) else f"D{n}d"
    if rotations == "T":
        return "Td" if (orders[improper] == 4).any() else "Th"
    return f"{rotations}h"
