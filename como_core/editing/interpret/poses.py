"""Body-relative pose targets: where a freely described pose puts the wrists, elbows, knees and
feet, as data.

"Stretch both arms out in front", "arms out to the sides", "cross the arms", "hands behind the
back", "stand on one leg": the codebook can say parts of these (an elbow straight, a hand in
front of the torso), but not where the hand ends up. Each row of ``POSES`` says it relative to
the body, as ``Aim``s (a joint within a distance of a body point plus an offset in the heading
frame: x the body's left, y up, z forward), and lists the codes that agree with it. The
interpreter reads a row when the instruction's clause matches its descriptions by meaning
(semantic.py embeds them as the intent table's exemplars, exemplars.py) or when the directions
the word tables read on a limb name one (``DIRECTION_POSES``: "point ahead with the right arm"
is the arm out in front). Each aim becomes a JointGoal (plan.py) that refinement realizes.

Rows are written for the right side; the left one is their mirror (x negated, L and R swapped).
In joint names ``{s}`` is the posed side and ``{o}`` the other one. Offsets to an arm's target
are a little longer than an arm (about 0.47 m here), so that the arm straightens towards it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Aim:
    joint: str                              # "{s}_wrist": the joint that goes there
    target: str                             # a joint ("{s}_shoulder", "spine3") or "floor"
    offset: tuple[float, float, float]      # heading frame, right side (x mirrors)
    within: float                           # meters


@dataclass(frozen=True)
class Pose:
    name: str
    limb: str                               # "arm" or "leg": the limb the pose places
    descriptions: tuple[str, ...]           # what it looks like, in words (matched by meaning)
    aims: tuple[Aim, ...]
    codes: dict                             # (type, category name) → code word, right side
    agrees: frozenset = frozenset()         # the directions (vocabulary) the pose agrees with
    both: bool = True                       # no side named: both limbs (else the right one)
    support: bool = False                   # the named side stands: the other one is posed
    extra_parts: tuple[str, ...] = ()       # parts it moves besides the posed limbs


def _d(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(";"))


_ELBOW, _UPPER, _FORE = ("angle", "R-elbow"), ("orientation", "R-shoulder vs R-elbow"), \
    ("orientation", "R-elbow vs R-wrist")
_STRAIGHT = "straight"

POSES: tuple[Pose, ...] = (
    Pose("arms out in front", "arm", _d(
        "arms stretched out in front; hold the arms straight out forward at shoulder height;"
        " reach forward with straight arms; arm extended ahead of the body; push the palm out"
        " in front; zombie arms; point ahead with the arm; hold the hand out in front"),
        (Aim("{s}_wrist", "{s}_shoulder", (0.0, 0.0, 0.6), 0.12),
         Aim("{s}_elbow", "{s}_shoulder", (0.0, 0.0, 0.3), 0.10)),
        {_ELBOW: _STRAIGHT, ("relpos_z", "R-hand vs torso"): "in front of",
         _UPPER: "horizontal", _FORE: "horizontal"},
         agrees=frozenset({"move forward", "straighten", "raise"})),
    Pose("arms out to the sides", "arm", _d(
        "arms out to the sides; spread the arms like wings; arms stretched sideways at shoulder"
        " height; a T pose; like an airplane; open the arms wide to the sides;"
        " hold the arm out to the side; arms like the letter T; stand like a scarecrow on its pole;"
        " a cross shape with the arms; scarecrow arms; arms out, long through the fingertips"),
        (Aim("{s}_wrist", "{s}_shoulder", (-0.6, 0.0, 0.0), 0.12),
         Aim("{s}_elbow", "{s}_shoulder", (-0.3, 0.0, 0.0), 0.10)),
        {_ELBOW: _STRAIGHT, ("relpos_x", "R-hand vs R-shoulder"): "at the right of",
         _UPPER: "horizontal", _FORE: "horizontal"},
         agrees=frozenset({"spread", "straighten", "raise"})),
    Pose("arms up in a V", "arm", _d(
        "arms up in a V; raise the arms diagonally overhead; the arms up and out in a Y shape;"
        " both arms raised wide apart above the head; a victory pose with the arms up in a V;"
        " celebrate a win with both arms thrown up"),
        (Aim("{s}_wrist", "{s}_shoulder", (-0.42, 0.42, 0.0), 0.12),
         Aim("{s}_elbow", "{s}_shoulder", (-0.21, 0.21, 0.0), 0.10)),
        {_ELBOW: _STRAIGHT, ("relpos_y", "R-wrist vs neck"): "above",
         ("relpos_x", "R-hand vs R-shoulder"): "at the right of"},
         agrees=frozenset({"raise", "spread", "straighten"})),
    Pose("arms up, elbows bent", "arm", _d(
        "hands up in surrender; hands up as if under arrest, a holdup, a robbery or a stickup;"
        " don't shoot, hands where I can see them; stick em up; hold the"
        " hands up beside the head with the elbows bent; make a muscle; flex the biceps; show off the muscles like a"
        " bodybuilder; elbows out at shoulder height, forearms pointing up"),
        # (the upper arm out level, the forearm up: elbow and wrist about an upper arm and a
        # forearm from the shoulder, so the elbow folds to about 90 degrees)
        (Aim("{s}_wrist", "{s}_shoulder", (-0.25, 0.21, 0.02), 0.08),
         Aim("{s}_elbow", "{s}_shoulder", (-0.24, 0.0, 0.0), 0.08)),
        {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 90 degrees",
         _UPPER: "horizontal", _FORE: "vertical"},
         agrees=frozenset({"raise", "bend", "spread"})),
    Pose("hands in the pockets", "arm", _d(
        "hands in the pockets; put the hands in the trouser pockets; stuff the hands into the"
        " pockets; hands tucked into the front pockets; thumbs hooked in the pockets"),
        (Aim("{s}_wrist", "{s}_hip", (-0.03, -0.04, 0.07), 0.08),),
        {("relpos_y", "R-wrist vs neck"): "below", _ELBOW: "bent to almost 150 degrees",
         _UPPER: "vertical"},
         agrees=frozenset({"lower", "bend"})),
    Pose("arms straight up", "arm", _d(
        "arms straight up overhead; reach straight up to the sky with straight arms;"
        " both hands high above the head, arms extended; arms raised vertically; hands up in"
        " the air, arms fully stretched"),
        (Aim("{s}_wrist", "{s}_shoulder", (0.0, 0.6, 0.0), 0.12),
         Aim("{s}_elbow", "{s}_shoulder", (0.0, 0.3, 0.0), 0.10)),
        {_ELBOW: _STRAIGHT, ("relpos_y", "R-wrist vs neck"): "above",
         ("relpos_y", "R-hand vs R-shoulder"): "above", _UPPER: "vertical", _FORE: "vertical"},
         agrees=frozenset({"raise", "straighten"})),
    Pose("arm hanging at the side", "arm", _d(
        "let the arm hang at the side; arms relaxed down by the sides; arms hanging loosely;"
        " the arm limp beside the body; rest the arms at the sides; arms down at rest;"
        " arms down at neutral, relaxed; the arm down at the side; arms at the sides"),
        (Aim("{s}_wrist", "{s}_shoulder", (-0.05, -0.6, 0.0), 0.12),
         Aim("{s}_elbow", "{s}_shoulder", (-0.03, -0.3, 0.0), 0.10)),
        {_ELBOW: "bent to almost 170 degrees", ("relpos_y", "R-wrist vs neck"): "below",
         ("relpos_y", "R-hand vs R-shoulder"): "below", _UPPER: "vertical", _FORE: "vertical"},
         agrees=frozenset({"lower", "straighten"})),
    Pose("hands behind the back", "arm", _d(
        "hands behind the back; clasp the hands behind the back; arms held behind the body;"
        " cross the arms behind the back;"
        " hold the wrists together at the lower back; hide the hands behind the back"),
        (Aim("{s}_wrist", "pelvis", (-0.05, 0.03, -0.17), 0.10),),
        {("relpos_z", "R-hand vs torso"): "behind", ("relpos_y", "R-wrist vs neck"): "below",
         _ELBOW: "bent to almost 120 degrees"},
         agrees=frozenset({"move back", "lower", "bend", "bring together"})),
    Pose("arms crossed", "arm", _d(
        "cross the arms; arms folded across the chest; fold the arms; arms folded; arms crossed in front of"
        " the chest; hug yourself; wrap the arms around yourself"),
        (Aim("{s}_wrist", "spine3", (0.13, -0.06, 0.16), 0.10),),
        {("relpos_z", "R-hand vs torso"): "in front of", _ELBOW: "bent to almost 50 degrees"},
         agrees=frozenset({"bend", "bring together", "move forward"})),
    Pose("hands behind the head", "arm", _d(
        "hands behind the head; put the hands behind the head; fingers laced behind the head;"
        " lean back with the hands behind the neck; hands clasped behind the head, elbows out"),
        (Aim("{s}_wrist", "head", (-0.07, 0.0, -0.10), 0.10),),
        {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 30 degrees",
         _UPPER: "horizontal"},
         agrees=frozenset({"move back", "raise", "bend", "bring together"})),
    Pose("hands together in front", "arm", _d(
        "palms pressed together in front of the chest; hands together as in prayer;"
        " praying hands; a namaste greeting;"
        " hold the hands together in front of the body"),
        (Aim("{s}_wrist", "spine3", (0.0, -0.02, 0.25), 0.07),),
        {("relpos_z", "R-hand vs torso"): "in front of", _ELBOW: "bent to almost 60 degrees"},
         agrees=frozenset({"bring together", "move forward", "bend"})),
    Pose("elbows tucked in", "arm", _d(
        "elbows tucked in at the sides; keep the elbows close to the body; arms pressed against"
        " the ribs; pin the elbows to the waist; no flaring of the elbows"),
        (Aim("{s}_elbow", "{s}_shoulder", (0.04, -0.24, -0.02), 0.04),),
        {_UPPER: "vertical"},
         agrees=frozenset({"bring together", "lower", "bend"})),
    Pose("salute", "arm", _d("salute; a military salute; hand to the forehead; touch the brow"
                            " with the hand"),
         (Aim("{s}_wrist", "head", (-0.07, 0.04, 0.09), 0.08),),
         {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 30 degrees"},
         both=False,
         agrees=frozenset({"raise", "bend"})),
    Pose("hand to the ear", "arm", _d("hand cupped behind the ear; listen with a hand to the"
                                      " ear; hand at the ear"),
         (Aim("{s}_wrist", "head", (-0.12, 0.0, 0.0), 0.07),),
         {("relpos_y", "R-wrist vs neck"): "above", _ELBOW: "bent to almost 30 degrees"},
         both=False,
         agrees=frozenset({"raise", "bend"})),
    Pose("arms down and out in an A", "arm", _d(
        "an A pose; arms angled down and out from the body; arms held out diagonally downward;"
        " arms slightly away from the sides, like the letter A; a rest pose for rigging;"
        " arms in an A shape"),
        (Aim("{s}_wrist", "{s}_shoulder", (-0.33, -0.34, 0.0), 0.10),
         Aim("{s}_elbow", "{s}_shoulder", (-0.17, -0.17, 0.0), 0.08)),
        {_ELBOW: _STRAIGHT, ("relpos_y", "R-hand vs R-shoulder"): "below",
         ("relpos_x", "R-hand vs R-shoulder"): "at the right of"},
         agrees=frozenset({"spread", "lower", "straighten"})),
    Pose("shrug", "arm", _d(
        "shrug; shrug with open palms; a shrug, palms up, as if saying who knows;"
        " elbows at the sides, forearms out, palms turned up; an I don't know gesture"),
        (Aim("{s}_wrist", "{s}_shoulder", (-0.16, -0.20, 0.18), 0.08),
         Aim("{s}_elbow", "{s}_shoulder", (-0.06, -0.23, -0.02), 0.08)),
        {_ELBOW: "bent to almost 90 degrees", ("relpos_y", "R-wrist vs neck"): "below",
         ("relpos_z", "R-hand vs torso"): "in front of", _UPPER: "vertical", _FORE: "horizontal"},
         agrees=frozenset({"raise", "bend", "spread", "move forward"})),
    Pose("thinker", "arm", _d(
        "the thinker pose; chin resting on the hand; hand under the chin, deep in thought;"
        " stroke the chin thoughtfully; ponder with a fist at the chin; hmm, let me think"),
        (Aim("{s}_wrist", "head", (-0.02, -0.05, 0.10), 0.07),),
        {_ELBOW: "bent to almost 30 degrees", ("relpos_z", "R-hand vs torso"): "in front of"},
         both=False,
         agrees=frozenset({"raise", "bend"})),
    Pose("fists on the hips", "arm", _d(
        "a superhero pose; fists on the hips, chest out, like superman; a power pose;"
        " stand proud with the hands on the hips; hands on hips like a hero"),
        (Aim("{s}_wrist", "{s}_hip", (-0.08, 0.02, 0.0), 0.08),),
        {("relpos_y", "R-hand vs R-hip"): "ignored", ("relpos_y", "R-wrist vs neck"): "below",
         _ELBOW: "bent to almost 90 degrees"},
         agrees=frozenset({"bend", "lower"})),
    Pose("boxing guard", "arm", _d(
        "a boxer's guard; fists up in front of the face, elbows down; put the guard up;"
        " hands up ready to fight; a fighting stance with the fists raised; cover up like a boxer"),
        (Aim("{s}_wrist", "{s}_shoulder", (0.08, 0.12, 0.24), 0.08),
         Aim("{s}_elbow", "{s}_shoulder", (0.0, -0.18, 0.14), 0.08)),
        {_ELBOW: "bent to almost 40 degrees", ("relpos_z", "R-hand vs torso"): "in front of",
         ("relpos_y", "R-wrist vs neck"): "ignored"},
         agrees=frozenset({"raise", "bend", "move forward"})),
    Pose("dab", "arm", _d(
        "a dab; do a dab; hit the dab; dab like a footballer after a goal; the face buried in"
        " the crook of one elbow, the other arm thrown out straight and up"),
        # the posed arm out straight and up to its side; the other one folded across the face
        (Aim("{s}_wrist", "{s}_shoulder", (-0.34, 0.32, 0.08), 0.10),
         Aim("{s}_elbow", "{s}_shoulder", (-0.17, 0.16, 0.04), 0.08),
         Aim("{o}_elbow", "head", (0.04, -0.03, 0.16), 0.08),
         Aim("{o}_wrist", "{s}_shoulder", (0.0, 0.18, 0.14), 0.10)),
        {_ELBOW: _STRAIGHT, ("relpos_y", "R-wrist vs neck"): "above"},
        both=False,
        agrees=frozenset({"raise", "straighten", "bend"})),
    Pose("feet apart", "leg", _d(
        "feet wide apart; a wide stance; legs spread apart; stand with the legs far apart;"
        " straddle; plant the feet wide"),
        (Aim("{s}_ankle", "{o}_ankle", (-0.65, 0.0, 0.0), 0.08),),
        {("ground", "R-foot"): "on the ground"},
         agrees=frozenset({"spread"})),
    Pose("stand on one leg", "leg", _d(
        "stand on one leg; balance on one foot; lift one foot off the floor and balance;"
        " a flamingo pose; hold one leg up"),
        (Aim("{s}_ankle", "floor", (0.0, 0.3, 0.0), 0.08),
         Aim("{s}_knee", "{s}_hip", (0.0, -0.25, 0.3), 0.10)),
        {("ground", "R-foot"): "ground-ignored", ("angle", "R-knee"): "bent to almost 90 degrees"},
        both=False, support=True,
         agrees=frozenset({"raise", "bend"})),
    Pose("crouch", "leg", _d(
        "crouch down; squat down low; get low with bent knees; sit on the heels; a deep squat;"
        " hunker down"),
        (Aim("pelvis", "floor", (0.0, 0.5, 0.0), 0.08),
         Aim("{s}_knee", "{s}_ankle", (0.0, 0.32, 0.22), 0.10)),
        {("angle", "R-knee"): "bent to almost 90 degrees", ("ground", "R-foot"): "on the ground"},
         agrees=frozenset({"bend", "lower"})),
)
POSE_BY_NAME = {p.name: p for p in POSES}

# Directions the word tables read on named parts that amount to one of the poses: (parts, the
# directions said, all of them, the reference parts it may name) → pose. Absolute directions
# only (a comparative stays a shift); no contact.
_ARM, _FEET = ("hand", "arm", "elbow"), ("foot", "leg")   # (an elbow said with its arm: "elbow extended")
DIRECTION_POSES = (
    (_ARM, frozenset({"raise", "straighten"}), "arms straight up", ("head",)),
    (_ARM, frozenset({"move forward", "straighten"}), "arms out in front", ("torso",)),
    (("arm",), frozenset({"move forward"}), "arms out in front", ()),     # a hand: a shift
    (_ARM, frozenset({"spread"}), "arms out to the sides", ()),
    (_ARM, frozenset({"spread", "straighten"}), "arms out to the sides", ()),
    (_ARM, frozenset({"lower"}), "arm hanging at the side", ()),
    (_ARM, frozenset({"lower", "straighten"}), "arm hanging at the side", ()),
    (_ARM, frozenset({"raise", "spread"}), "arms out to the sides", ()),      # raised sideways
    (_ARM, frozenset({"raise", "spread", "straighten"}), "arms out to the sides", ()),
    (_ARM, frozenset({"move back"}), "hands behind the back", ()),            # "hands behind you"
    (_ARM, frozenset({"bring together", "move back"}), "hands behind the back", ()),  # clasped there
    (_ARM, frozenset({"bring together", "move forward"}), "hands together in front", ("torso",)),
    (("knee", "leg"), frozenset({"bend", "lower"}), "crouch", ()),            # "down on bent knees"
    (_FEET, frozenset({"spread"}), "feet apart", ()),
    # "lift the right foot off the ground", "raise the left knee": that leg is the lifted one
    (_FEET + ("knee",), frozenset({"raise"}), "stand on one leg", ()),
)
# A comparative that names one of these poses takes the pose itself where the source is no
# wider than the level given ("feet wider apart" from feet side by side: a wide stance, not
# 18 cm more of a narrow one): pose → ((type, category name), the widest level that counts).
WIDEN_TO_POSE = {"feet apart": (("distance", "L-foot vs R-foot"), "almost shoulder width apart")}
# actions of the vocabulary whose pose is held where the body goes (a crouch)
ACTION_POSES = {"squat": "crouch"}

# The limb of a body part the word tables name (vocabulary.PARTS names).
LIMB_OF = {"hand": "arm", "arm": "arm", "elbow": "arm", "shoulder": "arm",
           "knee": "leg", "leg": "leg", "foot": "leg", "hip": "leg",
           "toes": "leg"}                   # a contact target: "balance on the right foot"
LIMB_PARTS = {"arm": ("{side} arm", "{side} hand"), "leg": ("{side} leg", "{side} foot")}
