"""One colour per behaviour in every figure: the colour map keyed by behaviour name that all plots use.

The behaviours of the simulated session (``hoapexp.gait.generator.BEHAVIOURS``) have fixed colours; other
names (the labels of a recording of one's own) take the remaining colours in the order given, so every figure
of one run, drawn from the same label names, colours a behaviour alike. An action takes the colour of the
behaviour it was matched to; actions matched to none are grey, in shades that tell them apart.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from matplotlib.colors import to_rgba

#: tab10 and then tab20's light shades, grey left out (grey means "no behaviour")
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf",
           "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94", "#f7b6d2", "#dbdb8d", "#9edae5")
#: the session's behaviours, each its own colour wherever it appears
FIXED = {"walk": PALETTE[0], "turn_right": PALETTE[1], "turn_left": PALETTE[2], "side_step_right": PALETTE[3],
         "side_step_left": PALETTE[4], "kick": PALETTE[5]}
#: a segment or action matched to no behaviour
UNMATCHED = "#cccccc"
#: frames no label covers
UNLABELLED = "#999999"
_GREYS = ("#cccccc", "#8c8c8c", "#b0b0b0", "#6e6e6e", "#dedede", "#505050")


def behaviour_colours(names: Iterable[str]) -> dict[str, tuple]:
    """Behaviour name -> RGBA: the session's behaviours their fixed colours, the others the rest of the
    palette in the order given (names past the palette's end reuse it)."""
    out: dict[str, tuple] = {}
    free = [c for c in PALETTE if c not in FIXED.values()]
    k = 0
    for n in dict.fromkeys(str(x) for x in names):
        if n in FIXED:
            out[n] = to_rgba(FIXED[n])
        else:
            out[n] = to_rgba(free[k % len(free)])
            k += 1
    return out


def action_colours(action_ids: Sequence[int], matched: dict[int, str], names: Iterable[str]
                   ) -> dict[int, tuple]:
    """Action id -> RGBA: the colour of the behaviour it was matched to (``matched``: action id -> behaviour
    name; ``names``: the run's behaviour names, in order), a shade of grey for each action matched to none."""
    colours = behaviour_colours([*names, *matched.values()])
    out, k = {}, 0
    for a in action_ids:
        name = matched.get(int(a))
        if name is not None:
            out[int(a)] = colours[name]
        else:
            out[int(a)] = to_rgba(_GREYS[k % len(_GREYS)])
            k += 1
    return out
