"""The offline interpreter's vocabulary, as tables: words → body parts, directions, speeds, actions,
moods and time windows (timing.py). The interpreter reads these rows; it has no branch per word.

Patterns are regular expressions over the normalized instruction (lower case, hyphens and
punctuation turned into spaces), matched on word boundaries. Where a row names codes, it names them
by the codebook's own words ("above", "bent to almost 90 degrees") and categories by their type and
readable name, so a typo is caught by the tests against the codebook rather than producing a silent
wrong edit. Signs are never written here: whether a word raises or lowers a level comes from where
that word sits in its threshold type's word order.
"""

from __future__ import annotations

from dataclasses import dataclass

# -- body parts ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Part:
    name: str                  # readable name ("hand")
    singular: str              # pattern for one ("hand|wrist")
    plural: str | None         # pattern for both ("hands|wrists"); None for midline parts
    joints: tuple[str, ...]    # the joints the part moves; "{s}" is the side prefix, L or R
    body_parts: tuple[str, ...] = ()  # codebook body parts ("{side} arm"), for holding a part


PARTS: tuple[Part, ...] = (
    Part("hand", r"hand|wrist|palm|fist|mitt|paw", r"hands|wrists|palms|fists|mitts|paws", ("{s}_wrist",),
         ("{side} hand",)),
    Part("arm", r"arm|forearm|biceps?", r"arms|forearms|biceps", ("{s}_elbow", "{s}_wrist"),
         ("{side} arm", "{side} hand")),
    Part("elbow", r"elbow", r"elbows", ("{s}_elbow",), ("{side} arm",)),
    Part("shoulder", r"shoulder", r"shoulders", ("{s}_shoulder",), ("{side} arm",)),
    Part("knee", r"knee", r"knees", ("{s}_knee",), ("{side} leg",)),
    Part("leg", r"leg|shin|thigh", r"legs|shins|thighs", ("{s}_knee", "{s}_ankle", "{s}_foot"),
         ("{side} leg", "{side} foot")),
    Part("foot", r"foot|ankle", r"feet|ankles", ("{s}_foot", "{s}_ankle"), ("{side} foot",)),
    Part("hip", r"hip|waist", r"hips", ("{s}_hip",), ("{side} leg",)),
    Part("head", r"head|neck|noggin|skull", None, ("neck",), ("head",)),
    Part("torso", r"torso|upper body|body|chest|trunk|spine|belly|stomach|tummy", None, ("neck",),
         ("torso", "head")),
)

SIDES = {"left": ("L",), "right": ("R",), "both": ("L", "R")}
SIDE_NAMES = {"L": "left", "R": "right"}

# A part mention preceded by one of these is a reference point ("closer to the right shoulder",
# "above the head"), not a part that moves.
REFERENCE_WORDS = r"to|from|towards?|above|over|below|under|beneath|behind|of|than"

# -- directions ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Direction:
    name: str                              # readable ("raise")
    pattern: str
    kind: str                              # "verb"/"state" (absolute) or "comparative" (shift)
    moves: tuple[tuple[str, str], ...]     # (threshold type, the word the codes move towards)
    default_part: str | None = None        # a part the direction implies ("lean" → torso)


_BEND = (("angle", "bent to almost 10 degrees"),)
_LIMB = r"(?:the |both )?(?:left |right )?(?:arms?|legs?|knees?|elbows?)\b"   # "straighten up the legs"
_STRAIGHTEN = (("angle", "straight"),)
_RAISE = (("relpos_y", "above"), ("ground", "ground-ignored"))
_LOWER = (("relpos_y", "below"), ("ground", "on the ground"))
_SPREAD = (("distance", "very wide"),)
_GATHER = (("distance", "very close"),)
_FORWARD = (("relpos_z", "in front of"),)
_BACKWARD = (("relpos_z", "behind"),)

# In match order: longer phrases first, so that "lean back" is not read as "lean" + "back".
DIRECTIONS: tuple[Direction, ...] = (
    Direction("lean forward", r"bow(?:s|ed|ing)? (?:\w+ ){0,4}?(?:deeper|lower|further|farther|more)"
              r"(?: forwards?| down)?|(?:a )?deeper bow"
              r"|lean(?:s|ed|ing)? (?:further|more|even more|deeper) (?:forwards?|over)"
              r"|bend(?:s|ing)? (?:further|farther|more|even more|deeper) (?:forwards?|over|down)",
              "comparative", _FORWARD, "torso"),
    Direction("lean back", r"(?:lean(?:s|ed|ing)?|tip(?:s|ped|ping)?|tilt(?:s|ed|ing)?) back(?:wards?)?",
              "verb", _BACKWARD, "torso"),
    Direction("stand upright", r"upright posture", "verb", (("relpos_z", "ignored"),), "torso"),
    Direction("lean forward", r"lean(?:s|ed|ing)?(?: forwards?| over)?|bow(?:s|ed|ing)?"
              r"|(?:bend|fold)(?:s|ing)? (?:down|over|forwards?)"
              r"|(?:bend|curve|round|curl)(?:s|ed|ing)? (?:the |your |his |her )?(?:back|spine|upper body|torso)"
              r"|stoop(?:s|ed|ing)?(?: over| down| forwards?)?", "verb", _FORWARD, "torso"),
    Direction("bend", r"deeper|more bent", "comparative", _BEND),
    # ("fold the arms" crosses them: a pose, poses.py)
    Direction("bend", r"bend(?:s|ing)?|bent|flex(?:es|ed|ing)?"
              r"|crook(?:s|ed|ing)?(?= (?:the |both )?(?:left |right )?(?:arms?|elbows?|legs?|knees?)\b)",
              "verb", _BEND),
    Direction("straighten", r"straighter", "comparative", _STRAIGHTEN),
    Direction("straighten", rf"straighten(?:s|ed|ing)?(?: out| up(?= {_LIMB}))?"
              r"|straight|extend(?:s|ed|ing)?|unbend"
              r"|lock(?:s|ed|ing)?(?: out)?|stretch(?:es|ed|ing)?(?: out)?|stiff(?:en|ened|ly)?|rigid",
              "verb", _STRAIGHTEN),
    Direction("raise", r"higher", "comparative", _RAISE),
    Direction("raise", r"rais(?:e|es|ed|ing)|lift(?:s|ed|ing)?|upwards?|up|high|above|overhead"
              r"|skywards?|aloft|off the (?:ground|floor)"
              r"|over(?= (?:the |his |her |your |their |my )?(?:head|noggin|skull))"
              r"|(?:up )?in(?:to)? the air|pick(?:s|ed|ing)? up",
              "verb", _RAISE),
    # "lower the hand" is a verb; "keep the hand lower" a comparative
    Direction("lower", r"(?<=\w )lower", "comparative", _LOWER),
    Direction("lower", r"lower(?:s|ed|ing)?|drop(?:s|ped|ping)?|downwards?|down|below|low"
              r"|hang(?:s|ing)?(?: down)?", "verb",
              _LOWER),
    Direction("spread", r"wider|further apart|farther apart", "comparative", _SPREAD),
    Direction("spread", r"spread(?:s|ing)?|apart|wide|open|widen(?:s|ed|ing)?"
              r"|out (?:to (?:the|both|either) sides?|sideways)|sideways"
              r"|(?<=elbow )out|(?<=elbows )out", "verb", _SPREAD),
    Direction("bring together", r"closer|narrower|nearer", "comparative", _GATHER),
    Direction("bring together", r"together|close|closed|narrow|join", "verb", _GATHER),
    Direction("move forward", r"out (?:in front|ahead|forwards?)|forwards?|in front|(?:out )?front|ahead",
              "verb",
              _FORWARD),
    Direction("move back", r"backwards?|behind|back", "verb", _BACKWARD),
    Direction("move left", r"to the left|leftwards?", "verb", (("relpos_x", "at the left of"),)),
    Direction("move right", r"to the right|rightwards?", "verb",
              (("relpos_x", "at the right of"),)),
)

VERB_DIRECTIONS = {d.name: d for d in reversed(DIRECTIONS) if d.kind == "verb"}

# Directions said in phrases that other tables would take apart, read before them all:
# "bend at the waist" (the waist is where the torso folds, not what moves), "dont bend the knees"
# (a state, not an action taken away), "stand up straight" (the trunk, not the legs).
_PRONOUN = r"(?:him|her|them|yourself|himself|herself) "
EARLY_DIRECTIONS = (
    ("stand upright", r"(?:stand(?:s|ing)?|sit(?:s|ting)?) (?:up )?(?:straight|straighter|tall|taller|upright)"
                      rf"|straighten(?:s|ed|ing)? (?:up(?! {_LIMB})"
                      r"|(?:the |your |his |her )?(?:back|spine))"
                      r"|(?:no|not|don t|dont|stop|without|never) slouch(?:ing)?|straight back"),
    ("lean forward", r"(?:bend(?:s|ing)?|bent|fold(?:s|ed|ing)?|hinge(?:s|d|ing)?|lean(?:s|ed|ing)?"
                     r"|break(?:s|ing)?|broken"
                     rf"|tip(?:s|ped|ping)?|tilt(?:s|ed|ing)?) (?:{_PRONOUN})?(?:(?:over|down|forwards?) )?"
                     r"(?:at|from) (?:the |your |his |her )?(?:waist|hips?)"
                     r"|hunch(?:es|ed|ing)? (?:over|forwards?)|slouch(?:es|ed|ing)?"
                     # a curled back is a trunk folded forward ("back all curled up")
                     r"|(?:back|spine)(?: (?:all|is|gets|so))? (?:curled|curved|rounded|hunched)(?: (?:up|over))?"
                     r"|(?:curled|curved|rounded|hunched)(?: up)? (?:back|spine)|curl(?:s|ed|ing)? (?:up|over)"),
    ("straighten", r"(?:no|not|don t|dont|do not|never|without|stop) (?:bent|bend(?:s|ing)?|bending)"
                   r"(?= (?:the |his |her |your |any )?(?:elbows?|knees?|arms?|legs?)\b)"
                   # "don't let the elbows bend (at all)": the part between the negation and the verb
                   r"|(?:don t|dont|do not|never|no) (?:let |allow |have |make )?(?:the |his |her |your |any )?"
                   r"(?:(?:left|right|both) )?(?:elbows?|knees?|arms?|legs?) (?:to )?(?:bend|bending|bent)"),
)
# "above shoulder level": the word after a body point that only says "the height of it"
LEVEL_OF = "|".join(rf"(?<={p} )(?:level|height)|(?<={p}s )(?:level|height)"
                    for p in ("shoulder", "head", "chest", "waist", "hip", "eye", "knee", "belly"))

# a paired part named without a side, when the source does not show which: both, for these
# threshold types of a direction ("bend the knee more" in a walk)
BOTH_WHEN_VAGUE = ("angle",)

# "don't bend the knees as much", "not so high": (the negation, the degree) read as "less".
# (A direction's own word stays for the direction table: "not so high" is less raised.)
NOT_AS_MUCH = (r"don t|dont|do not|does not|doesn t|shouldn t|shouldnt|should not|not",
               r"(?:as|so|that|too)(?: (?:much|far|deep(?:ly)?|hard))?(?= (?:high|wide|low|bent)\b)"
               r"|(?:as|so|that|too) (?:much|far|deep(?:ly)?|hard)")
# verbs of a state after a side ("..., the right one stays down"): a clause of its own
STATE_VERBS = r"stays?|remains?|keeps?|goes|go|comes?|hangs?|rests?|is|does|should"

# Words that make any direction comparative; -1 turns it around ("less bent" = straighter).
COMPARATIVE_MARKERS = {"more": 1, "further": 1, "farther": 1, "even": 1, "harder": 1, "less": -1,
                       "shallower": -1, "bigger": 1, "larger": 1, "smaller": -1}
# "bent at a right angle", "90 degrees": a hinge's angle said in degrees (the first group)
ANGLE = (r"(?:(?:at|to|about|around|almost|nearly|by|until|till|up to|like) )?(?:a )?(right) angle"
         r"|(?:(?:at|to|about|around|almost|nearly|by|until|till|up to|like) )?(\d+) ?(?:degrees?|degs?|deg)"
         # "knees at 90": a bare number right after a hinge is its angle
         r"|(?:(?<=knee )|(?<=knees )|(?<=elbow )|(?<=elbows )|(?<=bend )|(?<=bent )|(?<=flex ))(?:at|to) (\d+)"
         r"(?! ?(?:s|secs?|seconds?|frames?|steps?|percent|times|x|cm|mm|m|inch\w*)\b)")
RIGHT_ANGLE = 90.0
HINGE_PARTS = ("knee", "elbow")   # an angle said of these with no verb is a bend to it
DEEP_DEGREES = 45.0          # a lean said in degrees from this on is a strong one
# A comparison ("like marching", "like bowing to someone") that only restates the edit: these
# words may stand in it besides the word tables' own
SIMILE_FILLER = frozenset("someone somebody people he she s is was were doing does did".split())

# "the waving arm", "the kicking leg": which side, by what it does in the source (an action's
# word before a part's noun names the part, it adds no action)
ACTING_PART = r"(?= (?:arm|hand|leg|foot|elbow|knee|wrist)s?\b)"

# "the raised hand": a direction's word before a part's noun says which side (detectors' sign)
ACTING_DIRECTIONS = (("raise", r"rais(?:ed|ing)|lift(?:ed|ing)|uplifted"),)

# "raise the arms to shoulder height", "level with the head": where the hand goes up or down to
HEIGHT = (r"(?:(?:up|down) )?(?:(?:to|at|until|till) )?(?:about |around |roughly )?(?:the |your |his |her )?"
          r"(?P<h>shoulder|head|chest|waist|hip|eye|belly|stomach)s? (?:height|level|high)"
          r"|(?:level|even) with (?:the |your |his |her )?(?P<h2>shoulder|head|chest|waist|hip|eye)s?")

# "the bow is too deep", "raising them way too much": less of it ("too" alone is "also"; a
# direction's own word stays for the direction table)
TOO = r"too(?= (?:high|low|wide|bent|far apart)\b)|too (?:much|far|deep(?:ly)?|hard|big|strong(?:ly)?)\b"

# "..., he's raising them way too much": a remark on the source that says what is overdone, a
# clause of its own (read with TOO, it agrees with the clause before it instead of opposing it)
TOO_REMARK = r"(?:he|she|they|it) (?:s|is|are|re) (?:\w+ing\b|(?=(?:\w+ ){0,2}too\b))(?=[^,;]*\btoo\b)"

# "the hand's not high enough": more of the direction it names
NOT_ENOUGH = r"not(?= (?:\w+ ){0,2}enough\b)|enough"
# "the wave is too small", "it's kinda weak": more of it (read before the strengths)
TOO_LITTLE = (r"(?:too|so|kinda|kind of|a bit|really|way too)"
              r" (?:small|little|weak|tiny|timid|limp|shallow|short|subtle)"
              r"|(?:(?<=is )|(?<=re )|(?<= s ))(?:small|weak|tiny|timid|limp)")

# "swing the arms more" (a part or an action with more/less and no direction): how much wider
# its angles and distances swing about their median.
AMPLIFY = 2.0
AMPLIFIED_TYPES = ("angle", "distance")

# "keep the knees bent": the state holds over the window (absolute, default throughout).
# a simile's lead, as "like" is: what follows it says the edit ("as if very tired")
AS_IF = r"as (?:if|though)"
KEEP = (r"keep(?:s|ing)?|hold(?:s|ing)?|stay(?:s|ing)?|remain(?:s|ing)?|maintain(?:s|ing)?"
        r"|leave(?:s)?|leaving")

# How much, as a small grammar: a small unit said with an optional size ("a tiny bit", "a
# notch", "a hair"), a hedge ("barely", "ever so slightly"), a fraction ("half as much"); a
# large amount, an extreme ("max", "all the way", "as far as he can") or a multiple ("twice as
# wide", "3 times deeper"). A pace's multiple ("twice as fast") is read before, by pace.py.
_SMALL_UNIT = r"bit|touch|tad|hair|smidge|smidgen|notch|nudge|fraction|skosh|little"
_AS_FAR = r"(?:much|far|high|low|deep|wide|bent|hard|big|close|straight)"
STRENGTHS = (
    ("weak", rf"(?:just |only )?(?:a |one )(?:(?:tiny|teeny|wee|small|little|lil|little tiny|tiny little) )?"
             rf"(?:{_SMALL_UNIT})|(?:a |the )?(?:very )?(?:slight|gentle|subtle|mild|small)(?= \w+)"
             r"|(?:ever so |very |just )?slightly|somewhat|mildly|marginally|(?:just |only )?barely|a little"
             rf"|half as {_AS_FAR}|a little less|lil"),
    ("strong", r"a (?:good|fair|big|huge|great|whole|decent) (?:bit|deal|amount|lot|chunk)|a (?:whole )?bunch"
               r"|deep(?:ly)?|fully|very|much|a lot|a ton|lots|loads|tons|heaps|far|really|way|completely"
               r"|extra|incredibly|hella|mega"
               r"|all the way|extremely|totally|hugely|massively|super|properly|seriously|real(?= \w+)"
               r"|max(?:imum|imally|ed out)?|to the max|as (?:much|far|high|low|deep|wide) as"
               r" (?:possible|(?:he|she|they|it|you) (?:can|could))"
               r"|(?:twice|double|triple|thrice|(?:two|three|four|five|\d+) ?(?:times|x))"
               rf"(?= (?:as {_AS_FAR}|more|further|deeper|higher|lower|wider|closer|straighter)\b)"),
)
# A distance said in units ("10 cm lower", "by 5 inches"): the edit moves the measure that far
# past the source (a MeasureGoal), metres per unit.
AMOUNT = (r"(?:by )?(\d+(?:\.\d+)?) ?(cm|centimet(?:er|re)s?|mm|millimet(?:er|re)s?|inch(?:es)?"
          r"|in(?= (?:higher|lower|wider|closer|further|more|less|up|down|apart|forwards?|back)\b)"
          r"|met(?:er|re)s?|m(?= (?:higher|lower|wider|closer|further|more|less|up|down|apart)\b))")
UNITS = {"c": 0.01, "m": 0.001, "i": 0.0254}      # by the unit's first letter ("m": mm; metres below)
METRES = r"met(?:er|re)s?|m"

# Comparative shifts, in levels, per threshold type and strength (default: the other types).
SHIFT_AMOUNTS = {
    "angle": {"weak": 1, "normal": 3, "strong": 5},      # 10-degree bins
    "distance": {"weak": 1, "normal": 2, "strong": 3},   # 10-centimetre bins
    None: {"weak": 1, "normal": 1, "strong": 2},         # three-level positions, ground contact
}

# Absolute targets on the ordered scales, per (type, direction word) and strength: "keep the knees
# deeply bent" means at least as bent as "bent to almost 90 degrees". Other types: the word itself.
TARGETS = {
    ("angle", "bent to almost 10 degrees"): {"weak": "bent to almost 150 degrees",
                                             "normal": "bent to almost 110 degrees",
                                             "strong": "bent to almost 90 degrees"},
    ("angle", "straight"): {"weak": "bent to almost 170 degrees", "normal": "straight",
                            "strong": "straight"},
    ("distance", "very wide"): {"weak": "almost spread", "normal": "spread", "strong": "wide"},
    ("distance", "very close"): {"weak": "close", "normal": "slightly close",
                                 "strong": "very close"},
}

# Targets that depend on the part: arms spread out to the sides put the wrists well over a
# meter apart, where spread feet are half a meter apart. (parts, (type, word)) → by strength.
PART_TARGETS = {
    (("arm", "hand", "elbow"), ("distance", "very wide")): {"weak": "wide", "normal": "very wide",
                                                           "strong": "very wide"},
}

# Absolute positions say where a moving joint ends up relative to the body: "raise the hand" puts
# the wrist above the neck, the shoulders and the hips, but "raise the knee" puts the knee above the
# other knee only (not above the neck). Moving-joint kind → kinds of the joints it is compared to.
ANCHORS: dict[str, dict[str, tuple[str, ...]]] = {
    "above": {"wrist": ("neck", "shoulder", "hip", "wrist"), "elbow": ("elbow",),
              "knee": ("knee",)},
    "below": {"wrist": ("neck", "shoulder")},
    "in front of": {"wrist": ("torso",), "foot": ("torso",), "neck": ("pelvis",)},
    "behind": {"wrist": ("torso",), "foot": ("torso",), "neck": ("pelvis",)},
    "ignored": {"neck": ("pelvis",)},          # upright: the neck over the pelvis
    "at the left of": {"wrist": ("shoulder",), "foot": ("hip",), "neck": ("pelvis",)},
    "at the right of": {"wrist": ("shoulder",), "foot": ("hip",), "neck": ("pelvis",)},
}

# -- actions ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Action:
    name: str
    pattern: str
    body_parts: tuple[str, ...]   # codebook parts it moves, "{side}" filled in ("right arm")
    sided: bool                   # one side at a time (a wave) or both (a clap)
    codes: dict | None = None     # (type, category name) → code words: its pose, for adding it
    mode: str = "cycle"           # "cycle": repeat the words; "once": spread them over the window
    locomotion: bool = False      # the whole body travels: stopping it is a stop (targets.STILL)


# Sided actions are written for the right side; the left side is their mirror image through the
# codebook's mirror map.
ACTIONS: tuple[Action, ...] = (
    Action("wave", r"wav(?:e|es|ed|ing)", ("{side} arm", "{side} hand"), True, {
        ("relpos_y", "R-wrist vs neck"): ["above"],
        ("relpos_y", "R-hand vs R-shoulder"): ["above"],
        ("relpos_y", "R-hand vs R-hip"): ["above"],
        ("angle", "R-elbow"): ["bent to almost 100 degrees", "bent to almost 100 degrees",
                               "bent to almost 140 degrees", "bent to almost 140 degrees"],
        ("relpos_x", "R-hand vs R-shoulder"): ["ignored", "ignored", "at the right of",
                                               "at the right of"],
    }),
    Action("clap", r"clap(?:s|ped|ping)?", ("left hand", "right hand"), False, {
        ("distance", "L-hand vs R-hand"): ["very close", "very close", "shoulder width apart",
                                           "shoulder width apart"],
        ("relpos_z", "L-hand vs torso"): ["in front of"],
        ("relpos_z", "R-hand vs torso"): ["in front of"],
        ("relpos_y", "L-hand vs L-hip"): ["above"],
        ("relpos_y", "R-hand vs R-hip"): ["above"],
        ("relpos_y", "L-wrist vs neck"): ["below"],
        ("relpos_y", "R-wrist vs neck"): ["below"],
    }),
    Action("squat", r"squat(?:s|ted|ting)?|crouch(?:es|ed|ing)?|sit(?:s|ting)? down",
           ("left leg", "right leg"), False, {
        ("angle", "L-knee"): ["bent to almost 130 degrees", "bent to almost 90 degrees",
                              "bent to almost 90 degrees", "bent to almost 130 degrees"],
        ("angle", "R-knee"): ["bent to almost 130 degrees", "bent to almost 90 degrees",
                              "bent to almost 90 degrees", "bent to almost 130 degrees"],
        ("orientation", "L-hip vs L-knee"): ["ignored", "horizontal", "horizontal", "ignored"],
        ("orientation", "R-hip vs R-knee"): ["ignored", "horizontal", "horizontal", "ignored"],
        ("ground", "L-foot"): ["on the ground"],
        ("ground", "R-foot"): ["on the ground"],
    }, mode="once"),
    Action("jump", r"jump(?:s|ed|ing)?|hop(?:s|ped|ping)?|leap(?:s|ed|ing)?",
           ("left leg", "right leg", "left foot", "right foot"), False, {
        ("angle", "L-knee"): ["bent to almost 110 degrees", "straight", "straight",
                              "bent to almost 110 degrees"],
        ("angle", "R-knee"): ["bent to almost 110 degrees", "straight", "straight",
                              "bent to almost 110 degrees"],
        ("ground", "L-foot"): ["on the ground", "ground-ignored", "ground-ignored",
                               "on the ground"],
        ("ground", "R-foot"): ["on the ground", "ground-ignored", "ground-ignored",
                               "on the ground"],
    }, mode="once"),
    Action("kick", r"kick(?:s|ed|ing)?", ("{side} leg", "{side} foot"), True, {
        ("angle", "R-knee"): ["bent to almost 90 degrees", "straight", "straight",
                              "bent to almost 130 degrees"],
        ("ground", "R-foot"): ["ground-ignored"],
        ("relpos_z", "R-foot vs torso"): ["ignored", "in front of", "in front of", "ignored"],
        ("relpos_y", "R-foot vs R-hip"): ["below", "ignored", "ignored", "below"],
    }, mode="once"),
    # known actions without a pose of their own: they can be stopped, or located for a speed edit
    Action("walk", r"walk(?:s|ed|ing)?|step(?:s|ped|ping)?|strid(?:e|es|ing)|march(?:es|ing)?",
           ("left leg", "right leg", "left foot", "right foot"), False, locomotion=True),
    Action("run", r"run(?:s|ning)?|jog(?:s|ging)?|sprint(?:s|ing)?",
           ("left leg", "right leg", "left foot", "right foot"), False, locomotion=True),
    Action("punch", r"punch(?:es|ed|ing)?|box(?:es|ing)?|jab(?:s|bed|bing)?",
           ("{side} arm", "{side} hand"), True, {
        ("angle", "R-elbow"): ["bent to almost 60 degrees", "straight", "straight",
                               "bent to almost 60 degrees"],
        ("relpos_z", "R-hand vs torso"): ["ignored", "in front of", "in front of", "ignored"],
        ("relpos_y", "R-wrist vs neck"): ["below", "ignored", "ignored", "below"],
        ("relpos_y", "R-hand vs R-shoulder"): ["below", "ignored", "ignored", "below"],
    }, mode="once"),
    Action("swing arms", r"swing(?:s|ing)?|pump(?:s|ed|ing)?"
           r"|driv(?:e|es|ing)(?= (?:the |those |his |her )?(?:arms?|elbows?)\b)",
           ("left arm", "right arm", "left hand", "right hand"),
           False),
    Action("dance", r"danc(?:e|es|ed|ing)",
           ("left arm", "right arm", "left leg", "right leg", "left foot", "right foot"), False),
)

# Verbs that start a new clause after "and" ("raise the left hand and bend the right knee"; but
# "raise the left and right hands" is one clause).
CLAUSE_VERBS = (r"rais(?:e|es)|lift(?:s)?|lower(?:s)?|drop(?:s)?|bend(?:s)?|straighten(?:s)?"
                r"|extend(?:s)?|spread(?:s)?|open(?:s)?|bring(?:s)?|move(?:s)?|put(?:s)?|keep(?:s)?"
                r"|hold(?:s)?|stop(?:s)?|don t|do not|wave(?:s)?|clap(?:s)?|squat(?:s)?"
                r"|crouch(?:es)?|jump(?:s)?|hop(?:s)?|kick(?:s)?|walk(?:s)?|run(?:s)?|lean(?:s)?"
                r"|bow(?:s)?|make(?:s)?|slow|speed|turn(?:s)?|mirror|swap|pause|freeze|cut|skip")

# "stop waving halfway", "don't wave at the start", "no more walking": with an arm action or a
# named part, take it away; with a walk or run, or alone ("stop at the end"), stop (STOP).
STOP_VERB = r"stop(?:s|ped|ping)?(?: (?:moving|doing))?"
# Chat shorthand, written out before anything else reads the text (pattern, replacement).
SHORTHAND = ((r"\bw/o\b", " without "), (r"\bw/", " with "), (r"&|\+", " and "), (r"\bn\b", "and"),
             (r"\bu\b", "you"), (r"\bur\b", "your"), (r"\bthx\b", "thanks"),
             # a side by its letter before a part ("R hand", "l/r arm"), as rigs name joints
             (r"\br\b(?= ?(?:hand|arm|leg|foot|knee|elbow|wrist|shoulder|hip|ankle|side)s?\b)", "right"),
             (r"\bl\b(?= ?(?:hand|arm|leg|foot|knee|elbow|wrist|shoulder|hip|ankle|side)s?\b)", "left"),
             # chat: "his legs r way too stiff" (a lone R is still a side: "L hand not R")
             (r"\br\b(?= (?:way|too|so|very|kinda|really|all|not|a|the|\w+ing)\b)", "are"),
             (r"\blil\b", "little"),
             # ... and after "not" ending a phrase ("L hand not R")
             (r"(?<=not )(?:the )?r\b(?!\s*\w)", "right"), (r"(?<=not )(?:the )?l\b(?!\s*\w)", "left"),
             # contractions typed without their apostrophe ("hes waving", "its too quick")
             (r"([a-z])\1{2,}", r"\1"),                 # "slooow", "wayyy": the letter once
             (r"\b(he|she|that|what)s\b", r"\1 s"),
             (r"\bits\b(?= (?:too|so|very|way|really|kinda|kind of|a bit|a little|not|just|like"
              r"|\w+ing|\w+in)\b)", "it s"),
             (r"\bfwd\b", "forward"), (r"\bbwd\b|\bbkwd\b", "backward"), (r"\b(?:bc|cuz|coz)\b", "because"),
             # terse notes: "stick em up", "R hand IK'd to the head", "hand -> head", "jump at end"
             (r"\bem\b", "them"), (r"\bik(?: d|ed|ing)?\b", " "), (r"-+>|=>", " to "),
             (r"\b(at|in|near|towards?|by|from) (start|beginning|end|middle)\b", r"\1 the \2"))
# "take the kick out": a verb's particle after its object, put before it ("take out the kick")
PARTICLE_VERB = (r"\b(?P<verb>tak(?:e|es|ing)|cut(?:s|ting)?)(?P<object>(?: (?:the|his|her|that|this|a))?"
                 r" \w+(?: \w+)?) (?P<particle>out|away|off)\b(?=\s*(?:$|[,;.]|and\b|then\b|but\b))")
# the nouns of the actions a removal verb takes ("drop the wave"; "drop the arms" lowers them)
ACTION_NOUNS = r"wav\w*|bow\w*|kick\w*|clap\w*|jump\w*|hop\w*|punch\w*|squat\w*|rais\w*" \
               r"|lift\w*|swing\w*|danc\w*|crouch\w*"
# "a quick hop", "a slow bow": how the action looks, not a speed edit of the window
MANNER = rf"(?:quick|fast|slow|rapid|brief|short|tiny|small|big|sudden)\w*(?= (?:{ACTION_NOUNS})\b)"
REMOVE = (rf"no longer|no (?=\w+ing\b)|no (?=(?:more )?(?:{ACTION_NOUNS})\b)|quit|ceas(?:e|es|ing)|don t|dont"
          r"|do not|does not|doesn t|without|no more|leave out|give up"
          r"|(?:get|gets|got|getting) rid of|tak(?:e|es|ing) (?:out|away|off)|eliminat\w*|omit\w*"
          r"|ditch\w*|scrap\w*|cancel\w*|los(?:e|es|ing)|erase\w*"
          r"|shouldn ?t|should not|must not|mustn ?t|never|won t|will not|wouldn ?t|would not|doesnt"
          r"|(?:any ?more|any longer)$|(?<=\w )(?:still|motionless)$"
          rf"|drop(?:s|ped|ping)?(?= (?:(?:the|his|her|that|all the|any) )?(?:\w+ )?(?:{ACTION_NOUNS})\b)")
# Stopping the whole body: the trajectory stands still and the feet plant (targets.py).
STOP = (r"(?:grind(?:s|ing)? |screech(?:es|ing)? )?(?:to )?(?:a )?halt(?:s|ed|ing)?"
        r"|freez(?:e|es|ing) in place|stay(?:s)? still"
        r"|stop(?:s|ped|ping)? (?:dead|short|in (?:his|her|their|its) tracks)|(?:a )?dead stop"
        r"|come(?:s)? to (?:a )?(?:complete |full |dead |total )?(?:stop|halt|standstill|rest)"
        r"|stand(?:s|ing)? still"
        r"|stop(?:s|ped|ping)? (?:and )?stand(?:s|ing)?(?: still)?|stay(?:s)? (?:in place|put)"
        r"|standstill|stand(?:s|ing)? in place|stop(?:s|ped|ping)? in place"
        # a stop said with its manner: "hard stop", "a full stop", "an abrupt stop"
        r"|(?:an? )?(?:hard|full|complete|total|sudden|abrupt|clean|quick|proper) stop"
        # motion denied: "not move anymore", "without moving", "no moving", "don't budge"
        # (a part named after it moves no more: "don't move the left arm" takes its motion away)
        r"|(?:not|never|don t|dont|do not|does not|doesn t|without|no) "
        r"(?:\w+ )?(?:mov(?:e|es|ing)|budg(?:e|es|ing)|stir(?:s|ring)?)"
        r"|(?:not|never) (?:walk|run|jog|go|step)(?:s|ing)?(?: (?:anywhere|any ?more|any further|on))?"
        r"(?! (?:(?:the|his|her|its|their|both|left|right) )*(?:arms?|hands?|legs?|feet|foot|head|knees?|elbows?"
        r"|torso|wrists?|shoulders?|hips?))"
        r"(?: (?:any ?more|any longer|at all|again|more|after ?wards?|from (?:the|that|this) (?:spot|place)))?"
        r"|stay(?:s|ing)? (?:on|in|at) the (?:same )?(?:place|spot)"
        r"|(?:keep(?:s|ing)?|hold(?:s|ing)?|remain(?:s|ing)?|be|stay(?:s|ing)?) (?:still|motionless|stationary)"
        r"|motionless|stationary|(?:go(?:es)? |stay(?:s)? |be |an? )?idle(?: (?:pose|stance|loop))?"
        r"|plant(?:s|ed|ing)?(?: (?:the |both )?feet)? (?:and )?(?:stay|stays|stand|stands|stop|stops)"
        r"(?: (?:put|there|still))?|(?:the |both )?feet planted|plant(?:s|ed|ing)? (?:the |both )?feet"
        # never under way, planted, feet that stay on the floor
        r"|plant(?:s|ed|ing)? (?:him|her|them|it) (?:on the spot|in place|there|down|to the (?:spot|floor|ground))"
        r"|(?:the |both )?feet (?:don t|do not|never|won t|shouldn t) leave the (?:floor|ground)"
        r"|(?:the |both )?feet (?:locked|glued|nailed|stuck|fixed)(?: (?:to|on) the (?:floor|ground))?"
        r"|lock(?:s|ed|ing)? (?:the |both )?feet"
        r"|blend(?:s|ed|ing)? (?:in)?to (?:an? |the )?(?:idle|stand(?:ing)?|rest)"
        r"|(?:end|finish)(?:es|s)? (?:on|in|with) (?:an? |the )?(?:idle|stand(?:ing)?(?: still)?)"
        r"|stop(?:s|ped|ping)? (?:him|her|them|it) (?:dead|short|in (?:the|his|her|their|its) tracks)"
        r"|in (?:the|his|her|their|its) tracks"
        # game engines: the root's motion zeroed
        r"|(?:zero|kill|lock|freeze|no|stop|remove) (?:the )?root"
        r"(?: (?:motion|velocity|movement|translation|speed))?")

# Words that change what an edit means (issue 10, class 1): each is read, never ignored.
#   instead: the named part takes the action, the part that did it stops;
#   only: the named parts alone change (the plan's parts; the others are held);
#   other/opposite: the side that does not act in the source (read with the body part).
# "just" restricts only before a side ("raise just the right arm"); elsewhere it is filler
# ("he just stands there", "for just a second")
MODIFIERS = {"only": r"only|solely|alone"
                     r"|(?<!instead of )just(?= (?:(?:the|his|her|one|a) )?(?:left|right|one|single)\b)"
                     r"|nothing but|not both|and not the other|exclusively"
                     r"|by (?:itself|themselves|himself|herself)|on (?:its|their|his|her) own"
                     r"|and nothing else|no other"
                     r"|but not (?:the )?(?:left|right|other|opposite)(?: one| side| hand| arm| leg| foot)?",
             # "instead of just the one": the other side too (both named)
             "instead": r"instead(?: of)?|rather than|in place of|(?:would|d) rather|prefer(?:ably)?"
                        r"|make it(?= (?:the )?(?:left|right|other|opposite)\b)"
                        r"|not (?:(?:the|his|her|your|my) )?(?:left|right)(?: one| side| hand| arm| leg| foot)?"
                        r"|not (?:this|that|the same) one"
                        rf"|(?:do )?(?:the )?same(?: thing| motion| move| (?:{ACTION_NOUNS}))?(?: but)?"
                        r"(?= (?:(?:with|using|on) )?(?:(?:the|his|her|your) )?(?:left|right|other|opposite)\b)"
                        # "use the left hand" (no other verb): the named side takes the action over
                        r"|(?:use|using)(?= (?:(?:the|his|her|your) )?(?:left|right) (?:hand|arm|leg|foot|one)s?$)"
                        r"|(?:switch|swap|chang)\w*(?: (?:it|them|that|this))?(?: over)? to"
                        r"(?= (?:the |his |her )?(?:left|right|other|opposite)\b)"
                        # "swap it around, the left hand does it": the next clause says which
                        r"|(?:switch|swap|flip|revers)\w* (?:it|them|that|this)(?: (?:around|round|up|over))?$"}
OTHER_SIDE = r"other|opposite"
# "switch hands", "swap legs": the paired part that does not act takes the action over
SWITCH = r"switch(?:es|ed|ing)?|swap(?:s|ped|ping)?|trad(?:e|es|ing)|exchang(?:e|es|ing)|chang(?:e|es|ing)" \
         r"|flip(?:s|ped|ping)?"
# "replace the wave with a bow", "swap the right arm for the left": what follows is replaced
REPLACE = r"replac(?:e|es|ed|ing)|substitut(?:e|es|ing)|swap(?:s|ped|ping)?|trad(?:e|es|ing)" \
          r"|exchang(?:e|es|ing)"
# nouns of an action: "the raising of the hand" names the hand as the moving part
NOMINAL = r"\w+ing|raise|lift|wave|bend|movement|motion|swing|use"

# Whole-step edits: mirror a window, pause (insert held steps), cut a window out.
MIRROR = (r"mirror(?:s|ed|ing)?(?: it)?(?: (?:to|on|onto) the (?:other|opposite|left|right) side)?"
          r"|swap (?:the )?(?:left and right|sides)|switch (?:the )?sides|flip (?:the )?sides"
          r"|(?:with|on|use|to) the (?:other|opposite) side")
# "mirror the whole clip left to right": the sides a mirror swaps, said after it
MIRROR_SIDES = (r"(?:from )?(?:(?:the )?left to (?:the )?right|(?:the )?right to (?:the )?left)(?: side)?"
                r"|(?:to|on|onto) the (?:other|opposite|left|right) side")
PAUSE = (r"(?:(?:a |an )?(?:short |brief |little |quick |small )?(?:pause|break|breather)"
         r"|(?:a |an )(?:short |brief |little |quick |small )?rest)"
         r"(?= for| of| in| at| after| halfway| midway|$)|paus(?:e|es|ed|ing)|freez(?:e|es|ing)"
         r"|hold still|wait(?:s|ing)?")
PAUSE = PAUSE.replace("freez(?:e|es|ing)", "freez(?:e|es|ing)(?! cold)")    # "freezing cold": a mood
# standing where it is ("he just stands there", "wait there"): a stop when the clause says nothing
# else; beside another edit ("get rid of the wave, he just stands there") how the rest looks
STANDS = (r"(?:just |simply )?(?:stand(?:s|ing)?|stay(?:s|ing)?|wait(?:s|ing)?|remain(?:s|ing)?)"
          r" (?:right )?(?:there|around|idle)"
          r"|chill(?:s|ing|in)?(?: out)?|hang(?:s|ing)? (?:out|around)|lounging|loitering")
# "he never gets going": a stop over the whole clip
NEVER_STARTS = (r"(?:never|doesn t|does not|don t|do not|won t) (?:gets?|get) (?:going|moving|started)"
                r"|never (?:starts|begins|sets off) (?:walking|moving|running|to walk|to move|off)?")
# "insert a 1 s hold mid-take": a hold said as a noun (its duration read before it)
PAUSE += r"|(?:(?<=a )|(?<=an )|(?<= s )|(?<=sec )|(?<=second ))(?:hold|freeze)\b"
# a clause that says the motion goes on as it was ("then resume the walk", "let the last third
# play as it is", "rest at normal speed"): what stays, no edit of its own
CONTINUES = (r"(?:then |and )?(?:resum(?:e|es|ed|ing)|continu(?:e|es|ed|ing)|carr(?:y|ies|ied) on"
             r"|keep(?:s)? (?:on )?going|go(?:es)? on|mov(?:e|es) on|get(?:s)? going again"
             r"|(?:start|starts|begin|begins) (?:moving |walking |running )?again"
             r"|after(?: that)?(?: (?:he|she|they|it))? (?:walk|walks|run|runs|move|moves|goes) (?:again|on)"
             r"|(?:walk|walks|run|runs|move|moves) (?:on|again)"
             r"|(?:let )?(?:it )?play(?:s)? (?:as (?:it )?is|normally|as before|on|out)|as (?:it )?(?:is|was)|as before"
             r"|(?:at )?(?:the )?(?:normal|regular|original|usual|same) (?:speed|pace|tempo|timing)|at 1 ?x"
             r"|unchanged|untouched|as normal)")
# "and holds it for a beat", "hold till end": the stop said before it, held (no edit of its own
# after a stop or a pause); alone ("hold pose at end") a stop
HOLD_IT = (r"hold(?:s|ing)?(?: (?:it|that|this|there|on|(?:the |that |this )?(?:pose|position|posture|stance)))?"
           r"(?: (?:still|steady|there))?(?: like a (?:statue|stone|rock|mannequin|photo))?"
           r"|(?:freeze|stay|stand) like a (?:statue|stone|rock|mannequin)")
PAUSE_SECONDS = 1.0          # a pause with no "for N seconds"
# where it already is: "wait a bit on the spot" (no edit of its own; "stay in place" is a STOP)
IN_PLACE = r"on the spot|in place|where (?:he|she|they|it) (?:is|are|stands?)"
# "keep the rest", "everything else the same": what the plan's parts hold anyway
# ("the others", not "the other": "use the other leg" names a side)
THE_REST = (r"(?:(?:but|and) )?(?:(?:keep|leave) )?(?:the rest|everything else|all else|the others|the remainder)"
            r"(?: of (?:it|the (?:clip|motion|animation)))?"
            r"(?: (?:the same|as (?:it )?is|as it was|unchanged|untouched|alone|as before"
            r"|(?:how|the way|like) it (?:is|was)|like before|as they (?:are|were)|(?:how|the way) they (?:are|were)))?"
            r"|(?:(?:keep|leave) (?:the )?(?:same )?|(?:the )?same )(?:timing|speed|pace|rhythm|tempo)"
            # "leave the left arm alone": a part the plan does not name is held anyway
            r"|(?:keep|leave|let) (?:the |his |her )?(?:(?:left|right|other|both) )?"
            r"(?:one|hands?|arms?|legs?|feet|foot|head)"
            r" (?:alone|as (?:it|they) (?:is|are|was|were)|untouched|unchanged|the same|be)"
            # "nothing else changes", "don't touch anything else": the same, said the other way
            r"|(?:(?:but|and) )?nothing else(?: (?:changes?|moves?|should (?:change|move)))?"
            r"|(?:don t|dont|do not) (?:change|touch|move) anything else"
            r"|(?:(?:but|and) )?(?<!to )(?<!a )(?:the )?rest(?: of (?:the |its )?(?:timing|clip|motion|it))?"
            r"(?= (?:at|in|untouched|unchanged|as|the same|normal)\b)"
            r"|rest(?: of (?:the )?(?:body|clip|motion))? (?:as (?:it )?is|unchanged|untouched|the same|alone)")
# the user's selection named in words ("slower in these frames"): the selection says where
SELECTED = (r"(?:(?:in|for|over|during|across) )?(?:these|those|this|the selected|the marked)"
            r" (?:frames?|steps?|selection|range|part|bit|section)|(?:right )?here"
            r"|(?:(?:in|for|over|during|across) )?(?:the )?(?:frames?|part|bit|section|steps?|range)"
            r" (?:i|you|we) (?:highlighted|selected|marked|picked|chose|painted)"
            r"|(?:(?:in|for|over|during|across) )?the highlighted (?:frames?|part|bit|section|steps?|range)"
            r"|(?:(?:on|in|for|over|from) )?(?:frames?|fr) \d+(?: (?:to|through|thru|until))? \d+")
CUT = r"cut(?: out)?|skip|delete|trim|remove"

# -- what the codes cannot carry ----------------------------------------------------------------

UNSUPPORTED = (
    (r"turn(?:s|ed|ing)?|rotat\w*|spin(?:s|ning)?|twist\w*|circle|zig ?zag",
     "the pose codes say nothing about which way the body faces or travels"),
    (r"fingers?|thumbs?|make a fist|grip\w*|grab\w*|point(?:s|ing)? (?:at|to)",
     "there are no codes for fingers or grip"),
    (r"look(?:s|ed|ing)?|nod\w*|smil\w*|gaze|eyes?|face|tilt\w*",
     "there are no codes for the face, the gaze or the head's turn (the head only goes up or down)"),
    (r"distance|longer strides?|shorter strides?|across the room",
     "travelled distance and stride length are not codes (the decoder infers them)"),
)

# Details of a pose the codes cannot state and that leave the rest of it as said ("arms in a T,
# palms down"): read, noted as not done, the rest of the clause edited (unlike UNSUPPORTED,
# whose words stop the meaning matcher from explaining the clause)
DETAILS = (
    (r"(?:with )?(?:the )?palms? (?:(?:facing|turned|pointing) (?:down|up|forwards?|out|in|each other"
     r"|(?:to )?the (?:floor|ground|front|sky|ceiling))(?:wards?)?|down(?:wards?)?)",
     "the palms' turn (there are no codes for the hand's orientation)"),
)

# A thesaurus for the words the tables read: (pattern, the words it means), applied in order to
# the normalized clause text before it is read (so "let the arms dangle" reads as "hang"). Kept
# to wordings with one meaning here; the meaning matcher covers the rest.
SYNONYMS = (
    (r"your|my|our|his|her|their|ur", "the"),      # one determiner for the tables to read
    (r"u", "you"), (r"w", "with"), (r"n", "and"), (r"abt", "about"),   # chat shorthand
    # a limb curled is bent all the way ("curl the arm"; a curled back leans: EARLY_DIRECTIONS)
    (r"curl(?:s|ed|ing)?(?= (?:the |both )?(?:left |right )?(?:arms?|elbows?|legs?|knees?)\b)", "fully bend"),
    # "only halfway up", "part of the way up": an arm raised to the horizontal (HEIGHT)
    (r"(?:only |just )?(?:half ?way|part ?way|part of the way|half of the way|partially) up", "up to shoulder height"),
    (r"sink(?:s|ing)?(?: down)?(?: (?:into|in|on))?(?= the (?:knees|legs)\b)", "bend"),
    (r"(?:(?<=swap )|(?<=switch )|(?<=flip ))(?:l r|l and r|r l|r and l|left right|right left)", "sides"),
    # one gait in place of another is its pace (a run plays a walk's steps twice as fast; the
    # codebook has no run of its own): "don't walk it, run it", "jog it instead of walking"
    (r"(?:but )?(?:don t|dont|do not|no|not|instead of|rather than|stop) (?:the )?walk(?:ing|s)?(?: it)?,? (?:but )?"
     r"(?:he )?"
     r"(?:must |should |has to |can |could )?(?:to )?(?:just )?(?:run|jog|sprint)(?:s|ning|ging)?(?: it)?(?: instead)?"
     r"|(?:run|jog|sprint)(?:s|ning|ging)?(?: it)? (?:instead of|rather than|not) (?:the )?walk(?:ing|s)?(?: it)?",
     "twice as fast"),
    (r"(?:but )?(?:don t|dont|do not|no|not|instead of|rather than|stop) (?:the )?(?:run|jog|sprint)(?:s|ning|ging)?"
     r"(?: it)?,? "
     r"(?:but )?(?:he )?(?:must |should |has to |can |could )?(?:to )?(?:just )?walk(?:s|ing)?(?: it)?(?: instead)?"
     r"|walk(?:s|ing)?(?: it)? (?:instead of|rather than|not) (?:the )?(?:run|jog|sprint)(?:s|ning|ging)?(?: it)?",
     "at half speed"),
    (r"light on (?:the |his |her )?(?:toes|feet)", ""),       # how a run looks, not a hand on the toes
    (r"in stead", "instead"), (r"(?<=then )back(?= (?:down|up)\b)", ""), (r"but (?=instead|rather than)", ""),
    # "flip it to the other one": the other side does it
    (r"(?:switch|flip|move|swap|put|give)(?:s|es|ed|ing|ped)? (?:it|them|that|this) (?:over )?(?:to|onto) the "
     r"(other|opposite)(?: one| side)?", r"do it with the \1 one"),
    # "increase the bow depth", "more amplitude on the raise": more of it
    (r"(?:increase|deepen|boost|amp up|enlarge)(?:s|d)?(?: the)? (bow|wave|raise|lean|swing|kick|squat|crouch|bend)"
     r"(?:ing)?(?: (?:depth|amplitude|size|range|extent|height))?", r"\1 more"),
    (r"(?:more|bigger|larger|greater) (?:amplitude|range|extent|size)(?: (?:on|of|in|for))?", "more"),
    (r"at (?:the|its) (?:peak|top|apex|highest point)", ""),
    # how the rest stays while it moves: "with a flat back", "no flex past 20 degrees"
    (r"with (?:a )?(?:flat|straight|neutral|long) (?:back|spine)", ""),
    (r"(?:no|without|never) (?:flex|bend)(?:ing)? (?:past|beyond|more than|over) \d+ ?(?:degrees?|deg)", ""),
    # "first 2 sec": the first seconds
    (r"(?<!the )(first|last)(?= \d+ ?(?:s|sec|secs|seconds?)\b)", r"the \1"), (r"secs?", "seconds"),
    # contractions typed without the apostrophe: "hes", "theyre" (a subject and its verb)
    (r"theyre", "they re"), (r"im", "i m"),
    (r"rn|right now", ""),
    # a learner's comparative: "more high", "more big" (the comparative itself)
    (r"more high", "higher"), (r"more low", "lower"), (r"more (?:wide|open)", "wider"), (r"more big", "bigger"),
    (r"more deep", "deeper"), (r"more (?:far|further)", "further"), (r"more close", "closer"),
    (r"more straight", "straighter"), (r"more large", "larger"), (r"more small", "smaller"),
    (r"another(?= \d)", "more"),
    # angles in words ("bent at ninety")
    (r"forty ?five", "45"), (r"twenty", "20"), (r"thirty", "30"), (r"forty", "40"), (r"fifty", "50"),
    (r"sixty", "60"), (r"seventy", "70"), (r"eighty", "80"), (r"ninety", "90"),
    (r"full(?:y)? extension|fully extended|full stretch", "fully straight"),
    (r"(?:shoot|shot|fly|flies|flew|snap|pop|spring|shooting|flying|popping)(?:s|ing)? up", "goes up"),
    (r"(?:glued|stuck|pinned|clamped) to", "at"),
    # "the right one stays at his side": it stays down (a limb at rest hangs at the side)
    (r"(?:(?<=stays )|(?<=stay )|(?<=remains )|(?<=remain )|(?<=rests )|(?<=rest ))(?:at|by) (?:the )?side",
     "down by the side"),
    # "the legs don't change", "the left arm shouldn't move": that part stays as it is (THE_REST)
    (r"(the (?:left |right )?(?:legs?|arms?|hands?|feet|foot|head)) (?:don t|dont|do not|doesn t|does not|should not"
     r"|shouldn t|must not|won t) (?:change|move)(?: (?:nothing|anything|at all))?", r"leave \1 alone"),
    (r"sit(?:s|ting)? (?:down )?(?:in|into) (?:it|them|the knees|the legs)", "bend the knees"),
    (r"flip(?:s|ped|ping)?(?= (?:the |which )?(?:hand|arm|leg|foot|side)s?\b)"
     r"|(?:flip|mov)(?:s|e|ed|ing|ped|ping)?(?= (?:it|them) to)", "switch"),   # "flip which hand waves"
    # "give the wave to the left hand": that side takes it over
    (r"(?:giv|hand|pass|mov|shift|transfer)(?:e|es|ed|ing|s)? (?:the |that |this )?(?:\w+ )?(?:wave|waving|raise"
     r"|raising|kick|kicking|punch|punching|lift|lifting|motion|move|movement|action) (?:over )?to"
     r"(?= (?:the |his |her )?(?:left|right|other|opposite)\b)", "switch to"),
    # "the wrong hand": the other one; "..., should be the right": that side, instead
    (r"wrong(?= (?:hand|arm|leg|foot|side|one)s?\b)", "other"),
    (r"(?:it )?(?:should|must|has to|ought to) (?:be|have been|use) (?=the (?:left|right)\b)", "instead "),
    # "don't touch the left arm": it stays as it is (THE_REST)
    (r"(?:don t|dont|do not|never) (?:touch|change|mess with|alter) (the |his |her )?"
     r"((?:left|right) (?:hand|arm|leg|foot)s?)", r"leave the \2 alone"),
    # "deeper on the bow": the bow is what goes deeper
    (r"(deeper|lower|further|farther) (?:on|in|with|for|during|of) the bow(?:ing)?", r"bow \1"),
    (r"gimme", "give me"), (r"lemme", "let me"), (r"gonna", "going to"), (r"fwds?", "forward"),
    (r"bwds?|bkwds?", "backward"), (r"lil", "little"),
    # "bend the knee more, both of them": the part, both sides
    (r"the (hand|arm|leg|foot|knee|elbow|shoulder)s? (.*?) ?(?:both|each) of them", r"both \1s \2"),
    (r"you know|ya know|y know|i mean", ""),                       # chat filler
    (r"noggin|skull|noodle|bonce|nut(?= with)", "head"),
    (r"knock ?kneed", "knees together"),
    (r"sweeping", "swinging"), (r"sweeps?", "swing"),   # "a big sweeping arm": its swing
    (r"i (?:want|need|d like|would like)|i d love|i would love", "please"),
    (r"(?:walk|march|strut|stroll)(?:s|es|ing)? (?=with (?:the|both|a|an) )", ""),   # "walk with the arms folded"
    (r"stand(?:s|ing)? on (?=(?:the |one )?(?:left |right )?(?:leg|foot)\b)", "balance on "),
    (r"(?<=hands )(?:folded|clasped)|(?<=palms )(?:folded|clasped)", "together"),
    (r"fold(?:s|ed|ing)?(?= (?:the |both )?hands)", "join"),
    (r"(?:to|towards|at) the (?:ceiling|sky|heavens)", "up"),
    (r"(?:the )?(?:lower back|small of the back)", "the back"),
    (r"clasp(?:s|ed|ing)?(?= (?:the |both )?hands (?:together |in front))", "join"),
    (r"dangl(?:e|es|ed|ing)", "hang"),
    # "rest of the body as is", "rest as is": the rest stays (before "as is" reads as going on)
    (r"(?:the )?rest(?: of (?:the |his |her )?(?:body|clip|motion|it))? (?:as (?:it )?is|unchanged|untouched"
     r"|the same|alone)", "keep the rest"),
    # "heels together, feet glued": the feet side by side, not a stop (feet glued to the floor)
    (r"(?:heels|ankles) together", "feet together"),
    (r"feet glued together", "feet together"),
    (r"(together),? (?:the |both )?feet glued(?! (?:to|on)\b)", r"\1"),
    (r"(?<=hand )flat(?= (?:on|against|over)\b)|(?<=hands )flat(?= (?:on|against|over)\b)", ""),   # a hand flat on ...
    (r"held", "hold"),
    (r"(?:stick|shove|stuff|jam)(?:s|ed|ing)?(?= (?:the|both|left|right|one|an?) (?:\w+ )?(?:arms?|hands?))",
     "put"),
    (r"squeez(?:e|es|ed|ing)|pinch(?:es|ed|ing)?|squish(?:es|ed|ing)?", "bring"),
    (r"(?:past|beyond|wider than|more than|over|outside) (?:the )?(?:shoulder|hip)s? (?:width|wide)(?: apart)?",
     "wide apart"),
    (r"(?:shoulder|hip)s? (?:width|wide)(?: apart)?", "apart"),
    (r"two (?=(?:hands|feet|arms|legs|knees|elbows|fists|palms)\b)", "both "),   # "with two feet"
    (r"stances?", "feet"),
    (r"shoulder high", "to shoulder height"),      # a height: HEIGHT reads it (targets.HEIGHTS)
    (r"(?:space|room|distance|spacing) (?=between)", "gap "),
    (r"(?:bigger|larger|greater|more|some|a) (?=gap)", "wider "),
    (r"(?<=gap )(between (?:the |his |her |their )?\w+) (?:bigger|larger|greater|wider)", r"\1 wider"),
    (r"(?:reduc(?:e|es|ed|ing)|shrink(?:s|ing)?|decreas(?:e|es|ed|ing)|narrow(?:s|ed|ing)?"
     r"|clos(?:e|es|ed|ing)|tighten(?:s|ed|ing)?(?: up)?) the gap", "closer"),
    (r"(?:increas(?:e|es|ed|ing)|enlarg(?:e|es|ed|ing)|widen(?:s|ed|ing)?) the gap", "wider"),
    (r"(?:smaller|less|tighter|narrower) (?=gap)", "closer "),
    # the gaze down or up is the head's (the codes have no eyes): "look down at his feet"
    (r"look(?:s|ed|ing)? down(?: at (?:the )?(?:feet|floor|ground|toes|shoes))?", "head down"),
    (r"look(?:s|ed|ing)? up(?: at (?:the )?(?:sky|ceiling|stars))?", "head up"),
    # "like half speed" restates the speed: no comparison
    (r"like (?=(?:half|double|twice|quarter|\d+(?:\.\d+)? ?x)\b)", ""),
    # "the last second or two": the longer span
    (r"(?:a |one )?(second|sec) or two", "2 seconds"), (r"(\d+) or (\d+) (seconds?|secs?|s|frames?)", r"\2 \3"),
    # a comparative said with "more" ("swing the arms more big"): the "more" alone says it
    (r"more (?:big|large|huge)|(?<=swing )(?:bigger|larger)|(?<=swings )(?:bigger|larger)", "more"),
)

# Words that only carry the conversation (politeness, hesitation, chat): the meaning matcher
# reads a clause without them (they dilute its likeness to the exemplars)
DISCOURSE = frozenset("""
please pls plz kindly thanks thank thx ok okay okey alright hey hi um umm uh uhh uhm erm er hmm hm
yeah yep yo ya mate actually basically kinda sorta maybe perhaps possibly lol lmao haha hehe tbh
imo imho btw fyi idk omg oops rn bro dude guys buddy pal gonna gotta lemme legit lowkey super
""".split())

# The frame a request comes in ("could you make him ...", "he should ...", "i d like him to ...",
# read as "please him to"): the meaning matcher reads the edit without it, as the exemplars say it
REQUEST = (r"^(?:(?:(?:can|could|would|will) you|please|so|just|now) )*"
           r"(?:(?:make|have|let|get) (?:him|her|them|the (?:person|character|figure|guy|man|woman))"
           r"(?: to)? |(?:him|her|them) to |(?:he|she|they) (?:should|must|needs? to|has to|can|could|would) )?")

# Words that carry no edit of their own.
STOPWORDS = frozenset("""
pls plz kindly ok okay hey um uh hmm actually basically kinda sorta maybe overall everything whole thing things
re ll ve m d posture manner style mood attitude demeanor demeanour vibe gait u ur n i im id ive
hes shes theyre youre into around about or toward towards
a an the his her their its my your this that these those it he she they them person man woman
character figure guy please should would could can will now just also and or then so while as
is are be being do does make makes made let have has at on in of to with by for up hers own
one some bit more less little move moves moving put puts bring brings get gets try motion
movement clip animation pose position way him person s there here all time little
body side sides lot something up from take takes taking give gives go goes going
use uses using add adds adding throw throws play plays playing let lets get gets please through
you your yourself like bit part stand stands standing with gap between across same along
swap switch reach reaches reaching almost nearly loose loosely naturally freely normally point
points pointing place places placing set sets
insert inserts inserting include includes including perform performs performing too
over around me himself herself themselves tight tightly um umm uh uhh uhm erm er hmm hm ok okay okey
basically actually kinda sorta maybe perhaps possibly pls plz thanks thank thx hey hi mate yeah yep kindly
ur u ya yo need needs needed thru whole entire every each comes come here into alright
i we us want wants wanted wanna d ll m ve re used doing which did done
must gotta shall ought lol lmao haha hehe heh nah meh dude bro yea yeah onto than
omg idk btw tbh imo fyi xd pleeease pleease sth smth might may yay woohoo wow model rig avatar vtuber
afterwards afterward thereafter
""".split()) | DISCOURSE
