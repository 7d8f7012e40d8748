"""The fine-step reference of a scene of step_control_seeds.csv, shared by
step_control_table.py and ratchet/front.py: the old control at a fine d_max, the first of
these that was measured."""

REF = {"smooth": [("fastest", "0.0005")], "gear": [("fastest", "0.001"), ("fastest", "0.0005")],
       "ratchet": [("fastest", "0.0005")]}


def reference(groups, scene):
    """The rows of `scene`'s reference in `groups` ((scene, control, d_max) -> rows), or
    None."""
    for setting in REF.get(scene.split("-")[0], []):
        if (scene,) + setting in groups:
            return groups[(scene,) + setting]
    return None
