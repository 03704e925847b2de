"""A small English lexicon: part-of-speech defaults and semantic word classes.

Two consumers, one definition:

* the meaning-guided annotator (:mod:`pipeline.meaning_annotator`) tags the
  words of new corpus examples with :func:`pos_of` and finds their verbs;
* the ``word_classes`` feature group (:mod:`features.templates`) adds one atom
  ``c=<class>`` for every class of a phrase's own word, so that words of one
  class share weight: a verb the corpus never used ("scoot over to node 3")
  still reads as motion, because the class was seen with other motion verbs.

The classes were written from general English usage (the way a thesaurus or
WordNet groups verbs and relation words), not from any evaluation set; each
is a closed list, so what it knows is visible here. Inflected forms are
listed explicitly (no stemmer needed at lookup).
"""

from __future__ import annotations

from functools import lru_cache


def _words(text: str) -> frozenset[str]:
    return frozenset(text.split())


#: Semantic classes of words (a word may be in several).
WORD_CLASSES: dict[str, frozenset[str]] = {
    # moving oneself somewhere
    "motion": _words(
        "stroll wander meander bounce whizz dart bolt zoom-over jaunt sortie transiting shuttle shuttling fly-by "
        "bob hurtle shoot-over migrate nudge inch drive steer pilot "
        "go goes going went gone fly flies flying flew flown head heads heading headed move moves "
        "moving moved travel travels travelling traveling travelled traveled proceed proceeds "
        "proceeding proceeded float floats floating floated drift drifts drifting drifted glide "
        "glides gliding zip zips zipping zoom zooming hop hops hopping pop pops popping swing "
        "swings swinging scoot scooting dash dashing hurry hurrying rush rushing return returns "
        "returning returned come comes coming came enter enters entering entered navigate "
        "navigates navigating navigated relocate relocating reposition repositioning transit "
        "transiting translate translating make way cruise cruising jet jetting fly-over run "
        "wander roll rolling shift shifting step stop-by visit visiting visits report reporting "
        "get hustle scurry nip duck pull maneuver manoeuvre advance advancing continue transfer "
        "transition translates relocates repositions transits mosey zipping bop buzz whiz shoot "
        "scoot scoots glide cruise cruises coast coasting hover hovering relocated repositioned "
        "transferred commute sail sailing fly-to headed arrive arrives reach reaching destination "
        "stop-off trip journey"),
    # obtaining an object, or handing it to someone
    "obtain": _words(
        "borrow lend spare fish dig grab-me pick-me bringing fetched retrieved collected gathered procured "
        "pull pulling pulled yank extract extracting "
        "get gets getting got grab grabs grabbing grabbed fetch fetches fetching fetched retrieve "
        "retrieves retrieving retrieved take takes taking took pick picks picking picked collect "
        "collects collecting collected bring brings bringing brought hand hands handing pass "
        "passing give gives giving gather gathering snag snagging nab secure securing acquire "
        "acquiring deliver delivering procure obtain obtaining recover recovering scoop grasp "
        "grasping seize lift lifting need needs want wants like require requires carry carrying "
        "haul hauling ferry ferrying send sending toss fetching retrieval pickup pick-up "
        "snagging nabbing grabbed handed passed gave given"),
    # two modules joined by a hatch
    "connect": _words(
        "joins-up opens-to leading coupling docking berth mated-to connected-to junction linkage corridor "
        "crossover gateway doorway door "
        "connected connects connect connecting connection joined joins join joining linked links "
        "link linking attached attaches attach mounted mounts docked docks berthed berths mated "
        "coupled hooked adjoins adjoining adjacent leads lead opens open onto hatch hatches "
        "passage passageway tunnel bridge between reachable accessible interfaces interface mates "
        "bolted abuts abut borders links-up hooks-up gives access adjoined neighbours neighbors "
        "attached-to route path way through"),
    # an object being somewhere
    "locate": _words(
        "positioned stowage stored-in sitting-in tucked-away floating-in hiding hidden rests lodged kept-in "
        "inside-of placed-in housed "
        "located location stored store stowed stow kept keep left leave put placed place moved "
        "sitting sits sit lying lies floating found find lives living stashed parked tucked "
        "strapped velcroed secured mounted clipped resting rests packed inside currently now "
        "there is are was were misplaced hanging stuck wedged relocated transferred stashed "
        "sitting dropped forgot forgotten lost belongs goes stays stayed ended"),
    # negation and cancelling
    "negation": _words(
        "nah no-need needn't shouldn't won't wouldn't hold-off off scrap scratch-that "
        "not n't no never don't dont do_not doesn't didn't won't shouldn't mustn't cannot can't "
        "cancel cancelled canceled forget nevermind never-mind skip avoid without stay "
        "scratch scrub disregard ignore belay nope negative none"),
    "question": _words(
        "whereabout wondering wonder curious confirm verify status report any-idea idea clue "
        "where where's wheres what what's whats which how who whom whose why when whereabouts "
        "tell know seen see show list any anything"),
    "ability": _words(
        "can could able help capable capabilities capability abilities options commands "
        "command functions features skills do does"),
    "social": _words(
        "hiya howdy yo sup greetings salutations cheerio bravo kudos thx nice-one well-done great-job sweet ace "
        "lovely brilliant "
        "thanks thank thx ty cheers appreciate appreciated great good nice well awesome cool "
        "perfect excellent hello hi hey morning evening afternoon night bye goodbye later "
        "welcome sorry roger copy copied wilco ok okay k alright understood acknowledged ack "
        "affirmative lol haha yay wow job work done"),
    "stop": _words(
        "stand-by standstill hold-up hold-on halt-all quit cut nevermind "
        "stop stops stopping halt halts abort aborts aborting freeze hold holding wait standby "
        "stand pause pausing cease quit kill belay enough"),
    # requests the robot has no skill for
    "unsupported": _words(
        "photo-of snap selfie zoom stream broadcast sweep mop dust vacuum sanitize charge spray paint draw write "
        "read sort organize organise arrange stack unpack pack carry-to move-it deliver-to weigh count hug "
        "photo photos photograph picture pictures pic snapshot image images video film filming "
        "record recording shoot open close shut lock unlock clean cleaning wipe vacuum charge "
        "charging recharge plug unplug dock undock berth sing dance play joke turn switch press "
        "push throw toss drop put place inspect scan measure check test fix repair install "
        "remove replace tighten loosen cut weld print call dial email text message look watch "
        "listen say speak talk order cook feed water spin rotate flip tumble launch deploy "
        "jettison land outside spacewalk eva"),
    # politeness, hedges and fillers: no content
    "filler": _words(
        "please pls plz kindly just quickly asap now maybe perhaps possibly um uh er erm hmm so "
        "well like actually basically really yo"),
    # address and radio procedure
    "radio": _words("astrobee bee robot buddy houston over out copy roger wilco"),
    "correction": _words("correction actually instead rather sorry mean meant scratch that no wait"),
    # task structure (dcg.tasks): order of steps, avoidance, repetition, conditions on events
    "sequence": _words(
        "then afterwards afterward after next finally later subsequently followed before first "
        "second third last lastly eventually beforehand"),
    "avoidance": _words(
        "without avoid avoiding avoids bypass bypassing skip skipping dodge dodging circumvent "
        "never away clear out steer keep stay"),
    "repeat": _words(
        "patrol patrolling patrols again repeat repeatedly repeating forever continuously "
        "continually loop looping loops circuit circuits rounds round cycle cycling alternate "
        "alternating endlessly indefinitely nonstop perpetually constantly keep keeps back forth "
        "shuttle shuttling laps lap"),
    "condition": _words(
        "whenever when once if until till unless every each time anytime soon case should "
        "after before"),
    "event": _words(
        "call calls called calling summon summons page pages ping pings radio radios rings shout "
        "shouts yell yells closed shut blocked sealed locked jammed stuck visited been reached "
        "leave leaves leaving left exit exits exiting finished done"),
}

#: Name words too generic to identify an object on their own ("the lab", "the module").
GENERIC_NAME_WORDS = frozenset("the of and module capsule node lab laboratory experiment "
                               "international station crew science outpost".split())

#: Other words people use for an object type (a type's own name is always known).
TYPE_SYNONYMS: dict[str, tuple[str, ...]] = {
    "flashlight": ("torch", "flash light"), "laptop": ("computer", "notebook", "pc"),
    "camera": ("cam",), "medkit": ("med kit", "first aid kit", "medical kit", "first aid"),
    "first_aid_kit": ("medkit", "med kit", "first aid", "medical kit"),
    "toolbox": ("tool box", "toolkit", "tool kit"), "tablet": ("ipad", "pad"),
    "headset": ("headphones", "head set"), "bag": ("pouch", "sack"), "crate": ("box",),
    "wrench": ("spanner",), "drill": ("power drill",), "screwdriver": ("screw driver",),
    "hammer": ("mallet",), "multimeter": ("meter", "voltmeter"), "locker": ("cabinet",),
}

#: Closed-class parts of speech (Penn tags); open-class words default by shape.
_POS: dict[str, str] = {}
for _tag, _ws in {
    "DT": "the a an this that these those every each some any another all both either neither no",
    "PRP": "i you me we us it he she they him her them yourself myself ourselves u ya y'all",
    "PRP$": "my your our its their his",
    "IN": "of in inside within into onto on at from by with for through toward towards near "
          "beside between about under below above behind across via after before like out than "
          "until while since as because if off upon beneath underneath throughout past around "
          "along versus per without whenever once unless till",
    "TO": "to",
    "CC": "and or but plus nor &",
    "MD": "can could would will shall should may might must 'll can't couldn't won't wouldn't "
          "shouldn't cannot",
    "WRB": "where how when why whereabouts where's how's where'd how'd where've",
    "WP": "what who whom what's who's what've what'd whatcha",
    "WDT": "which whichever",
    "UH": "please pls plz thanks thank ok okay hey hi hello yo yes no yeah yep nope um uh er erm "
          "hmm oops roger copy wilco affirmative negative cheers sorry bye goodbye alright thx ty "
          "lol wow",
    "RB": "not n't now just still also too again back there here then quickly asap really maybe "
          "perhaps already right soon directly immediately straight away currently never "
          "actually instead rather please kindly over",
    "VBZ": "is 's has does goes leads connects opens sits lies lives there's what's that's it's "
           "here's isn't doesn't hasn't",
    "VBP": "are am do have 're 'm don't aren't haven't i'm you're we're they're let's need want "
           "like i'd i'll we'd we'll",
    "VBD": "was were did had went left put moved got brought took",
    "VBN": "been connected joined linked attached mounted docked located stored stowed kept placed "
           "found seen gone done berthed mated coupled hooked parked stashed tucked",
    "VBG": "going flying heading moving sitting lying floating",
    "RP": "up down",
    "JJ": "left right front back next close adjacent japanese european american russian main "
          "little big small large other second first last previous nearest closest new old "
          "same different",
}.items():
    for _w in _ws.split():
        _POS.setdefault(_w, _tag)

#: Base-form verbs of commands (tagged VB when they open a clause).
COMMAND_VERBS = _words(
    "go fly head move travel proceed float drift glide zip zoom hop pop swing scoot dash hurry "
    "rush return come enter navigate relocate reposition transit translate make cruise jet run "
    "roll shift step visit report get hustle scurry nip duck pull maneuver manoeuvre advance "
    "continue transfer stay leave "
    "grab fetch retrieve take pick collect bring hand pass give gather snag nab secure acquire "
    "deliver procure obtain recover scoop grasp seize lift "
    "stop halt abort freeze hold wait pause cease quit cancel belay forget skip avoid ignore "
    "photograph film record shoot open close shut lock unlock clean wipe vacuum charge "
    "recharge plug unplug dock undock berth sing dance play turn switch press push throw toss "
    "drop put place inspect scan measure check test fix repair install remove replace tighten "
    "loosen cut weld print call dial email text message look watch listen say speak talk "
    "order cook feed water spin rotate flip tumble launch deploy jettison land tell show help "
    "find locate bring patrol circle alternate tour keep")

#: Parts of speech whose words never name an object on their own, even inside a name
#: ("node *3*", "*i* hab", "*the* cupola").
NOT_NAME_PARTS = frozenset({"CD", "PRP", "PRP$", "DT", "IN", "TO", "CC"})

#: Number words by value (``NUMBER_WORDS[2] == "two"``) and ordinal words by rank (``ORDINAL_WORDS[0]
#: == "first"``), shared by the names here and the h2sl selection features.
NUMBER_WORDS = tuple("zero one two three four five six seven eight nine ten eleven twelve".split())
ORDINAL_WORDS = tuple("first second third fourth fifth sixth seventh eighth ninth tenth".split())
_NUMBERS = frozenset(NUMBER_WORDS)


def short_ordinal(n: int) -> str:
    """``1`` -> "1st", ``2`` -> "2nd", ``4`` -> "4th" (ranks 1 to 10)."""
    return f"{n}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(n, 'th') }"


def numbered_names(object_id: str, object_type: str) -> tuple[str, ...]:
    """How people name an object whose id numbers it among its type, as world files write
    them (``drill_2`` of type ``drill``): "drill 2", "drill two", "drill number 2",
    "drill #2", "the second drill", "2nd drill". Empty for any other id."""
    base, sep, number = object_id.rpartition("_")
    if not sep or base != object_type or not number.isdigit() or not 1 <= int(number) <= len(ORDINAL_WORDS):
        return ()
    n = int(number)
    t = object_type.replace("_", " ")
    word, ordinal = NUMBER_WORDS[n], ORDINAL_WORDS[n - 1]
    return (f"{t} {n}", f"{t} {word}", f"{t} number {n}", f"{t} number {word}", f"{t} #{n}",
            f"{ordinal} {t}", f"{short_ordinal(n)} {t}")


@lru_cache(maxsize=65536)
def word_classes(word: str) -> tuple[str, ...]:
    """The semantic classes of a lower-cased word, in a fixed order (empty if none)."""
    return tuple(c for c, ws in WORD_CLASSES.items() if word in ws)


def pos_of(word: str, first: bool = False) -> str:
    """A Penn tag for a lower-cased word: closed classes from the table, others by shape.

    ``first``: the word opens a clause (an imperative verb there is ``VB``).
    """
    if first and word in COMMAND_VERBS:
        return "VB"
    tag = _POS.get(word)
    if tag is not None:
        return tag
    if word.isdigit() or word in _NUMBERS:
        return "CD"
    if word in COMMAND_VERBS:
        return "VB"
    if word.endswith("ly") and len(word) > 4:
        return "RB"
    if word.endswith("ing") and len(word) > 5:
        return "VBG"
    if word.endswith("ed") and len(word) > 4:
        return "VBN"
    if word.endswith("n't"):
        return "RB"
    return "NN"


def is_english_word(word: str) -> bool:
    """Whether the lexicon knows ``word`` (then it is not read as a typo of a name: "right"
    is not "light", "lap" is not "lab")."""
    return word in _POS or word in COMMAND_VERBS or bool(word_classes(word))
