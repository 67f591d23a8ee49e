"""Task-oriented grasping (thesis Chapters 5 and 6).

>>> from handsym import Hand
>>> from handsym.grasp import load_object, plan
>>> p = plan(Hand(), load_object("mug"), "drink", temperature="hot", strict=False,
...          verify=False)
>>> p.part, p.action
('handle', 'PH3')
>>> p.feasible, p.reason  # three fingers with a body do not fit the handle's opening
(False, 'geometry')

Objects are data (:mod:`handsym.grasp.objects`, TOML files in ``handsym/data/objects``); the
decision is a network of perceptrons (:mod:`.decision`); the rules of Section 5.7 are in
:mod:`.rules`, the stability of Section 5.5 in :mod:`.stability`, the wrist pose, contacts
and joint angles in :mod:`.synthesis` and :mod:`.methods`, every check of a plan in
:mod:`.checks`, the grasp sites the planner finds in :mod:`.sites`, and the flowchart of
Figure 5.7 in :func:`plan`. Whether
a grasp holds: :mod:`.quality` (wrench space), :mod:`.statics` (forces, torques),
:mod:`.physics` (:func:`simulate`, MuJoCo), joined for a plan in :mod:`.assess`.
"""

from handsym.grasp.object_types import GraspObject, ObjectFileError
from handsym.grasp.objects import library_names, load_library, load_object
from handsym.grasp.physics import PhysicsUnavailable, Rollout, simulate
from handsym.grasp.planner import Plan, plan
from handsym.grasp.quality import GraspQuality, grasp_quality
from handsym.grasp.rules import Action, ActionKind, finger_number, hands_needed
from handsym.grasp.synthesis import GraspError

__all__ = ["load_object", "load_library", "library_names", "plan", "Plan", "GraspObject",
           "ObjectFileError", "GraspError", "Action", "ActionKind", "finger_number",
           "hands_needed", "simulate", "Rollout", "PhysicsUnavailable", "GraspQuality",
           "grasp_quality"]
