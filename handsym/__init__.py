"""handsym: a 25-DOF human hand model with closed-form kinematics (SymPy -> CasADi).

>>> from handsym import Hand
>>> hand = Hand(hl=190.0, hb=90.0)
>>> tips = hand.fingertips(hand.neutral_posture)   # (5, 3) mm, wrist frame

The model itself (joints, D-H tables, anthropometry, limits) is data in :mod:`handsym.model`.
"""

from handsym.model import FINGER_NAMES, JOINT_NAMES, PRESETS, HandModel

__version__ = "0.1.0"
__all__ = ["Hand", "HandModel", "FINGER_NAMES", "JOINT_NAMES", "PRESETS"]


def __getattr__(name):
    # Lazy: `import handsym.model` (what derive/ needs) must not load the generated code.
    if name == "Hand":
        from handsym.hand import Hand

        return Hand
    raise AttributeError(f"module 'handsym' has no attribute {name!r}")
