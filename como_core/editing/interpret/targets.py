"""Tables for what the codes alone cannot say: contact targets, stopping, rest poses, degrees.

- ``CONTACTS``: "hands on the hips", "hand on the head", "touch the left knee": a ``JointGoal``
  (plan.py) per moving hand, plus the codes that agree with it (written for the right hand; the
  left one is their mirror). ``pairing`` says which hand goes to a sided target when the
  instruction names none: the same side ("touch the left knee": the left hand) or the opposite
  ("hand on the shoulder": the other side's shoulder).
- ``STILL``/``STANDING``: stopping writes the trajectory codes of standing still and the legs'
  codes of standing, beside a ``RootGoal`` (max speed, feet planted).
- ``REST``: the arm's codes at rest (hanging by the side), used when an action is taken away and
  the source has no step without it to return to.
- ``MARGINS``/``BOUNDED``: a comparative past a category's last level ("bow deeper" when the
  neck is already in front of the pelvis) becomes a ``MeasureGoal`` with this margin in the
  type's unit, unless the measure cannot go further that way (an angle past straight).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Contact:
    name: str                            # as the intent table names it
    pattern: str                         # the target's words
    target: str                          # joint or body point, "{s}" the target's side
    within: float                        # meters
    offset: tuple[float, float, float]   # heading frame, for the right hand (x mirrors)
    codes: dict                          # (type, category name) → word, right hand
    pairing: str = "same"                # sided targets: "same" or "opposite" hand by default
    sided: bool = True                   # the target has a left and a right one
    bow: float = 0.0                     # m the neck goes ahead of the pelvis past the source's:
                                         # a target below a standing arm's reach (the toes)
    elbow: tuple[float, float, float] | None = None   # where the hand's elbow goes, from its
                                         # shoulder (right side): akimbo's elbows stick out


_ELBOW = ("angle", "R-elbow")
CONTACTS: tuple[Contact, ...] = (
    Contact("hip", r"hips?|waist|hip bones?", "{s}_hip", 0.12, (-0.06, 0.0, 0.0),
            {("relpos_y", "R-hand vs R-hip"): "ignored", ("relpos_y", "R-wrist vs neck"): "below",
             _ELBOW: "bent to almost 90 degrees"}, elbow=(-0.20, -0.16, -0.03)),
    Contact("head", r"head|(?:top|back) of (?:the |his |her |their )?head", "head", 0.15,
            (0.0, 0.08, 0.0),
            {("relpos_y", "R-wrist vs neck"): "above", ("relpos_y", "R-hand vs R-shoulder"):
             "above", _ELBOW: "bent to almost 50 degrees"}, sided=False),
    Contact("knee", r"knees?", "{s}_knee", 0.10, (0.0, 0.0, 0.04),
            {("distance", "R-hand vs R-knee"): "very close",      # a hand reaches a knee by
             ("relpos_z", "neck vs pelvis"): "in front of"}),     # leaning over

    Contact("shoulder", r"shoulders?", "{s}_shoulder", 0.10, (0.0, 0.0, 0.0),
            {_ELBOW: "bent to almost 40 degrees"}, pairing="opposite"),
    Contact("face", r"face|eyes|mouth|nose|chin|cheeks?|lips|forehead|brow", "head", 0.12, (-0.04, 0.0, 0.10),
            {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 30 degrees"},
            sided=False),
    # (not "at the elbow": "bend the arm at the elbow" is a bend)
    Contact("elbow", r"(?<!at )(?<!at the )elbows?", "{s}_elbow", 0.10, (0.0, 0.0, 0.03),
            {_ELBOW: "bent to almost 60 degrees", ("relpos_z", "R-hand vs torso"): "in front of"},
            pairing="opposite"),
    Contact("thigh", r"thighs?|lap|upper legs?", "{s}_hip", 0.12, (0.0, -0.20, 0.10),
            {("relpos_y", "R-wrist vs neck"): "below", ("relpos_y", "R-hand vs R-shoulder"): "below"}),
    Contact("ears", r"ears?", "head", 0.10, (-0.10, 0.02, 0.0),
            {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 30 degrees"}),
    Contact("neck", r"(?:back of (?:the |his |her |their )?)?neck|nape", "neck", 0.12,
            (0.0, 0.06, -0.08),
            {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 30 degrees"},
            sided=False),
    Contact("belly", r"belly|stomach|tummy|abdomen", "spine1", 0.12, (0.0, 0.0, 0.12),
            {("relpos_y", "R-wrist vs neck"): "below", _ELBOW: "bent to almost 90 degrees"},
            sided=False),
    Contact("chest", r"chest|heart|breast", "spine3", 0.12, (0.0, 0.05, 0.12),
            {("relpos_y", "R-wrist vs neck"): "ignored", _ELBOW: "bent to almost 60 degrees"},
            sided=False),
    Contact("toes", r"toes?|feet|foot", "{s}_foot", 0.12, (0.0, 0.0, 0.05),
            {("distance", "R-hand vs R-foot"): "very close",
             ("relpos_z", "neck vs pelvis"): "in front of"}, bow=0.45),
    Contact("floor", r"floor|ground", "floor", 0.08, (0.0, 0.0, 0.0),
            {("relpos_y", "R-wrist vs neck"): "below", ("relpos_z", "neck vs pelvis"):
             "in front of"}, sided=False, bow=0.45),
)
CONTACT_BY_NAME = {c.name: c for c in CONTACTS}

# "hand on the chest, elbow out": the hand's elbow out to its side while the hand stays
# (a JointGoal from its shoulder, heading frame, right side; x mirrors)
ELBOW_OUT = ((-0.22, -0.10, 0.02), 0.08)

# The verbs and prepositions that put a hand on a target ("on the hips", "touch the knee").
CONTACT_LEAD = (r"(?:on|onto|upon|against|to|at|across) (?:the )?(?:top of )?"
                r"|cover(?:s|ed|ing)? "
                r"|touch(?:es|ed|ing)? |tap(?:s|ped|ping)? |pat(?:s|ted|ting)? |slap(?:s|ped|ping)? "
                r"|scratch(?:es|ed|ing)? |reach(?:es|ed|ing)? (?:down )?(?:to|for) "
                r"|hold(?:s|ing)? |clutch(?:es|ed|ing)? |grab(?:s|bed|bing)? |rub(?:s|bed|bing)? "
                r"|clasp(?:s|ed|ing)? |cup(?:s|ped|ping)? |shield(?:s|ed|ing)? "
                r"|over (?!(?:the |his |her |their )?head)(?:the )?"     # over the head: above it
                r"|next to (?:the )?|beside (?:the )?|around (?:the )?")

# Verbs that put a hand on a target when one is named ("rest the hand on the knee", "hold the
# belly"); alone they say nothing.
CONTACT_VERBS = (r"rest(?:s|ed|ing)?|lay(?:s|ing)?|laid|plac(?:e|es|ed|ing)|press(?:es|ed|ing)?"
                 r"|clutch(?:es|ed|ing)?|grab(?:s|bed|bing)?|clasp(?:s|ed|ing)?|cup(?:s|ped|ping)?"
                 r"|rub(?:s|bed|bing)?")
# "closer to each other": the two named parts are each other's reference
RECIPROCAL = r"(?:to |from |with |towards )?(?:each other|one another)"

# "feet together", "hands together": the two sides' joints within this distance
TOGETHER = {"hand": ("wrist", 0.10), "foot": ("ankle", 0.12), "leg": ("ankle", 0.12),
            "knee": ("knee", 0.15), "elbow": ("elbow", 0.20)}

# "spread the knees", "hands closer together", "feet further apart": the distance between the
# two sides' joints moves past the source's by this much (m); part → (distance category name,
# margin), each. Knees part with the feet under them (a straight leg cannot swing its knee out).
APART = {"hand": (("L-hand vs R-hand", 0.25),), "arm": (("L-hand vs R-hand", 0.25),),
         "elbow": (("L-elbow vs R-elbow", 0.15),),
         "knee": (("L-knee vs R-knee", 0.25), ("L-foot vs R-foot", 0.22)),
         "foot": (("L-foot vs R-foot", 0.18),), "leg": (("L-foot vs R-foot", 0.18),)}

# A spread or a gathering moves the two sides' joints sideways, not down: where no direction
# says up or down, these heights (type, category name) stay at least the source's (a
# MeasureGoal with no margin), or refinement finds the wider gap by dropping a hand.
LEVEL = {"hand": (("relpos_y", "L-wrist vs neck"), ("relpos_y", "R-wrist vs neck")),
         "arm": (("relpos_y", "L-wrist vs neck"), ("relpos_y", "R-wrist vs neck"))}
VERTICAL = frozenset({"raise", "lower"})

# The head has no codes: "hang the head", "head up" place it from the neck (a JointGoal,
# heading frame: y up, z forward). Direction → offset (m). Skeletons differ: the head joint is
# 6.5 cm over the neck and upright in the Bandai takes, 10 cm and tipped 55 degrees forward in
# HumanML3D's; each point below is one a nod down (a tip back) reaches on both, and far
# enough from both sources' heads for the goal to move them.
HEAD = {"lower": (0.0, 0.01, 0.09), "lean forward": (0.0, 0.01, 0.09),
        "raise": (0.0, 0.08, -0.03), "lean back": (0.0, 0.08, -0.03)}
HEAD_WITHIN = 0.03

# Stopping: trajectory types → their word for standing still; the legs while standing.
STILL = {"root_forward": "stands still", "root_lateral": "no sideways motion",
         "root_turn": "goes straight", "root_vertical": "stays level"}
STANDING = {
    ("angle", "L-knee"): "straight", ("angle", "R-knee"): "straight",
    ("ground", "L-foot"): "on the ground", ("ground", "R-foot"): "on the ground",
    ("ground", "L-knee"): "ground-ignored", ("ground", "R-knee"): "ground-ignored",
    ("distance", "L-foot vs R-foot"): "close", ("distance", "L-knee vs R-knee"): "close",
    ("orientation", "L-hip vs L-knee"): "vertical", ("orientation", "R-hip vs R-knee"): "vertical",
    ("orientation", "L-knee vs L-ankle"): "vertical",
    ("orientation", "R-knee vs R-ankle"): "vertical",
    ("relpos_z", "L-foot vs torso"): "ignored", ("relpos_z", "R-foot vs torso"): "ignored",
    ("relpos_z", "L-knee vs R-knee"): "ignored", ("relpos_y", "L-knee vs R-knee"): "ignored",
    ("relpos_y", "L-foot vs L-hip"): "below", ("relpos_y", "R-foot vs R-hip"): "below",
}
STOP_SPEED = 0.1                         # m/s, the RootGoal's max speed while stopped

# An arm hanging at rest, right side (the left is its mirror).
REST = {("relpos_y", "R-wrist vs neck"): "below", ("relpos_y", "R-hand vs R-shoulder"): "below",
        ("relpos_y", "R-hand vs R-hip"): "ignored", ("relpos_z", "R-hand vs torso"): "ignored",
        ("angle", "R-elbow"): "bent to almost 170 degrees",
        ("orientation", "R-shoulder vs R-elbow"): "vertical",
        ("orientation", "R-elbow vs R-wrist"): "vertical",
        # the trunk upright: where a bow goes away (detectors.Sign.rest)
        ("orientation", "pelvis vs neck"): "vertical", ("relpos_z", "neck vs pelvis"): "ignored"}

# An action that takes a foot off the floor (a hop, a kick): the foot's height past the
# source's, in meters, on the steps its codes lift it (the code alone says only "above 10 cm",
# and the refinement keeps feet near where the source had them)
LIFT = {"ground": 0.15}
# Both feet lifted at once (a hop): no foot bears the body, so each one's joints go up to a hop's
# height above the floor (meters; JointGoals within AIRBORNE_WITHIN), which a height past the
# source's alone does not reach between the sampled steps
AIRBORNE = (("{s}_ankle", 0.20), ("{s}_foot", 0.16))
AIRBORNE_WITHIN = 0.04
# A foot an edit puts back on the floor where the source lifted it (a kick taken away): its
# ankle this high above the floor (meters, within AIRBORNE_WITHIN)
PLANTED = {"foot": (("{s}_ankle", 0.09),)}        # by the kind of the ground code's joint
# Degrees past the last level: the margin per threshold type (its unit), and the ends a measure
# cannot pass (level index, -1 the last): bending past 0 degrees, straighter than straight,
# closer than touching, tilting past vertical or horizontal, below the floor.
MARGINS = {"angle": 15.0, "distance": 0.15, "relpos_x": 0.15, "relpos_y": 0.15,
           "relpos_z": 0.15, "orientation": 10.0, "ground": 0.05}

# A bow is deeper than its code says: "in front of" starts at a 15 cm lean of the neck over the
# pelvis (about 17 degrees); a bow or bending over is 30 degrees and more. Direction name →
# (type, category name, direction, margin past the source).
DEEP = {"lean forward": ("relpos_z", "neck vs pelvis", 1, 0.30),
        "lean back": ("relpos_z", "neck vs pelvis", -1, 0.10),
        # upright: the trunk's tilt from the vertical well under the source's (bend.lean_trunk)
        "stand upright": ("orientation", "pelvis vs neck", -1, 12.0)}
# "bend the knees further", "less bend in the elbows": the angle itself moves this many degrees
# past the source's per level shifted, on every frame (the codes' bins alone fall short: the
# refinement reads them on sampled frames, and the decoder's bends are softer)
MEASURED = {"angle": 7.0}
BOUNDED = {("angle", 0), ("angle", -1), ("distance", 0), ("orientation", 0),
           ("orientation", -1), ("ground", 0)}


# "raise the arms to shoulder height": where the wrist goes, from its own shoulder, by the body
# point said (heading frame, right side; about an arm's length, so the arm reaches out there)
HEIGHTS = {"shoulder": (0.0, 0.0, 0.55), "eye": (0.0, 0.2, 0.5), "head": (0.0, 0.25, 0.48),
           "chest": (0.0, -0.15, 0.52), "belly": (0.0, -0.3, 0.45), "stomach": (0.0, -0.3, 0.45),
           "waist": (0.0, -0.38, 0.38), "hip": (0.0, -0.42, 0.33)}
HEIGHT_WITHIN = 0.10
# a knee lifted "to hip / waist height" is the thigh up level: the leg lifted, no hand height
KNEE_HEIGHTS = ("hip", "waist", "belly", "stomach")
HEIGHT_LOW = -0.4     # a height said with no verb raises the hand to it, unless it is this low (the hip)
# "a bit higher": how far past the source's a weak comparative moves a three-level position
SLIGHTLY = {"relpos_y": 0.12, "relpos_x": 0.12, "relpos_z": 0.12}
# the types an amount said in units moves past the source ("10 cm lower", "20 degrees more"):
# metres for positions and distances, degrees for a hinge's angle
STATED_UNITS = ("relpos_x", "relpos_y", "relpos_z", "distance", "angle")
