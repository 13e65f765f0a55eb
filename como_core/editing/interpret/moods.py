"""Style and mood words → what they do to a motion, as a table (one row per mood).

A mood is read from the whole clause ("walk like a tired old man", "sneakily", "more energetic")
and acts over the clause's window. What each does was chosen by what one sees (and what a
check on the joints finds) in such a motion, not by the codes alone:

- the **pace** (``stretch``): the source's own frames played slower or faster (retime.py), so
  the feet step where they stepped and every pose is a real one. It is what makes a motion look
  tired, calm, energetic or angry most of all: a tired or elderly gait is about a third slower.
- **joint-space margins** (``past``): a measure pushed past the source's own by a margin, on
  every frame (a MeasureGoal): the trunk's stoop (tired: the neck ahead of the pelvis), its
  uprightness (proud), the knees of a crouched, sneaking walk. A code shift would say the same
  in 10° bins and 3-level offsets, and a one-level "neck in front of the pelvis" leaned a tired
  walk by 20-38°.
- **swings** (``scale``): the arms' angle and distance codes spread about their median (an
  energetic or angry walk swings its arms wider).

Effects, by their first word:
  ("scale", parts, types, factor): swing the parts' codes more (> 1) or less about their median
  ("shift", parts, types, word, levels): move the parts towards a code word (sign: its type)
  ("stretch", factor): play the window slower (> 1) or faster
  ("past", categories, word, margin): past the source's measure towards the word, by a margin
  in the measure's units (degrees, meters)
  ("hold", joint, target, offset, within): a joint held near another (a JointGoal: the codes
  have no head, so a raised chin is the head straight over the neck)
The legs' stride is the pace's business: swinging them less over the same path would make the
feet slide.

Each mood also carries ``descriptions``: short phrasings of what it looks like, which the
meaning matcher embeds (exemplars.py) so that a word no pattern holds ("like a robot",
"staggering home from the pub") lands on the mood whose descriptions it is closest to.
"""

from __future__ import annotations

from dataclasses import dataclass

from .poses import POSES

ARMS, LEGS, KNEES, HANDS, TORSO = ("arm",), ("leg",), ("knee",), ("hand",), ("torso",)  # PARTS
TRUNK = (("orientation", "pelvis vs neck"),)        # the trunk's tilt from the vertical
STOOP = (("relpos_z", "neck vs pelvis"),)           # the neck ahead of the pelvis
BOTH_KNEES = (("angle", "L-knee"), ("angle", "R-knee"))
BENT = "bent to almost 10 degrees"                   # the knee angle's most bent word
# arms swinging half as wide again, at a brisker pace (an energetic and an angry walk alike)
BRISK = (("scale", ARMS, ("angle", "distance"), 1.5), ("stretch", 0.8))


def _pose_holds(name: str) -> tuple[tuple, ...]:
    """A pose of the pose table as "hold" effects on both sides (its aims are the right side's:
    x mirrors for the left)."""
    pose = next(p for p in POSES if p.name == name)
    return tuple(("hold", a.joint.format(s=side), a.target.format(s=side),
                  (a.offset[0] * sign + 0.0, a.offset[1], a.offset[2]), a.within)
                 for side, sign in (("L", -1.0), ("R", 1.0)) for a in pose.aims)


# a mood said not to be wanted ("not so sad", "less gloomy"): before its words
NEGATED = r"(?:not (?:so|as|too)|less|no longer|no more|stop being|not) (?:\w+ )?"
# how a mood is said to look ("make him look happy", "it should read as exhausted"): no gaze
APPEARS = r"look(?:s|ed|ing)?(?: like)?|seem(?:s|ed)?|appear(?:s|ed)?|feel(?:s|ing)?|read(?:s)? as|come(?:s)? across as"


@dataclass(frozen=True)
class Mood:
    name: str
    pattern: str
    effects: tuple[tuple, ...]
    descriptions: str = ""      # "; "-separated phrasings for the meaning matcher

    @property
    def exemplars(self) -> tuple[str, ...]:
        return tuple(d.strip() for d in self.descriptions.split(";") if d.strip())


# upright and the head held up (proud's trunk and head), for the moods that carry themselves so
HEAD_UP = ("hold", "head", "neck", (0.0, 0.065, 0.0), 0.01)   # the head straight over the neck
UPRIGHT = (("past", TRUNK, "vertical", 8.0), HEAD_UP)
# a slight stoop: the neck 6 cm further ahead of the pelvis (half the tired mood's)
SLIGHT_STOOP = (("past", STOOP, "in front of", 0.06),)


MOODS: tuple[Mood, ...] = (
    Mood("energetic", r"energetic(?:ally)?|vigorous(?:ly)?|lively|excited(?:ly)?"
         r"|enthusiastic(?:ally)?|dynamic(?:ally)?|bouncy|powerful(?:ly)?|happ(?:y|ily)"
         r"|cheerful(?:ly)?|joyful(?:ly)?|peppy|perky|spirited|full of (?:energy|beans|life)"
         r"|with (?:more |lots of |a lot of )?(?:energy|pep|vigou?r|gusto|zest)"
         r"|bounc(?:e|es|ing)|spring(?:y|iness)|fired up|pumped(?: up)?|hyped|amped|giddy|playful(?:ly)?"
         r"|like a (?:little )?kid|childlike|childish|(?:more )?energy"
         r"|light(?: ?footed| on (?:the|his|her) feet)?(?!ly)", (*BRISK, *UPRIGHT),
         "energetic; with more energy; lively; excited; happy and bouncy; vigorous; enthusiastic;"
         " cheerful and upbeat; full of life; thrilled; overjoyed"),
    # a stoop: the neck 12 cm further in front of the pelvis than the source's (about 12° of
    # trunk), along the body's forward axis (a tilt from the vertical in any direction let the
    # trunk wander sideways, busier, not wearier); a pace a third and more slower (tired and
    # elderly gaits are 30-40 % slower), and the head hanging forward 45° over the neck
    Mood("tired", r"tired(?:ly)?|exhausted|weary|wearily|sluggish(?:ly)?|lazy|lazily|sleepy"
         r"|sad(?:ly)?|depressed|lethargic(?:ally)?|fatigued|old|elderly|aged|grand(?:pa|ma|dad|mother|father)|granny|geezer|pensioner|slump(?:s|ed|ing)?"
         r"|hunch(?:ed|ing)?|droop(?:s|ed|ing|y)?|dejected(?:ly)?|gloomy|miserable|bored"
         r"|worn out|drained|heavy|heavily|listless(?:ly)?|glum(?:ly)?|unhappy|down ?cast|upset"
         r"|drag(?:s|ging)? (?:(?:your|his|her|their|the) )?(?:feet|self|yourself|himself|herself)"
         r"(?: along)?|stoop(?:s|ed|ing)?|(?:with )?a bad back|bent over with age|hunchback(?:ed)?"
         r"|out of (?:steam|breath|energy|gas)|running on empty|wiped out|knackered", (
             ("past", STOOP, "in front of", 0.12),
             ("hold", "head", "neck", (0.0, 0.045, 0.045), 0.015),
             ("stretch", 1.6)),
         "tired; exhausted; sad; sluggish; weary; drained of energy; sleepy; old and frail;"
         " an elderly person; heartbroken; gloomy and slumped"),
    # upright, not leaning back: the trunk's tilt from the vertical, less than the source's, and
    # the head straight over the neck (chin up: the tilt alone, turned at the lumbar bone, left
    # the head where it was; standing taller by the legs made the feet slide)
    Mood("proud", r"proud(?:ly)?|pride|confiden(?:t|tly|ce)|self confiden(?:t|ce)|chest out|upright|tall"
         r"|dignified|bold(?:ly)?|swagger(?:ing)?|cocky"
         r"|regal(?:ly)?|majestic(?:ally)?|haughty|haughtily|self assured|straight backed"
         r"|with a straight back|head (?:held )?high|shoulders back|chin up|chest up|puffed up", (
        ("past", TRUNK, "vertical", 8.0),
        ("hold", "head", "neck", (0.0, 0.065, 0.0), 0.01)),
         "proud; confident; chest out and chin up; self assured; stand tall; dignified;"
         " like a king; full of confidence"),
    # the arms' swing left as the source's: narrowing its codes made the refined arms busier
    Mood("calm", r"calm(?:ly)?|relaxed(?:ly)?|gentle|gently|smooth(?:ly)?|peaceful(?:ly)?"
         r"|casual(?:ly)?|serene(?:ly)?|tranquil(?:ly)?|easy going|laid back|mellow|chill(?:ed)?", (
             ("stretch", 1.3),),
         "calm; relaxed; gentle; smooth; peaceful; graceful; soft; at ease; unbothered"),
    Mood("angry", r"angr(?:y|ily|ier)|aggressive(?:ly)?|furious(?:ly)?|forceful(?:ly)?|mad"
         r"|enraged|fierce(?:ly)?|irritated|annoyed|grump(?:y|ily)|stomp(?:s|ing)?|livid"
         r"|frustrated|in a rage|rage|pissed(?: off)?|hostile", BRISK,
         "angry; aggressive; furious; forceful; mad; rage; stomping in a temper; fuming"),
    # a crouched walk: the knees 24° past the source's bend on every frame (the pelvis drops
    # 5-7 cm; 18° dropped it 3.7-4.6 cm on the dev splits' walks), slower
    Mood("cautious", r"sneak(?:y|ily|ing|s)?(?: (?:around|about|along|up))?|stealth(?:y|ily)"
         r"|cautious(?:ly)?|careful(?:ly)?"
         r"|tipto(?:e|es|eing|ing)|on tiptoes?|creep(?:s|ing|y)?|quiet(?:ly)?|nervous(?:ly)?"
         r"|timid(?:ly)?|wary|warily|furtive(?:ly)?|on guard|prowl(?:s|ing)?"
         r"|anxious(?:ly)?|scared|afraid|frightened|fearful(?:ly)?|jittery|jumpy|shy(?:ly)?"
         r"|hesitant(?:ly)?|uneasy|tense(?:ly)?"
         r"|like a (?:thief|spy|burglar|ninja)", (
        ("past", BOTH_KNEES, BENT, 24.0),
        ("past", STOOP, "in front of", 0.08),         # a sneak leans into it
        ("stretch", 1.4)),
         "cautious; sneaky; careful; stealthy; tiptoe; creep; nervous; scared; anxious;"
         " trying not to be heard; like a thief in the night"),
    # a zombie's (a sleepwalker's) walk: the arms held out in front, slower
    Mood("zombie", r"zombies?|sleep ?walk(?:er|ing|s)?|undead|like a mummy", (
        *_pose_holds("arms out in front"),
        ("stretch", 1.4)),
         "a zombie; a sleepwalker; the walking dead; arms held out like a mummy"),
    # stiff and mechanical: upright, a little slower (its arms' codes left as the source's:
    # narrowing them made the refined arms busier, as for calm)
    Mood("stiff", r"robot(?:s|ic|ically)?|mechanical(?:ly)?|wooden"
         r"|(?:stiff|rigid)(?:ly)?(?! (?:the )?(?:arms?|legs?|knees?|elbows?))"
         r"|android|cyborg|automaton|machine like|like a machine|puppet|marionette", (
             ("past", TRUNK, "vertical", 4.0),
             ("stretch", 1.25)),
         "robotic; like a robot; mechanical; stiff and rigid; wooden; like a machine"),
    # unsteady: a slight stoop and a slower, heavier pace
    Mood("drunk", r"drunk(?:en(?:ly)?)?|tipsy|wasted|intoxicated|hammered|plastered|sloshed"
         r"|stagger(?:s|ing)?|stumbl(?:e|es|ing)|wobbl(?:e|es|y|ing)|dizz(?:y|ily)|groggy|unsteady", (
             *SLIGHT_STOOP,
             ("stretch", 1.4)),
         "drunk; tipsy; staggering; stumbling; wobbly; dizzy; unsteady on the feet; after too many drinks"),
    # hurt: slower still, a slight stoop (a limp's one-sided step is more than the codes can say)
    Mood("injured", r"injur(?:ed|y)|hurt(?:ing)?|wounded|limp(?:s|ing|ed)?|hobbl(?:e|es|ing)"
         r"|in pain|sore|bad (?:leg|knee|ankle|foot)|twisted (?:ankle|knee)|sprained \w+|crippled", (
             *SLIGHT_STOOP,
             ("stretch", 1.5)),
         "injured; limping; hurt; wounded; hobbling; in pain; with a bad leg; a sprained ankle"),
    # a march: upright, arms swinging wide, a brisk pace
    Mood("marching", r"soldiers?|military|marching|army|troops?|drill sergeant|cadet"
         r"|at attention|on parade|guardsman|like a guard", (
             ("past", TRUNK, "vertical", 15.0), HEAD_UP,   # upright however the source stooped
             ("scale", ARMS, ("angle", "distance"), 1.5),
             ("stretch", 0.85)),
         "like a soldier; marching; military; on parade; at attention; a drill march"),
    # a model's walk: upright, head high, unhurried
    Mood("catwalk", r"like an? (?:fashion |runway |super ?)?model|(?:fashion|runway|super) ?models?"
         r"|cat ?walk|runway|fashion show|strut(?:s|ting)?"
         r"|sassy|diva|glamorous(?:ly)?|elegant(?:ly)?|classy|stylish(?:ly)?|sexy|seductive(?:ly)?", (
             ("past", TRUNK, "vertical", 15.0), HEAD_UP,
             ("stretch", 1.1)),
         "like a model on a catwalk; strutting down the runway; elegant; glamorous; sassy; a fashion show walk"),
    # cold: arms hugging the body, hunched a little, a little slower
    Mood("cold", r"cold|chilly|shiver(?:s|ing|y)?|frozen|frost(?:y|bitten)|teeth chattering"
         r"|hug(?:s|ging)? (?:him|her|your|them)sel(?:f|ves)|in the (?:snow|cold)|winter", (
             *_pose_holds("arms crossed"),
             *SLIGHT_STOOP,
             ("stretch", 1.2)),
         "cold; shivering; freezing cold; chilly; hugging himself to keep warm; teeth chattering"),
)
