"""What a person wants, as conditions on the final state: the goal language.

An utterance is read left to right into phrases of `data/goal_language.yaml` (dishes
of `data/recipes/`, object words of `data/vocabulary.yaml` and every AI2-THOR type,
command verbs, add/remove/swap words, numbers, filler). A dish asks for its recipe's
conditions; "with/add/extra X" and "without/no/skip/hold the/leave out/minus/except X"
change its ingredients, "X instead of Y" and "replace Y with X" swap them, "only"
keeps just the ones named; a command verb asks for its own conditions ("put the apple
in the fridge" -> `Apple in Fridge`); "and", "then" and commas join parts, and "then",
"after that", "afterwards" say their order (`GoalSpec.order`). Nothing is
skipped: a word that is none of these, or an object no part of the goal uses, stops
the parse with the words not understood and the closest known ones.
"""

# ruff: noqa: ARG002  (every `_on_<kind>` reading handler takes (value, word), used or not)
from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from heron.data_tables import data_table
from heron.decompose.recipes import DecompositionError, recipes
from heron.tasks import Condition, GoalSpec


class NotUnderstood(DecompositionError):
    """Some words of the utterance are not part of HERON's goal language."""


class Contradiction(NotUnderstood):
    """Two phrases of the utterance ask for opposite things ("with apple" and "without
    apple"): neither is dropped in favour of the other; the person says which they meant."""


@dataclass
class Word:
    """One phrase of the utterance with the readings it may have."""

    text: str
    readings: list[tuple[str, Any]]
    kind: str = ""
    value: Any = None
    said: str = ""  # as the person wrote it ("don't", where `text` is "dont"): what messages quote

    def __post_init__(self) -> None:
        self.said = self.said or self.text


@dataclass
class DishOrder:
    name: str
    include: list[str] = field(default_factory=list)
    exclude: list[str] = field(default_factory=list)
    only: bool = False


@dataclass
class Command:
    verb: str
    objects: list[str] = field(default_factory=list)
    prep: str | None = None
    place: str | None = None
    extra: dict[str, list[str]] = field(default_factory=dict)  # object -> extra conditions


def _camel_words(type_name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", " ", type_name).lower()


@cache
def lexicon() -> dict[str, list[tuple[str, Any]]]:  # noqa: C901 (one loop per data table)
    """Phrase -> readings (kind, value), from the data files."""
    lang = data_table("goal_language.yaml")
    lex: dict[str, list[tuple[str, Any]]] = {}

    def put(phrase: str, kind: str, value: Any = None) -> None:
        lex.setdefault(str(phrase).lower(), []).append((kind, value))

    for name in data_table("object_types.json")["types"]:
        put(_camel_words(name), "obj", name)
        put(name.lower(), "obj", name)
    for word, type_name in data_table("vocabulary.yaml")["words"].items():
        lex[word] = [r for r in lex.get(word, []) if r[0] != "obj"]
        put(word, "obj", type_name)
    for dish, recipe in recipes().items():
        for alias in recipe["names"]:
            put(alias, "dish", dish)
    kinds = ("filler", "dish_verbs", "joiners", "add", "remove", "only", "instead", "replace", "negation")
    for kind in kinds:
        for phrase in lang[kind]:
            put(phrase, kind, None)
    for verb, spec in lang["commands"].items():
        for phrase in spec["words"]:
            put(phrase, "cmd", verb)
    for phrase, prep in lang["places"].items():
        put(phrase, "prep", prep)
    for phrase, what in lang["portions"].items():
        put(phrase, "portion", what)
    for phrase, liquid in lang["liquids"].items():
        put(phrase, "liquid", liquid)
    for phrase, pair in lang["vessels"].items():
        put(phrase, "vessel", tuple(pair))
    for phrase, n in lang["numbers"].items():
        put(phrase, "num", n)
    return lex


def _lemma(word: str) -> str:
    """The dictionary form of a plural noun ('tomatoes' -> 'tomato'), via lemminflect."""
    from lemminflect import getLemma

    lemmas = getLemma(word, upos="NOUN")
    return lemmas[0] if lemmas else word


def tokenize(utterance: str) -> list[str]:
    """Lower-case words; punctuation separates them, '&' and '+' read as 'and'. A symbol
    (an emoji, '°') is a word of its own, so it is reported as not understood, not dropped."""
    return [word for word, _ in _tokens(utterance)]


def _tokens(utterance: str) -> list[tuple[str, str]]:
    """Each word as read (apostrophes left out: "don't" is "dont") and as written."""
    text = utterance.lower()
    text = re.sub(r"[&+]", " and ", text)
    text = re.sub(r"[,;]", " , ", text)
    kept = []
    for ch in text:
        kind = unicodedata.category(ch)
        keep = ch.isalnum() or ch in ", '\u2019"
        kept.append(ch if keep else f" {ch} " if kind.startswith("S") else " ")
    pairs = [(w.replace("'", "").replace("\u2019", ""), w) for w in "".join(kept).split()]
    return [(word, said) for word, said in pairs if word]


def read_phrases(utterance: str) -> list[Word]:
    """Longest-match phrases; unknown words are reported (with the closest known), never skipped."""
    lex = lexicon()
    pairs = _tokens(utterance)
    tokens = [word for word, _ in pairs]
    written = [said for _, said in pairs]
    words: list[Word] = []
    unknown: list[str] = []
    i = 0
    while i < len(tokens):
        for n in range(min(4, len(tokens) - i), 0, -1):
            phrase = " ".join(tokens[i : i + n])
            readings = lex.get(phrase) or (lex.get(_lemma(phrase)) if n == 1 else None)
            if not readings and n == 1 and phrase.isdigit():
                readings = [("num", int(phrase))]
            if readings:
                words.append(Word(phrase, list(readings), said=" ".join(written[i : i + n])))
                i += n
                break
        else:
            unknown.append(written[i])
            i += 1
    if unknown:
        raise NotUnderstood(_not_understood(unknown))
    return words


def _not_understood(unknown: list[str]) -> str:
    from rapidfuzz import fuzz, process

    lex = lexicon()
    choices = [p for p, rs in lex.items() if any(k in ("dish", "obj", "cmd") for k, _ in rs)]
    joined = {p.replace(" ", "") for p in choices if " " in p}  # 'tomatosliced': say 'tomato sliced'
    choices = [p for p in choices if " " in p or p not in joined]
    parts = []
    for word in dict.fromkeys(unknown):
        # Plain edit similarity: WRatio scores a word against any short part of a choice,
        # so 'bannana' matched 'pan' and 'bake'; a typo keeps most of its word (>= 70), and
        # a suggestion far behind the best one ('toaster' for 'tomatoe') is left out.
        found = process.extract(word, choices, scorer=fuzz.ratio, limit=3)
        close = [m for m, score, _ in found if score >= max(70.0, found[0][1] - 10.0)] if found else []
        parts.append(f"'{word}'" + (f" (did you mean: {', '.join(close)}?)" if close else ""))
    dishes = ", ".join(recipes())
    return (
        f"did not understand {', '.join(parts)}; known dishes: {dishes}; commands: slice, put … in/on …, "
        "cook/fry/boil/heat, toast, open/close, turn on/off, fill … with …, bring"
    )


@dataclass
class _Reader:
    """Left-to-right interpretation of the phrases into dish orders and commands."""

    words: list[Word]
    current: GoalSpec | None
    dishes: list[DishOrder] = field(default_factory=list)
    commands: list[Command] = field(default_factory=list)
    quantities: dict[str, int] = field(default_factory=dict)
    mode: str | None = None
    frame: DishOrder | Command | None = None
    pending: str | None = None  # 'instead': the next object is replaced; 'replace': excluded first
    last_obj: str | None = None
    number: int | None = None
    portion: str | None = None
    changes: DishOrder = field(default_factory=lambda: DishOrder(name=""))
    #: The user's own words that put an ingredient in or left it out, by (item, "in"/"out"):
    #: a contradiction quotes both.
    said: dict[tuple[str, str], tuple[int, str]] = field(default_factory=dict)
    at: int = 0  # the word being read
    mod_at: int | None = None  # the add/remove/instead/replace word the current change began with
    last_obj_at: int = 0
    #: Which part of the said order each dish order and command is in (by id; "then" starts the next).
    stage: int = 0
    stage_of: dict[int, int] = field(default_factory=dict)

    def next_kinds(self, i: int) -> list[set[str]]:
        return [{k for k, _ in w.readings} for w in self.words[i + 1 :] if not _only_filler(w)]

    def choose(self, i: int) -> tuple[str, Any]:  # noqa: C901 (one rule per ambiguity)
        """Pick one reading of word i from its context."""
        w = self.words[i]
        kinds = {k: v for k, v in reversed(w.readings)}
        ahead = self.next_kinds(i)
        nxt = ahead[0] if ahead else set()
        in_command = isinstance(self.frame, Command)
        if "dish" in kinds and "obj" in kinds:
            return (
                ("obj", kinds["obj"])
                if (self.mode or in_command or self.pending)
                else ("dish", kinds["dish"])
            )
        if "liquid" in kinds and (in_command and self.frame.verb == "fill"):  # type: ignore[union-attr]
            return "liquid", kinds["liquid"]
        if "obj" in kinds and "cmd" in kinds:  # "microwave the egg" / "in the microwave"
            awaiting = in_command and self.frame.prep is not None and self.frame.place is None  # type: ignore[union-attr]
            return (
                ("cmd", kinds["cmd"])
                if nxt & {"obj", "num", "portion", "vessel"} and not awaiting
                else ("obj", kinds["obj"])
            )
        if "dish" in kinds and "cmd" in kinds:
            return ("cmd", kinds["cmd"]) if nxt & {"obj", "num", "portion"} else ("dish", kinds["dish"])
        if "dish_verbs" in kinds and "cmd" in kinds:
            return ("dish_verbs", None) if "dish" in nxt else ("cmd", kinds["cmd"])
        if "cmd" in kinds and "remove" in kinds:
            later = set().union(*ahead[:4]) if ahead else set()
            return ("cmd", kinds["cmd"]) if "prep" in later and not self.dishes else ("remove", None)
        if "add" in kinds and "prep" in kinds:
            return ("prep", kinds["prep"]) if in_command else ("add", None)
        if "cmd" in kinds and "dish_verbs" not in kinds and "dish" in nxt and "obj" not in nxt:
            return "dish_verbs", None
        for kind in ("dish", "cmd", "obj", "vessel", "liquid", "portion", "num", "instead", "replace", "only",
                     "remove", "negation", "add", "prep", "joiners", "dish_verbs", "filler"):  # fmt: skip
            if kind in kinds:
                return kind, kinds[kind]
        raise AssertionError(w)

    def run(self) -> None:
        for i in range(len(self.words)):
            self.at = i
            kind, value = self.choose(i)
            self.words[i].kind, self.words[i].value = kind, value
            getattr(self, f"_on_{kind}")(value, self.words[i])
        if self.pending == "replace":
            raise NotUnderstood("'replace' needs 'replace X with Y'")
        last = self.words[-1] if self.words else None  # "salad with grilled vegetable": fillers after
        if (
            last is not None
            and last.kind in ("add", "remove")
            and last.text not in data_table("goal_language.yaml")["adds_to_goal"]  # "with apple too"
        ):
            raise NotUnderstood(
                f"'{last.said}' needs what to add or leave out after it, e.g. '{last.said} tomato'"
            )
        for c in self.commands:
            _check_command(c)

    # --------------------------------------------------------------- readings
    def _on_filler(self, value: Any, w: Word) -> None:
        if self.pending == "replace" and w.text in data_table("goal_language.yaml")["replace_with"]:
            self.pending = "replacing"  # "swap the apple for an egg"

    def _on_dish_verbs(self, value: Any, w: Word) -> None:
        pass

    def _on_joiners(self, value: Any, w: Word) -> None:
        self.pending = None if self.pending == "instead" else self.pending
        ordered = w.text in data_table("goal_language.yaml")["ordered_joiners"]
        if ordered and (self.dishes or self.commands) and self.stage in self.stage_of.values():
            self.stage += 1  # "a salad, then a coffee": what follows comes after
        elif ordered and not self.stage_of and self.current is not None:
            self.stage = 1  # "and then a coffee" in a goal change: after what is wanted already

    def _on_dish(self, value: str, w: Word) -> None:
        if self.mode == "remove":
            raise NotUnderstood(
                f"'{w.text}' is a dish: name an ingredient to leave out (without apple, no tomato)"
            )
        if self.number == 0:
            raise NotUnderstood(f"'0 {w.text}': nothing to make; ask for a {value}, or leave it out")
        if self.number is not None:
            if self.number != 1:
                self.quantities[value] = self.number  # "three salads": said, not silently made one
            self.number = None
        order = DishOrder(name=value)
        if self.last_obj is not None and self.mode is None and self.frame is None:
            order.include.append(self.last_obj)  # "an egg salad": the egg goes in
            self.said.pop((self.last_obj, "in"), None)  # said as "egg salad", not as "egg"
            self._said(self.last_obj, "in", self.last_obj_at)
            self.changes.include.remove(self.last_obj)
        self.dishes.append(order)
        self.stage_of[id(order)] = self.stage
        self.frame, self.mode, self.pending, self.last_obj = order, None, None, None
        self.mod_at = None

    def _on_cmd(self, value: str, w: Word) -> None:
        self.frame = Command(verb=value)
        self.commands.append(self.frame)
        self.stage_of[id(self.frame)] = self.stage
        self.mode, self.pending, self.last_obj, self.mod_at = None, None, None, None

    def _on_add(self, value: Any, w: Word) -> None:
        if self.pending == "replace":
            self.pending = "replacing"
        if w.text in ("extra", "more") and self.number is None:
            self.number = 2  # "extra tomato": one more than one, said in the one-per-type note
        self._modify("add")

    def _on_remove(self, value: Any, w: Word) -> None:
        self._modify("remove")

    def _on_negation(self, value: Any, w: Word) -> None:
        """ "don't make a salad": a goal says what to make, so a negated dish or command is an
        error quoting it; before an ingredient ("a salad, don't tomato") it leaves it out."""
        ahead = [(i, x) for i, x in enumerate(self.words) if i > self.at and not _only_filler(x)]
        if not ahead:
            raise NotUnderstood(f"'{w.said}' needs what to leave out, e.g. '{w.said} add tomato'")
        if not ({k for k, _ in ahead[0][1].readings} & {"dish_verbs", "dish", "cmd"}):
            self._modify("remove")
            return
        end = next((i for i, x in ahead if {k for k, _ in x.readings} & {"dish", "obj"}), ahead[-1][0])
        quoted = " ".join(x.said for x in self.words[self.at : end + 1])
        raise NotUnderstood(
            f"'{quoted}': HERON plans what to make, not what not to make; say what you want "
            "(e.g. 'make coffee', or 'make coffee instead' to change the goal), or leave out "
            "an ingredient ('a salad without tomato')"
        )

    def _modify(self, mode: str) -> None:
        self.mode, self.mod_at = mode, self.at
        if isinstance(self.frame, Command) or self.frame is None:
            self.frame = self.dishes[-1] if self.dishes else self.changes

    def _on_only(self, value: Any, w: Word) -> None:
        order = (
            self.frame if isinstance(self.frame, DishOrder) else (self.dishes[-1] if self.dishes else None)
        )
        (order or self.changes).only = True

    def _on_instead(self, value: Any, w: Word) -> None:
        if self.last_obj is None:
            raise NotUnderstood("'instead of' needs 'X instead of Y': name what to use before it")
        self._modify("remove")
        self.pending = "instead"

    def _on_replace(self, value: Any, w: Word) -> None:
        self._modify("remove")
        self.pending = "replace"

    def _on_num(self, value: int, w: Word) -> None:
        self.number = value

    def _on_portion(self, value: str, w: Word) -> None:
        self.portion = value

    def _on_prep(self, value: str, w: Word) -> None:
        if isinstance(self.frame, Command):
            if self.frame.prep is not None and self.frame.place is None:
                raise NotUnderstood(f"did not understand '{w.text}' after '{self.frame.prep}'")
            self.frame.prep = value
        elif not (
            self.next_kinds(self.words.index(w))[:1] and "dish" in self.next_kinds(self.words.index(w))[0]
        ):
            raise NotUnderstood(
                f"did not understand '{w.text}' here: a place belongs to a command "
                "('put the apple in the fridge')"
            )

    def _on_vessel(self, value: tuple[str, str], w: Word) -> None:
        self.portion = f"filled with {value[1]}"
        self._on_obj(value[0], w)

    def _on_liquid(self, value: str, w: Word) -> None:
        if isinstance(self.frame, Command) and self.frame.verb == "fill":
            self.frame.place = value
            return
        raise NotUnderstood(f"did not understand '{w.text}' here (fill a mug with {w.text}?)")

    def _on_obj(self, value: str, w: Word) -> None:
        if self.number is not None:
            self.quantities[value] = self.number
            self.number = None
        portion, self.portion = self.portion, None
        frame = self.frame
        if isinstance(frame, Command):
            self._command_obj(frame, value, portion)
        elif frame is None and self.mode is None:
            self.changes.include.append(value)  # maybe "an egg salad"; else reported if unused
            self._said(value, "in", self.at)
        else:
            order = frame if isinstance(frame, DishOrder) else self.changes
            self._order_obj(order, value)
        self.last_obj, self.last_obj_at = value, self.at

    def _said(self, item: str, way: str, start: int | None) -> None:
        """Remember the words from `start` to the current one as what asked for `item` in or out."""
        begin = self.at if start is None else start
        words = " ".join(w.said for w in self.words[begin : self.at + 1])
        self.said.setdefault((item, way), (begin, words))

    def _order_obj(self, order: DishOrder, value: str) -> None:
        if self.pending == "instead":  # "X instead of Y": X was added, Y goes
            if self.last_obj is not None and self.last_obj not in order.include:
                order.include.append(self.last_obj)
                order.exclude = [x for x in order.exclude if x != self.last_obj]
            if self.last_obj is not None:
                self._said(self.last_obj, "in", self.last_obj_at)
            order.exclude.append(value)
            self._said(value, "out", self.last_obj_at)
            self.pending, self.mode = None, "add"
        elif self.pending == "replace":
            order.exclude.append(value)
            self._said(value, "out", self.mod_at)
        elif self.pending == "replacing":
            order.include.append(value)
            self._said(value, "in", self.mod_at)
            self.pending = None
        elif self.mode == "remove":
            order.exclude.append(value)
            self._said(value, "out", self.mod_at)
        else:
            order.include.append(value)
            self._said(value, "in", self.mod_at)

    def _command_obj(self, frame: Command, value: str, portion: str | None) -> None:
        if frame.prep is not None and frame.place is None:
            frame.place = value
            return
        if frame.place is not None:  # "... in the fridge and the tomato in the bowl"
            frame = Command(verb=frame.verb)
            self.commands.append(frame)
            self.stage_of[id(frame)] = self.stage
            self.frame = frame
        frame.objects.append(value)
        if portion:
            frame.extra.setdefault(value, []).append(f"{value} {portion}")


def _only_filler(w: Word) -> bool:
    return all(k == "filler" for k, _ in w.readings)


def _check_command(c: Command) -> None:
    spec = data_table("goal_language.yaml")["commands"][c.verb]
    if not c.objects:
        raise NotUnderstood(f"'{spec['words'][0]}' needs an object: {spec['words'][0]} what?")
    if spec.get("needs_place") and c.place is None:
        raise NotUnderstood(f"'{spec['words'][0]} the {c.objects[0].lower()}' needs a place: in or on what?")
    if spec.get("with_liquid") and c.place is None:
        raise NotUnderstood(f"fill the {c.objects[0].lower()} with what? (water or coffee)")
    if spec.get("from_place") and c.place is None:
        raise NotUnderstood(f"take the {c.objects[0].lower()} out of what?")


def command_conditions(c: Command) -> list[Condition]:
    """The conditions a direct command asks for."""
    from heron.grounding import WORK_AREA_TYPE

    spec = data_table("goal_language.yaml")["commands"][c.verb]
    out: list[Condition] = []
    for o in c.objects:
        prep = c.prep if c.prep in ("in", "on") else _placement(c.place)
        for template in spec["conditions"]:
            out.append(Condition.parse(template.format(o=o, t=c.place, prep=prep)))
        if (
            c.place
            and not spec.get("needs_place")
            and not spec.get("from_place")
            and not spec.get("with_liquid")
        ):
            out.append(Condition.parse(f"{o} {prep} {c.place}"))  # "heat the mug in the microwave"
        out += [Condition.parse(x) for x in c.extra.get(o, [])]
    return [x for x in out if not (x.target == WORK_AREA_TYPE and x.obj == WORK_AREA_TYPE)]


def _route_changes(orders: list[DishOrder]) -> None:
    """Give each ingredient change to the dish it concerns ("a salad and a coffee without
    apple": the salad): a left-out ingredient to every dish that has it, an added one to
    the last dish that takes it. Leaving out what no dish has, or what a dish cannot be
    made without, is an error, never ignored."""
    from heron.decompose.recipes import ingredients, required_objects

    takes = {o.name: ingredients(recipes()[o.name]) for o in orders}
    for order in orders:
        for item in [i for i in order.exclude if i not in takes[order.name]]:
            order.exclude.remove(item)
            needing = [o.name for o in orders if item in required_objects(recipes()[o.name])]
            if needing:
                raise NotUnderstood(f"the {needing[0]} cannot be made without the {item}: it needs it")
            _no_tool_left_out(item, orders)
            having = [o for o in orders if item in takes[o.name]]
            if not having:
                dishes = " and ".join(o.name for o in orders)
                known = ", ".join(sorted(set().union(*takes.values()))) or "none"
                raise NotUnderstood(f"nothing to leave out: the {dishes} has no {item}; it can take: {known}")
            for o in having:
                o.exclude.append(item)
        for item in [i for i in order.include if i not in takes[order.name]]:
            fit = next((o for o in reversed(orders) if item in takes[o.name]), None)
            if fit is not None:
                order.include.remove(item)
                fit.include.append(item)


def _no_contradiction(orders: list[DishOrder], said: dict[tuple[str, str], tuple[int, str]]) -> None:
    """An ingredient both asked for and left out of one dish ("a salad with apple and without
    apple") is an error quoting both phrases: dropping either would silently answer a goal
    the person did not give."""
    for order in orders:
        for item in dict.fromkeys(i for i in order.include if i in order.exclude):
            first, second = sorted(
                (said.get((item, "in"), (-1, f"with {item.lower()}")), said.get((item, "out"), (-1, "")))
            )
            raise Contradiction(
                f"'{first[1]}' and '{second[1]}' contradict each other: the {order.name} cannot be both "
                f"with and without the {item}; keep only one of the two"
            )


def _no_tool_left_out(item: str, orders: list[DishOrder]) -> None:
    """Leaving out a tool or appliance a dish's plan uses ("coffee without coffee machine")
    is an error saying so: it is not an ingredient the dish lacks ("the coffee has no
    CoffeeMachine"), and a plan cannot be made around it."""
    from heron.decompose.planner import tools_for
    from heron.decompose.recipes import dish_conditions, ingredients

    for order in orders:
        takes = ", ".join(sorted(ingredients(recipes()[order.name]))) or "none"
        for c in dish_conditions(DishOrder(name=order.name), None)[0]:
            if item not in tools_for(c):
                continue
            if c.relation != "cooked":  # the one knife slices, the one machine brews: no other way
                raise NotUnderstood(
                    f"the {order.name} cannot be made without the {item}: it needs it for '{c}'"
                )
            raise NotUnderstood(
                f"the {order.name} cannot be made without the {item}: HERON may use it for '{c}' and "
                f"cannot leave a tool or appliance out of a plan; leave out an ingredient instead "
                f"(the {order.name} takes: {takes})"
            )


def _merge_repeats(orders: list[DishOrder], quantities: dict[str, int]) -> list[DishOrder]:
    """A dish named twice ("a salad and a salad") is one dish asked for twice: counted like
    "two salads" (one of each dish), not as two of each of its ingredients."""
    merged: dict[str, DishOrder] = {}
    for order in orders:
        first = merged.setdefault(order.name, order)
        if first is not order:
            first.include += order.include
            first.exclude += order.exclude
            first.only = first.only or order.only
            quantities[order.name] = quantities.get(order.name, 1) + 1
    return list(merged.values())


def _count_shared(per_dish: list[list[Condition]], quantities: dict[str, int]) -> None:
    """An object two dishes named together both use ("toast and a sandwich": the bread) is one
    object (one per type): counted like "two breads", so the note says so."""
    uses: dict[str, int] = {}
    for conds in per_dish:
        for obj in {c.obj for c in conds if c.relation not in ("not_in", "not_on")}:
            uses[obj] = uses.get(obj, 0) + 1
    for obj, count in uses.items():
        if count > 1:
            quantities.setdefault(obj, count)


def _one_place_each(conditions: list[Condition], dishes: list[str]) -> None:
    """One object cannot end in two places: say so (the planner would only find no plan)."""
    places: dict[str, list[str]] = {}
    for c in conditions:
        if c.relation in ("in", "on") and c.target:
            places.setdefault(c.obj, []).append(f"{c.relation} the {c.target}")
    for obj, where in places.items():
        if len(where) > 1:
            wanted = f"the {' and the '.join(dishes)} need" if len(dishes) > 1 else "the goal needs"
            raise NotUnderstood(
                f"{wanted} the {obj} {' and '.join(where)}, but HERON plans one {obj} "
                "(one object per type): ask for one, then the other"
            )


def _adds_to_goal(words: list[Word]) -> bool:
    """Does the utterance add its dish to the current goal (`adds_to_goal`, or a leading "and")?"""
    text = f" {' '.join(w.text for w in words)} "
    adding = data_table("goal_language.yaml")["adds_to_goal"]
    return text.startswith(" and ") or any(f" {phrase} " in text for phrase in adding)


def _placement(place: str | None) -> str:
    return (
        "on" if place in ("StoveBurner", "CounterTop", "Plate", "SinkBasin", "DiningTable", "Shelf") else "in"
    )


def read_goal(utterance: str, current: GoalSpec | None = None) -> GoalSpec:
    """The utterance as a GoalSpec of conditions; NotUnderstood names whatever was not understood."""
    words = read_phrases(utterance)
    reader = _Reader(words, current)
    reader.run()
    return _assemble(reader, utterance.strip(), current)


def _assemble(reader: _Reader, utterance: str, current: GoalSpec | None) -> GoalSpec:
    from heron.decompose.recipes import dish_conditions

    changes = reader.changes
    orders = list(reader.dishes)
    changed = bool(changes.include or changes.exclude or changes.only or reader.commands)
    if current is not None and not orders and changed:
        orders = [
            DishOrder(name=d)
            for d in current.dishes or ((current.dish,) if current.dish in recipes() else ())
        ]
    if changes.include or changes.exclude or changes.only:
        if not orders:
            named = ", ".join(o.lower() for o in changes.include + changes.exclude)
            raise NotUnderstood(
                f"did not understand what to do with the {named}: name a dish ({', '.join(recipes())}) "
                "or a command (slice, put … in …, cook, …)"
            )
        target = orders[-1]
        target.include += changes.include
        target.exclude += changes.exclude
        target.only = target.only or changes.only
    if not orders and not reader.commands:
        raise NotUnderstood(
            f"did not understand {utterance!r}: it names no dish ({', '.join(recipes())}) and no command"
        )
    orders = _merge_repeats(orders, reader.quantities)
    _route_changes(orders)
    _no_contradiction(orders, reader.said)
    per_dish = [dish_conditions(order, current) for order in orders]
    _count_shared([conds for conds, _ in per_dish], reader.quantities)
    commands = [c for cmd in reader.commands for c in command_conditions(cmd)]
    conditions = [c for conds, _ in per_dish for c in conds] + commands
    items = [i for _, chosen in per_dish for i in chosen]
    excluded = [i for order in orders for i in order.exclude]
    parts = _said_parts(reader, orders, per_dish)  # the parts this utterance names, as said
    if current is not None and not reader.dishes:
        conditions = [*[c for c in current.commands if c not in conditions], *conditions]
    if current is not None and reader.dishes and _adds_to_goal(reader.words):
        # "also make coffee": the dishes (and commands) already wanted stay, as they were changed.
        conditions, commands = [*current.conditions, *conditions], [*current.commands, *commands]
        items, excluded = [*current.items, *items], [*current.excluded, *excluded]
        orders = [*(DishOrder(name=d) for d in current.dishes if d not in {o.name for o in orders}), *orders]
        if reader.stage > 0 and 0 not in reader.stage_of.values():  # "and then a coffee": after the rest
            before = f"the {' and '.join(current.dishes)}" if current.dishes else f"'{current.words()}'"
            parts = [(before, current.conditions), *parts]
    conditions = list(dict.fromkeys(conditions))
    _one_place_each(conditions, [o.name for o in orders])
    name = " and ".join(o.name for o in orders) or utterance
    return GoalSpec(
        dish=name,
        utterance=utterance,
        items=tuple(dict.fromkeys(items)),
        excluded=tuple(dict.fromkeys(excluded)),
        conditions=tuple(conditions),
        dishes=tuple(o.name for o in orders),
        commands=tuple(dict.fromkeys(commands)),
        quantities=tuple(sorted(reader.quantities.items())),
        order=tuple(parts) if len(parts) > 1 else (),
    )


def _said_parts(
    reader: _Reader, orders: list[DishOrder], per_dish: list[tuple[list[Condition], list[str]]]
) -> list[tuple[str, tuple[Condition, ...]]]:
    """The parts in the order said ("a salad, then a coffee"): (name, conditions) per part
    (named "the salad", or a command by its conditions, "'Bread sliced'"),
    parts joined by "and" together, in the order said. A dish kept from the goal before (a
    goal change) is in none, unless the change says it comes after it ("and then a
    coffee": `_assemble` puts the goal before first)."""
    parts: dict[int, tuple[list[str], list[Condition]]] = {}
    for o, (conds, _) in zip(orders, per_dish, strict=True):
        names, kept = parts.setdefault(reader.stage_of.get(id(o), 0), ([], []))
        names.append(f"the {o.name}")
        kept += conds
    for cmd in reader.commands:
        conds = command_conditions(cmd)
        names, kept = parts.setdefault(reader.stage_of.get(id(cmd), 0), ([], []))
        names.append(f"'{' and '.join(map(str, conds))}'")
        kept += conds
    return [(" and ".join(names), tuple(dict.fromkeys(conds))) for _, (names, conds) in sorted(parts.items())]
