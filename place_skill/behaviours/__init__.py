"""The phases of placing by touch as py_trees behaviours (one per module), and a clock Timeout.

1. :class:`EstimatePlacingNormal` - validate parameters, wait for data, windowed estimate
2. :class:`AlignObject` - turn the estimated placing normal upright (IK + TOPP-RA), slip check
3. :class:`LowerUntilContact` - descend until tactile, force and motion agree on a contact
4. :class:`VerifyAndCorrect` - measure the tilt at contact; lift, correct, lower again if needed
5. :class:`ReleaseAndRetract` - open only when the table carries the object, leave when it stayed

:class:`TurnBaseDown` runs 2-4 again, base down, after a probe landed a box on a side.
"""

from place_skill.behaviours.align import AlignObject
from place_skill.behaviours.descent import LowerUntilContact
from place_skill.behaviours.estimate import EstimatePlacingNormal
from place_skill.behaviours.release import ReleaseAndRetract
from place_skill.behaviours.reorient import TurnBaseDown
from place_skill.behaviours.timeout import ClockTimeout
from place_skill.behaviours.verify import VerifyAndCorrect

__all__ = ["AlignObject", "ClockTimeout", "EstimatePlacingNormal", "LowerUntilContact", "ReleaseAndRetract", "TurnBaseDown", "VerifyAndCorrect"]
