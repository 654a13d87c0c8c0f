"""An example task tree that embeds PlaceByTouch: receive the object by hand-over, place it by touch
(retrying once with the PCA baseline if the learned estimator fails), back the gripper off.

    Task (Sequence, memory)
    ├── WaitForGrasp                      object felt on both pads
    ├── PlaceOrRetry (Selector, memory)
    │   ├── PlaceByTouch                  namespace /task/place, estimator from the caller
    │   └── Retry (Sequence, memory)
    │       ├── CanRetry                  only if the first run failed before touching the table
    │       ├── UsePCA                    /task/place/estimator := "pca"
    │       └── PlaceByTouchRetry         same namespace, so the same parameters and outputs
    └── BackOff                           gripper straight back along its approach axis

How a user remaps and chooses: ``namespace`` puts every key of the subtree under it (results at
``<namespace>/result``); the estimator is the blackboard key ``<namespace>/estimator``.
"""

from __future__ import annotations

import py_trees

from place_skill.task_behaviours import BackOff, CanRetry, WaitForGrasp
from trees.place_by_touch import create_place_by_touch


def create_handover_place_task(
    namespace: str = "/task/place", estimator: str = "tactile", fallback_estimator: str = "pca", back_off: float = 0.12, **config
) -> py_trees.behaviour.Behaviour:
    place = create_place_by_touch("PlaceByTouch", namespace, estimator=estimator, **config)
    retry = py_trees.composites.Sequence("Retry", memory=True)
    retry.add_children([
        CanRetry(namespace=namespace),
        py_trees.behaviours.SetBlackboardVariable(
            "UsePCA", variable_name=f"{namespace}/estimator", variable_value=fallback_estimator, overwrite=True
        ),
        create_place_by_touch("PlaceByTouchRetry", namespace, **config),
    ])
    place_or_retry = py_trees.composites.Selector("PlaceOrRetry", memory=True, children=[place, retry])
    root = py_trees.composites.Sequence("Task", memory=True)
    root.add_children([WaitForGrasp(), place_or_retry, BackOff(distance=back_off)])
    return root
