"""Python-side conveniences over ``rac._core``: the status word as an `enum.IntFlag`
and model functions that accept batches of states.

Model functions: a single state (``q`` of shape (2,)) goes straight to the C++ call; a
batch (``q`` of shape (K, 2), and the other state arguments (K, 2) or (2,)) returns the
results stacked along a leading axis of length K. The batch path loops over the C++
call in Python (about a microsecond per state), which is for analysis and plotting,
not for a control loop.
"""

from __future__ import annotations

import enum
import functools

import numpy as np

from . import _core


def _make_status():
    members = {n: int(getattr(_core.status, n)) for n in dir(_core.status) if n.isupper()}
    members = dict(sorted(members.items(), key=lambda kv: (bin(kv[1]).count("1") > 1, kv[1])))
    Status = enum.IntFlag("Status", members, module=__name__.rsplit(".", 1)[0])
    Status.__doc__ = ("Bits of the status word returned by Controller.step() and logged in "
                      "SimulationResult.status (0 = OK). Bits in FAULT_MASK mean the torque is the "
                      "documented safe torque. ``rac.status(word)`` names the bits of a word.")

    def is_fault(word) -> bool:
        """True when any fault bit is set in ``word``."""
        return bool(int(word) & int(Status.FAULT_MASK))

    def names(word) -> list:
        """Names of the single bits set in ``word`` (``[]`` for OK)."""
        w = int(word)
        return [m.name.lower() for m in Status if m.value and (m.value & (m.value - 1)) == 0 and w & m.value]

    def __str__(self) -> str:  # print(rac.status(6)) -> "SATURATED|PROJECTED" (IntFlag prints the number)
        w = int(self)
        bits = [m.name for m in Status if m.value and (m.value & (m.value - 1)) == 0 and w & m.value]
        rest = w & ~sum(m.value for m in Status if m.value and (m.value & (m.value - 1)) == 0)
        if rest:  # bits rac does not define: shown, never hidden behind "OK"
            bits.append(hex(rest))
        return "|".join(bits) if bits else "OK"

    Status.is_fault = staticmethod(is_fault)
    Status.names = staticmethod(names)
    Status.__str__ = __str__
    Status.__format__ = lambda self, spec: format(str(self), spec) if not spec or spec[-1] not in "dxXob" \
        else format(int(self), spec)
    return Status


status = _make_status()


def _batched(core_fn, nfixed: int, nstate: int, name: str):
    """Wrap ``core_fn(*fixed, *states)``: states of shape (2,) or (K, 2)."""

    @functools.wraps(core_fn)
    def fn(*args):
        try:
            return core_fn(*args)
        except (ValueError, TypeError):
            states = [np.asarray(a) if not isinstance(a, (int, float)) else a for a in args[nfixed:]]
            nd = [s.ndim for s in states if isinstance(s, np.ndarray)]
            if len(args) != nfixed + nstate or not nd or max(nd) != 2:
                raise
            ks = {s.shape[0] for s in states if isinstance(s, np.ndarray) and s.ndim == 2}
            if len(ks) != 1:
                raise ValueError(f"{name}: batched state arguments must share their first dimension, got "
                                 f"shapes {[np.shape(s) for s in states]}") from None
            k = ks.pop()
            rows = [[s[i] if isinstance(s, np.ndarray) and s.ndim == 2 else s for s in states] for i in range(k)]
            if k == 0:
                one = core_fn(*args[:nfixed], *[np.zeros(2)] * nstate)
                return np.empty((0,) + np.shape(one))
            return np.stack([np.asarray(core_fn(*args[:nfixed], *r)) for r in rows])

    fn.__doc__ = (core_fn.__doc__ or "") + "\n\nState arguments may also be batches of shape (K, 2): the result " \
                                           "then has a leading axis of length K."
    return fn


mass_matrix = _batched(_core.mass_matrix, 1, 1, "mass_matrix")
coriolis_matrix = _batched(_core.coriolis_matrix, 1, 2, "coriolis_matrix")
gravity = _batched(_core.gravity, 1, 1, "gravity")
regressor = _batched(_core.regressor, 0, 3, "regressor")
regressor_slotine_li = _batched(_core.regressor_slotine_li, 0, 4, "regressor_slotine_li")
forward_kinematics = _batched(_core.forward_kinematics, 2, 1, "forward_kinematics")
jacobian = _batched(_core.jacobian, 2, 1, "jacobian")
jacobian_dot = _batched(_core.jacobian_dot, 2, 2, "jacobian_dot")
