"""The intent table: what an instruction can ask for, each intent with exemplar phrases.

The word tables (vocabulary.py, timing.py, targets.py) read a clause's anchors — body parts,
sides, directions, actions, time words. When they explain every word of it, they decide the edit.
When they do not (a word they lack, no verb they know, no body part), the clause is embedded with
the MiniLM sentence encoder and matched against these exemplars (semantic.py); the best intent
then says what to do and fills in what the anchors left open (its direction, action, target,
default body parts). So "halt", "come to a stop" and "bring the walk to an end" land on ``stop``
without each being a word in a list.

Each row: ``kind`` names the builder (the interpreter's BUILDERS table), ``args`` what the
intent brings (vocabulary rows by name: a Direction, an Action, a moods.Mood, a contact target of
targets.py; default parts as vocabulary.PARTS names, both sides). Exemplars are our own
phrasings of the edit, short, without time words or sides (those stay anchors).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .moods import MOODS
from .poses import POSES


@dataclass(frozen=True)
class Intent:
    name: str
    kind: str                              # the builder: direction, action, stop, remove, ...
    exemplars: tuple[str, ...]
    args: dict = field(default_factory=dict)


def _i(name, kind, exemplars, **args) -> Intent:
    return Intent(name, kind, tuple(e.strip() for e in exemplars.split(";")), args)


INTENTS: tuple[Intent, ...] = (
    # -- body-part directions
    _i("raise the hands", "direction", "raise the hands; lift the arms overhead; put the hands up;"
       " reach up high; hands above the head; arms up; hold the arm up in the air;"
       " reach for the sky; lift overhead; stretch the arms upward; hands up high",
       direction="raise", parts=("hand",)),
    _i("lower the hands", "direction", "lower the arms; put the hands down; drop the arms;"
       " let the arms hang down; arms down by the sides; rest the arms at the sides",
       direction="lower", parts=("hand",)),
    _i("arms out", "direction", "arms out; spread the arms; stretch the arms out to the sides;"
       " open the arms wide; extend the arms sideways; arms wide open like a T",
       direction="spread", parts=("arm",)),
    _i("legs apart", "direction", "spread the legs; feet apart; widen the stance;"
       " stand with the legs wide; step the feet apart", direction="spread", parts=("foot",)),
    _i("hands together", "direction", "bring the hands together; hands together; join the hands;"
       " press the palms together", direction="bring together", parts=("hand",)),
    _i("feet together", "direction", "feet together; put the feet together; close the legs;"
       " bring the feet side by side; stand with the feet together; heels together, first position;"
       " feet glued together",
       direction="bring together", parts=("foot",)),
    _i("bend the knees", "direction", "bend the knees; flex the knees; knees bent;"
       " soften the knees; bend the legs", direction="bend", parts=("knee",)),
    _i("bend the elbows", "direction", "bend the elbows; flex the arms; elbows bent",
       direction="bend", parts=("elbow",)),
    _i("straighten the legs", "direction", "straighten the legs; lock the knees;"
       " keep the legs straight; stiff legs", direction="straighten", parts=("knee",)),
    _i("straighten the arms", "direction", "straighten the arms; extend the arms straight;"
       " straight arms; stiff arms", direction="straighten", parts=("elbow",)),
    _i("lean forward", "direction", "bow; lean forward; bend over; bow deeply;"
       " incline the upper body forward; tip forward; hunch over; bend at the waist;"
       " tilt the torso forward", direction="lean forward", parts=("torso",)),
    _i("lean back", "direction", "lean back; arch backward; recline the torso;"
       " tilt the upper body back", direction="lean back", parts=("torso",)),
    _i("move forward", "direction", "reach forward; push the hands forward;"
       " hands in front of the body", direction="move forward", parts=("hand",)),
    # -- actions with a pose of their own
    _i("squat", "action", "crouch; squat; crouch down low; get down low; duck down; sit down;"
       " drop into a squat; lower the body by bending the knees", action="squat"),
    _i("jump", "action", "jump; hop; leap into the air; spring up; jump up and down",
       action="jump"),
    _i("kick", "action", "kick; kick the leg forward; kick out with the foot; a kick",
       action="kick"),
    _i("wave", "action", "wave; wave the hand; wave hello; greet with the hand; wave goodbye;"
       " say hi with a wave", action="wave"),
    _i("clap", "action", "clap; clap the hands; applaud; give a round of applause",
       action="clap"),
    # -- contacts the codebook cannot state (targets.py)
    _i("hands on the hips", "contact", "hands on the hips; put the hands on the hips;"
       " rest the hands on the waist; hands at the waist; stand akimbo; hands on the hip bones",
       target="hip"),
    _i("hand on the head", "contact", "hand on the head; put a hand on top of the head;"
       " touch the head; pat the head; scratch the head",
       target="head"),
    _i("touch the knee", "contact", "touch the knee; hand on the knee; reach down to the knee;"
       " put the hands on the knees; tap the knee", target="knee"),
    _i("hand on the shoulder", "contact", "hand on the shoulder; touch the shoulder;"
       " put a hand on the other shoulder", target="shoulder"),
    _i("hand on the chest", "contact", "hand on the chest; hand on the heart;"
       " put a hand over the heart; touch the chest", target="chest"),
    _i("touch the toes", "contact", "touch the toes; reach down to the feet; touch the feet",
       target="toes"),
    _i("touch the floor", "contact", "touch the floor; touch the ground; reach down to the ground;"
       " put a hand on the floor", target="floor"),
    # -- the whole body and the trajectory
    _i("stop", "stop", "stop; halt; come to a stop; stand still; stop walking; stop moving;"
       " stay in place; remain standing; stop and stand; bring the walk to an end;"
       " cease moving; stand without moving; stop running; do not move from the spot;"
       " come to rest; end the walk standing", ),
    _i("remove an action", "remove", "stop waving; no longer wave; do not wave; quit clapping;"
       " without kicking; leave out the wave; stop doing that"),
    _i("slower", "speed", "slower; slow down; more slowly; take it slower; in slow motion;"
       " decelerate; at a slower pace; reduce the speed; take your time; ease off; go easy;"
       " drag it out; lower the tempo; at a crawl; stretch it out in time", factor=1.75),
    _i("faster", "speed", "faster; speed up; more quickly; hurry; accelerate; rush;"
       " at a quicker pace; increase the speed; pick up the pace; step on it; get a move on;"
       " up the tempo; briskly; in a hurry; double time; zip through it", factor=1 / 1.75),
    # -- moods: their own descriptions (moods.py)
    *(Intent(m.name, "mood", m.exemplars, {"mood": m.name}) for m in MOODS if m.exemplars),
    _i("mirror", "mirror", "mirror the motion; swap left and right; flip the sides;"
       " do it with the opposite side"),
    _i("pause", "pause", "pause; wait a moment; hold still for a moment; freeze for a second;"
       " take a break"),
    _i("cut", "cut", "cut; skip; delete that part; remove the ending; trim the clip"),
    # -- poses described freely: their own descriptions (poses.py)
    *(Intent(p.name, "pose", p.descriptions, {"pose": p.name}) for p in POSES),
)

INTENT_KINDS = ("direction", "action", "contact", "stop", "remove", "speed", "mood", "mirror",
                "pause", "cut", "pose")

# What lies outside the motion: objects, animals, other people, places, weather, sound, the camera,
# the face and fingers (no pose code moves them). A word the tables
# lack that is closer to one of these than to the matched intent names something the edit
# cannot give ("kick the ball", "sit on a chair", "carry a bag"), so it is not explained away.
OUTSIDE: tuple[str, ...] = tuple(e.strip() for e in (
    "a ball; a cup; a hat; a chair; a bag; a box; a door; a car; a sword; an umbrella; a phone;"
    " a table; a bottle; a book; a stick; a weapon; a tool; a toy; a flag; a guitar; clothes;"
    " stairs; a house; a room; the kitchen; a river; the moon; a wall; a street;"
    " a dog; a cat; a horse; an animal; a friend; another person; a partner; the audience;"
    " a crowd; a child; music; rain; fire; the weather; a colour; a sound; a noise; a voice;"
    " the camera; the lighting; the background; a loud shout; singing a song; talking out loud;"
    " a smile on the face; a frown; winking an eye; wiggling the fingers; blinking the eyes"
    ).split(";"))


# Words that say nothing about the edit: politeness, hedges, discourse fillers, intensifiers the
# degree words do not read. A word the tables leave that is clearly closer to these than to
# anything of MEANINGFUL or OUTSIDE is set aside ("honestly raise the left arm"), not refused.
HARMLESS: tuple[str, ...] = tuple(e.strip() for e in (
    "please; thanks; basically; really; just; maybe; kind of; sort of; actually; definitely;"
    " very; quite; okay; yeah; hmm; i guess; anyway; simply; perhaps; of course; frankly;"
    " seriously; surely; right now").split(";"))

# ... and what a leftover word may name instead, which the edit cannot do or does differently: a
# manner, a path, a repetition, a degree turned down ("barely"), a shift in time. They only keep
# a word from reading as harmless: whether it refuses is the meaning matcher's to say.
MEANINGFUL: tuple[str, ...] = tuple(e.strip() for e in (
    "sideways; backwards; in a circle; clockwise; twisting; spinning; zigzag; gracefully;"
    " diagonally; upside down; wobbly; smoothly; jerky; again; twice; several times; repeatedly;"
    " hardly; barely; earlier; later").split(";"))
