#!/usr/bin/env python3
"""Writes the decomposed-game specs of this folder (issue 25, route A; docs/validation.md,
"Decomposed games"): the reduced aircraft's sub-games (sim/reduced/sub_games.h) on Table 1's
box with Table 2-3's commands and wind, each bracket at three resolutions.

  INNER: the coupling states adversarial (extra disturbances, cooperative 0);
  OUTER: the coupling states cooperative (extra controls, cooperative 1).

A coupling input ranges over the other sub-game's box (Table 1's, unless a band is given):
each INNER keeps its own state in its box, which is what makes the product sound.
Run from anywhere: python3 examples/decomposed/make_specs.py
"""
import json
import os

# Table 1's box, Table 2's commands, Table 3's wind (examples/reduced_aircraft_demo.json).
BOX = {"h": ("m", 9955, 10045), "V_K": ("m/s", 170, 230), "gamma_K": ("deg", -5.2, 5.2),
       "chi_K": ("deg", -1.5, 1.5), "alpha_K": ("deg", -3.9, 14.9), "mu_K": ("deg", -13, 13),
       "delta_T": ("%", 70, 110)}
COMMANDS = {"alpha_K_c": ("deg", -3, 11.5), "mu_K_c": ("deg", -10, 10),
            "delta_T_c": ("%", 80, 100)}
# states, commands, coupling states (the layouts of sim/reduced/sub_games.cc)
GAMES = {
    "longitudinal": (["h", "V_K", "gamma_K", "alpha_K", "delta_T"], ["alpha_K_c", "delta_T_c"],
                     ["mu_K"]),
    "lateral": (["chi_K", "mu_K"], ["mu_K_c"], ["h", "V_K", "gamma_K", "alpha_K", "delta_T"]),
    "fast": (["h", "gamma_K", "alpha_K"], ["alpha_K_c"], ["V_K", "mu_K", "delta_T"]),
    "energy": (["V_K", "delta_T"], ["delta_T_c"], ["h", "gamma_K", "alpha_K", "mu_K"]),
}


def spec(game, algorithm, nodes, coupling_counts, title, command_count=2, wind_count=2,
         box=None, commands=None, delta=None, fixed=None, local=False, coupling_box=None):
    states, own, coupling = GAMES[game]
    box = dict(BOX, **(box or {}))
    commands = dict(COMMANDS, **(commands or {}))
    cooperative = algorithm == "OUTER"

    def candidates(name, unit, lower, upper, count):
        return {"name": name, "unit": unit, "lower": lower, "upper": upper, "count": count}

    axes = [{"name": s, "unit": box[s][0], "lower": box[s][1], "upper": box[s][2], "nodes": n}
            for s, n in zip(states, nodes)]
    controls = [candidates(c, *commands[c], command_count) for c in own]
    ranges = dict(box, **(coupling_box or {}))
    coupled = [candidates(c, *ranges[c], k) for c, k in zip(coupling, coupling_counts)]
    for c in coupled:  # a coupling input held at one value (not a sound band: a diagnosis)
        if c["name"] in (fixed or {}):
            c.update({"values": [fixed[c["name"]]]})
            for key in ("lower", "upper", "count"):
                del c[key]
    wind = [candidates(w, "m/s", -3, 3, wind_count) for w in ("u_W", "v_W", "w_W")]
    solver = {"algorithm": algorithm}
    if delta:
        solver.update({"time_step": "FIXED", "fixed_delta_s": delta})
    if local:  # INNER's node-local windows (docs/solver.md)
        solver["local_bounds"] = True
    return {
        "name": f"{game} sub-game, {'cooperative' if cooperative else 'adversarial'} coupling, "
                f"{algorithm}, {title}",
        "model": "reduced_" + game,
        "parameters": {"cooperative": 1 if cooperative else 0},
        "axes": axes,
        "controls": controls + (coupled if cooperative else []),
        "disturbances": wind + ([] if cooperative else coupled),
        "solver": solver,
    }


# The node counts: the longitudinal budget goes to the slow axes (h, V_K, gamma_K), the lateral
# game is 2-D. Sized for a 2-core machine (the fine longitudinal spec: 1.1e7 nodes).
RESOLUTIONS = {
    "longitudinal": {"coarse": [20, 16, 20, 16, 10], "medium": [26, 21, 26, 21, 13],
                     "fine": [32, 26, 32, 26, 16]},
    "lateral": {"coarse": [100, 100], "medium": [200, 200], "fine": [400, 400]},
}
COUPLING_COUNTS = {"longitudinal": [3], "lateral": [3, 5, 3, 20, 3]}

# Bands around section 6.3's trim (h 9980 m, V_K 186 m/s, alpha_K 2.36 deg, delta_T 84.4 %):
# what a smaller box of the other game would have to guarantee (docs/validation.md).
LATERAL_BAND = {"alpha_K": ("deg", 0, 5), "V_K": ("m/s", 180, 195), "gamma_K": ("deg", -1, 1)}
LATERAL_BAND_RUNS = {"coarse": ([400, 400], 0.02), "medium": ([1200, 200], 0.02),
                     "fine": ([2400, 400], 0.02)}


# Smaller boxes around the trim (sound for INNER: its strategy keeps the state in the smaller box),
# with the commands narrowed to match; the fast and energy games' bands are each other's boxes.
TRIM_BOX = {"h": ("m", 9960, 10000), "V_K": ("m/s", 182, 192), "gamma_K": ("deg", -1, 1),
            "alpha_K": ("deg", 0.5, 4.5), "delta_T": ("%", 75, 100)}
TRIM_ALPHA_C = {"alpha_K_c": ("deg", 0.5, 4.5)}
FAST_NARROW = dict(TRIM_BOX, V_K=("m/s", 185, 187), delta_T=("%", 80, 90))
SPLIT_BAND = {"V_K": ("m/s", 180, 195), "gamma_K": ("deg", -0.5, 0.5),
              "alpha_K": ("deg", 1.5, 3.5)}
TRIM = {"h": 9980, "V_K": 186, "gamma_K": 0, "alpha_K": 2.357, "delta_T": 84.36}
# The lateral game's coupling in a band around the trim, a quarter of the split's widths.
LATERAL_QUARTER = {"alpha_K": ("deg", 1.982, 2.732), "V_K": ("m/s", 184.75, 187.25),
                   "gamma_K": ("deg", -0.125, 0.125), "delta_T": ("%", 80, 90)}
BAND_RUNS = {
    "lateral_inner_trim_coupling.json": dict(
        game="lateral", nodes=[800, 800], coupling_counts=[1, 1, 1, 1, 1], command_count=5,
        wind_count=3, delta=0.05, fixed=TRIM),
    "lateral_inner_quarter_band.json": dict(
        game="lateral", nodes=[1600, 1600], coupling_counts=[2, 3, 3, 3, 2], command_count=5,
        wind_count=3, delta=0.05, box=LATERAL_QUARTER),
    "longitudinal_inner_trim_box.json": dict(
        game="longitudinal", nodes=[26, 41, 21, 11, 11], coupling_counts=[3], command_count=3,
        wind_count=3, box=TRIM_BOX, commands=TRIM_ALPHA_C, delta=0.3),
    "fast_inner_narrow_band.json": dict(
        game="fast", nodes=[41, 101, 41], coupling_counts=[2, 3, 2], command_count=5,
        wind_count=3, box=FAST_NARROW, commands=TRIM_ALPHA_C, delta=0.2),
    "fast_inner_band.json": dict(
        game="fast", nodes=[91, 51, 41], coupling_counts=[3, 3, 3], box=SPLIT_BAND,
        commands={"alpha_K_c": ("deg", 1.5, 3.5)}),
    "energy_inner_band.json": dict(
        game="energy", nodes=[601, 41], coupling_counts=[2, 3, 3, 3], box=SPLIT_BAND),
}


# The demo's node counts (examples/reduced_aircraft_demo.json): a composite's whole-game axes
# only lay out slices, no solve runs on them.
WHOLE_NODES = {"h": 16, "V_K": 16, "gamma_K": 10, "chi_K": 6, "alpha_K": 10, "mu_K": 10,
               "delta_T": 8}


def composite(title, parts):
    """A composite spec (docs/solver.md, "Composite kernels"): the 7-state game on Table 1's box
    with Table 2's commands (beta_K,c held at 0) and Table 3's wind, solved as `parts`."""
    order = ["h", "V_K", "gamma_K", "chi_K", "alpha_K", "mu_K", "delta_T"]
    axes = [{"name": s, "unit": BOX[s][0], "lower": BOX[s][1], "upper": BOX[s][2],
             "nodes": WHOLE_NODES[s]} for s in order]
    controls = [{"name": c, "unit": COMMANDS[c][0], "lower": COMMANDS[c][1],
                 "upper": COMMANDS[c][2], "count": 2} for c in ("alpha_K_c",)]
    controls += [{"name": "beta_K_c", "unit": "deg", "values": [0]}]
    controls += [{"name": c, "unit": COMMANDS[c][0], "lower": COMMANDS[c][1],
                  "upper": COMMANDS[c][2], "count": 2} for c in ("mu_K_c", "delta_T_c")]
    wind = [{"name": w, "unit": "m/s", "lower": -3, "upper": 3, "count": 2}
            for w in ("u_W", "v_W", "w_W")]
    return {"name": title, "model": "reduced_aircraft", "axes": axes, "controls": controls,
            "disturbances": wind, "parts": parts}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = {}
    # The INNER_adv bracket as one composite kernel file: the lateral and the longitudinal
    # INNER at their coarse resolutions (each coupling range is the other game's box).
    out["composite_inner_coarse.json"] = composite(
        "reduced aircraft as lateral x longitudinal sub-games, INNER_adv, coarse",
        [spec("lateral", "INNER", RESOLUTIONS["lateral"]["coarse"], COUPLING_COUNTS["lateral"],
              "coarse"),
         spec("longitudinal", "INNER", RESOLUTIONS["longitudinal"]["coarse"],
              COUPLING_COUNTS["longitudinal"], "coarse")])
    # The same bracket around the trim, with node-local windows: the longitudinal game on the
    # trim box at 0.1 s, the lateral game taking that box as its coupling (docs/validation.md).
    # "demo" is what scripts/demo.sh solves (under a minute), "fine" the measured resolution.
    for level, longitudinal in (("demo", [14, 21, 11, 11, 6]), ("fine", [26, 41, 21, 11, 11])):
        out[f"composite_inner_trim_{level}.json"] = composite(
            f"reduced aircraft as lateral x longitudinal sub-games on the trim box, INNER_adv, "
            f"node-local windows, {level}",
            [spec("lateral", "INNER", [400, 400] if level == "demo" else [800, 800],
                  [2, 3, 3, 3, 2], "coupling = the longitudinal trim box", command_count=5,
                  wind_count=3, coupling_box=TRIM_BOX, delta=0.05, local=True),
             spec("longitudinal", "INNER", longitudinal, [3], "trim box", command_count=3,
                  wind_count=3, box=TRIM_BOX, commands=TRIM_ALPHA_C, delta=0.1, local=True)])
    for game, resolutions in RESOLUTIONS.items():
        for level, nodes in resolutions.items():
            for algorithm in ("INNER", "OUTER"):
                out[f"{game}_{algorithm.lower()}_{level}.json"] = spec(
                    game, algorithm, nodes, COUPLING_COUNTS[game], level)
    for level, (nodes, delta) in LATERAL_BAND_RUNS.items():
        out[f"lateral_inner_band_{level}.json"] = spec(
            "lateral", "INNER", nodes, [2, 5, 3, 11, 3], f"trim bands, {level}", command_count=5,
            wind_count=3, box=LATERAL_BAND, delta=delta)
    for name, kwargs in BAND_RUNS.items():
        out[name] = spec(algorithm="INNER", title="bands around the trim", **kwargs)
    for name, s in out.items():
        with open(os.path.join(here, name), "w") as f:
            json.dump(s, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
