"""The four-body model with the field's identified aerodynamics (issue 25): the optima at
Okurayama's real in-run speeds beside the field's lengths, their sensitivities beside the
published ones, and the held-out K120 rounds of January 2014.

Each optimum is solved by jobs.optimise as a coach's request is (101 nodes, the job's own
start: the shipped default optimum continued along the request's parameters, the
aerodynamic scale among them), once, and cached in /tmp/skijump_field_aero/<name> (delete
a folder to solve it again; a clean cache takes 20-40 min on 2 cores).  The sensitivities
are the barrier-KKT derivatives of studies/sensitivity.py at the 91 km/h optima.

Prints the tables of docs/field_aero.md (markdown) and draws docs/figures/field_aero/.
Run: python scripts/field_aero.py [--only calm|holdout|wind]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skijump_pin import builder, jobs  # noqa: E402
from skijump_pin.outputs.results import Result  # noqa: E402
from skijump_pin.physics.aero_params import AERO_SCALES, DEFAULT_AERODYNAMICS  # noqa: E402
from skijump_pin.physics.hill import get_hill  # noqa: E402
from skijump_pin.request import Takeoff, Wind  # noqa: E402
from skijump_pin.studies import field_data as fd  # noqa: E402
from skijump_pin.studies import field_wind as fw  # noqa: E402
from skijump_pin.studies.sensitivity import result_sensitivities  # noqa: E402

FIG = ROOT / "docs" / "figures" / "field_aero"
VALIDATION = ROOT / "docs" / "validation.md"
BLOCK = ("<!-- the model beside the field: written by scripts/field_aero.py -->",
         "<!-- end of the model beside the field -->")
CACHE = Path("/tmp/skijump_field_aero")
SPEEDS_KMH = (89.0, 91.0, 93.0)
PUSH = 2.5  # the request's default take-off (request.Takeoff)
SETS = tuple(AERO_SCALES)
DEFAULT = DEFAULT_AERODYNAMICS  # the set the table measures
SENS = ("body_mass", "equipment_mass", "takeoff_speed", "wind_u", "wind_w", "rho")
# The field on the same hill (docs/fis_norm.md, docs/field_scale.md): 27 Jan 2019, K123, about 89-91 km/h.
FIELD_MEAN_2019 = 120.3
FIELD_WINNERS_2019 = (128.5, 139.5)


def slope_at_k(hill: str) -> float:
    """The profile's slope at K [rad] (hill.py), the direction of the wind "along the slope"."""
    return math.radians(get_hill(hill).data.resolved().beta_K_deg)


def request_of(aero: str, speed_kmh: float, hill: str = "okurayama", head_wind_slope: float = 0.0,
               head_wind_horizontal: float = 0.0):
    """The default athlete's take-off request; head_wind_slope blows up the slope at K
    (u and w from it), head_wind_horizontal along -x (the FIS value used as horizontal)."""
    b = slope_at_k(hill)
    u = -head_wind_slope * math.cos(b) - head_wind_horizontal
    w = head_wind_slope * math.sin(b)
    return builder.default_request(hill=hill, wind=Wind(u, w), aerodynamics=aero,
                                   takeoff=Takeoff(speed_kmh=speed_kmh, perpendicular_m_s=PUSH))


def cached_optimum(name: str, request, cache: Path = CACHE, **optimise_kw) -> tuple:
    """(Result, solve seconds): jobs.optimise(request, **optimise_kw), cached in cache / name."""
    folder = cache / name
    if (folder / "summary.json").exists():
        r = Result.load(folder)
        return r, float((folder / "seconds.txt").read_text()) if (folder / "seconds.txt").exists() else math.nan
    t0 = time.perf_counter()
    r = jobs.optimise(request, print_level=0, **optimise_kw)
    dt = time.perf_counter() - t0
    r.save(folder)
    (folder / "seconds.txt").write_text(f"{dt:.1f}\n")
    print(f"  solved {name}: {r.jump_length:.2f} m, {r.solver.get('status')}, {dt:.0f} s", file=sys.stderr)
    return Result.load(folder), dt


# The notes written by hand below the table (what the table's fails hang on), kept as they
# are when scripts/validation.py writes the page again.
NOTES = ("<!-- notes on the table: written by hand, kept by scripts/validation.py -->",
         "<!-- end of the notes on the table -->")


def field_block(text: str, block: tuple = BLOCK) -> str:
    """The marked block of a validation page's text (BLOCK or NOTES), with its markers, or ""."""
    i, j = text.find(block[0]), text.find(block[1])
    return text[i:j + len(block[1])] + "\n" if 0 <= i < j else ""


def write_field_block(table: str) -> None:
    """Put the table between the markers at the top of docs/validation.md (after its title)."""
    text = VALIDATION.read_text()
    block = f"{BLOCK[0]}\n{table.strip()}\n{BLOCK[1]}\n"
    old = field_block(text)
    if old:
        text = text.replace(old, block)
    else:
        head, _, rest = text.partition("\n")
        text = f"{head}\n\n{block}{rest}"
    VALIDATION.write_text(text)


def md_table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def iterations(r: Result) -> int:
    """IPOPT iterations of the whole job (every solve of its start path; bench_requests counts so)."""
    return r.job_iterations()


def calm_runs() -> dict:
    return {(aero, v): cached_optimum(f"{aero}_{v:g}", request_of(aero, v)) for aero in SETS for v in SPEEDS_KMH}


def print_calm(runs: dict) -> None:
    print("## The optima at Okurayama's in-run speeds (calm, K123)\n")
    rows = []
    for (aero, v), (r, dt) in runs.items():
        rows.append((aero, f"{v:g}", f"{r.jump_length:.1f}", f"{r.landing_angle_deg:.1f}", f"{r.flight_time:.2f}",
                     r.solver.get("status"), iterations(r), f"{dt:.0f}"))
    print(md_table(("aerodynamics", "in-run km/h", "length m", "landing angle to the slope deg", "flight time s",
                    "status", "IPOPT iterations (job)", "job s"), rows))
    for aero in SETS:
        L = [runs[(aero, v)][0].jump_length for v in SPEEDS_KMH]
        slope = np.polyfit(SPEEDS_KMH, L, 1)[0]
        print(f"\n- {aero}: length against in-run speed, least squares over {', '.join(f'{v:g}' for v in SPEEDS_KMH)}"
              f" km/h: {slope:.2f} m per km/h")
    print(f"- the field on K123 (27 Jan 2019, about 89-91 km/h): mean {FIELD_MEAN_2019} m, winners "
          f"{FIELD_WINNERS_2019[0]}-{FIELD_WINNERS_2019[1]} m\n")


def print_sensitivities(runs: dict) -> dict:
    print("## Sensitivities at 91 km/h (barrier-KKT derivatives of the re-optimised length)\n")
    rows, out = [], {}
    b = slope_at_k("okurayama")
    for aero in SETS:
        r, _ = runs[(aero, 91.0)]
        s = result_sensitivities(request_of(aero, 91.0), r, names=SENS)
        if not s.get("available"):
            print(f"- {aero}: not available ({s.get('reason')})")
            continue
        d = {n: s["parameters"][n]["derivatives"]["length"]["value"] for n in SENS}
        d["head_wind_slope"] = -math.cos(b) * d["wind_u"] + math.sin(b) * d["wind_w"]
        d["equipment_over_body"] = d["equipment_mass"] / d["body_mass"]
        out[aero] = d
        rows.append((aero, f"{d['takeoff_speed']:+.2f}", f"{d['body_mass']:+.2f}", f"{d['equipment_mass']:+.2f}",
                     f"{d['equipment_over_body']:.1f}", f"{d['head_wind_slope']:+.2f}", f"{d['wind_u']:+.2f}",
                     f"{d['rho']:+.0f}"))
    print(md_table(("aerodynamics", "in-run speed m per km/h", "body mass m/kg", "equipment m/kg",
                    "equipment / body", "head wind along the slope m per m/s", "wind_u (> 0 tail) m per m/s",
                    "air density m per kg/m^3"), rows))
    print()
    return out


def wind_runs() -> dict:
    return {(aero, hw): cached_optimum(f"{aero}_91_slopewind{hw:+g}", request_of(aero, 91.0, head_wind_slope=hw))
            for aero in (DEFAULT,) for hw in (-1.0, 1.0)}


def print_wind(calm: dict, wind: dict) -> None:
    print("## 1 m/s of wind along the slope at 91 km/h (re-solves)\n")
    rows = []
    for (aero, hw), (r, dt) in wind.items():
        base = calm[(aero, 91.0)][0].jump_length
        rows.append((aero, "head" if hw > 0 else "tail", f"{r.jump_length:.1f}", f"{r.jump_length - base:+.1f}",
                     f"{r.landing_angle_deg:.1f}", r.solver.get("status"), iterations(r)))
    print(md_table(("aerodynamics", "1 m/s", "length m", "change m", "landing angle deg", "status", "iterations"),
                   rows))
    print()


def holdout_rounds() -> list:
    """The held-out Okurayama K120 rounds (25-26 Jan 2014): the top 3's mean speed, wind and
    distance per round (field_data, the cases the scale never saw)."""
    jumps = fd.holdout_set(fd.load())
    out = []
    for key in sorted({(j.date, j.round) for j in jumps}):
        rnd = [j for j in jumps if (j.date, j.round) == key]
        top = fd.best_jumps(rnd, 3)
        out.append({"date": key[0], "round": key[1], "speed": float(np.mean([j.speed_kmh for j in top])),
                    "wind": float(np.mean([j.wind_m_s for j in top])),
                    "distance": float(np.mean([j.distance_m for j in top])),
                    "field_mean": float(np.mean([j.distance_m for j in rnd])), "n": len(rnd)})
    return out


def holdout_runs(rounds: list) -> dict:
    out = {}
    for k, rd in enumerate(rounds):
        req = request_of(DEFAULT, round(rd["speed"], 1), hill="okurayama_k120",
                         head_wind_horizontal=round(rd["wind"], 2))
        out[k] = cached_optimum(f"holdout_{rd['date']}_{rd['round']}", req)
    return out


def print_holdout(rounds: list, runs: dict) -> None:
    print("## Held out: Okurayama K120, January 2014 (the rounds' top-3 mean speed and wind)\n")
    rows = []
    for k, rd in enumerate(rounds):
        r, dt = runs[k]
        rows.append((rd["date"], rd["round"], f"{rd['speed']:.1f}", f"{rd['wind']:+.2f}", f"{rd['distance']:.1f}",
                     f"{rd['field_mean']:.1f}", f"{r.jump_length:.1f}", f"{r.jump_length - rd['distance']:+.1f}",
                     r.solver.get("status"), iterations(r)))
    print(md_table(("date", "round", "speed km/h", "head wind m/s", "top 3 mean m", "round mean m",
                    f"four-body {DEFAULT} m", "model - top 3 m", "status", "iterations"), rows))
    print()


# The FIS wind compensation the 2013/14 file's points imply, median metres per m/s over its
# identification set (docs/field_scale.md): a rule of the competitions, not a measurement.
FIS_WIND_M_PER_M_S = {"head": 5.6, "tail": 6.7}


GRID_MEDIAN_MAX = 300  # issue 25, item 6: every row converges, the median at most 300 IPOPT iterations


def grid_row(rows: list) -> tuple:
    """The table's grid row from benchmarks/bench_requests.py's JSON rows."""
    ok = [r for r in rows if r["converged"]]
    it = float(np.median([r["iterations"] for r in rows]))
    wall = [r["wall_s"] for r in rows]
    text = (f"{len(ok)} of {len(rows)} converge, IPOPT iterations median {it:.0f} (max "
            f"{max(r['iterations'] for r in rows)}), wall median {np.median(wall):.0f} s (max {max(wall):.0f} s); "
            "benchmarks/bench_requests.py, docs/benchmarks.md")
    good = len(ok) == len(rows) and it <= GRID_MEDIAN_MAX
    return ("every request of the benchmark grid converges", text, "the issue's goal",
            f"100 %, median at most {GRID_MEDIAN_MAX} iterations", "pass" if good else "fail")


def field_table(calm: dict, sens: dict, wind: dict, rounds: list, held: dict, grid: list = ()) -> str:
    """The table "the model beside the field" (issue 25, item 7): each goal, the model's
    value (the field set, the request's default), the source's value and range, pass or fail."""
    L = {v: calm[(DEFAULT, v)][0] for v in SPEEDS_KMH}
    ok = {v: L[v].solver.get("success") for v in SPEEDS_KMH}

    def length(v):
        return f"{L[v].jump_length:.1f} m" if ok[v] else f"not converged ({L[v].solver.get('status')})"

    rows = [("at 91 km/h, calm: the length", length(91.0),
             f"the field's mean {FIELD_MEAN_2019} m; winners {FIELD_WINNERS_2019[0]}-{FIELD_WINNERS_2019[1]} m "
             "(K123, 27 Jan 2019, about 89-91 km/h)", f"at least {FIELD_MEAN_2019} m",
             "pass" if ok[91.0] and L[91.0].jump_length >= FIELD_MEAN_2019 else "fail")]
    for v in (89.0, 93.0):
        rows.append((f"at {v:g} km/h, calm", length(v), "the same field (its speeds 89-91 km/h)", "reported", "-"))
    conv = [v for v in SPEEDS_KMH if ok[v]]
    if len(conv) >= 2:
        slope = np.polyfit(conv, [L[v].jump_length for v in conv], 1)[0]
        rows.append((f"length per km/h of in-run speed ({', '.join(f'{v:g}' for v in conv)} km/h)",
                     f"{slope:.2f} m", "6.5 +- 2 m per km/h near K (docs/field_aero.md, the references)", "4.5..8.5",
                     "pass" if 4.5 <= slope <= 8.5 else "fail"))
    d = sens.get(DEFAULT)
    if d:
        rows.append(("d length / d in-run speed at 91 km/h", f"{d['takeoff_speed']:+.2f} m per km/h",
                     "6.5 +- 2 m per km/h", "4.5..8.5", "pass" if 4.5 <= d["takeoff_speed"] <= 8.5 else "fail"))
        rows.append(("body mass", f"{d['body_mass']:+.2f} m/kg", "-1.7 +- 0.7 m/kg (docs/field_aero.md, the references)",
                     "-2.4..-1.0", "pass" if -2.4 <= d["body_mass"] <= -1.0 else "fail"))
        ratio = d["equipment_mass"] / d["body_mass"] if d["body_mass"] else math.inf
        # The decomposition is scripts/attribution.py's (docs/attribution.md, "At the 0.5.0 default").
        within = 0 <= ratio <= 2 and d["equipment_mass"] < 0
        rows.append(("equipment mass against body mass, per kg", f"{d['equipment_mass']:+.2f} m/kg ({ratio:.1f}x); "
                     "3.04 m of it the CoM's 9.7 mm shift towards the skis against the centres of pressure, "
                     "without which 1.6x (docs/attribution.md)", "no source; at most twice the body's, or the "
                     "physics of why shown with data (the issue)", "0..2x", "pass" if within else
                     "over 2x; the why shown"))
        rows.append(("air density -5 %", f"{-0.05 * 1.247 * d['rho']:+.1f} m", "-6 m in the norm model "
                     "(the team's notes; secondary)", "reported", "-"))
    spread = fw.field_reference(fd.load())  # the field's own wind effect (docs/field_wind.md)
    lo, hi = spread.interval
    for (aero, hw), (r, _) in sorted(wind.items()):
        base = L[91.0].jump_length
        kind = "head" if hw > 0 else "tail"
        ch = r.jump_length - base
        good = r.solver.get("success") and ok[91.0] and lo <= abs(ch) <= hi
        rows.append((f"1 m/s {kind} wind along the slope at 91 km/h", f"{ch:+.1f} m" if r.solver.get("success")
                     else f"not converged ({r.solver.get('status')})",
                     f"the field's {spread.mean:.1f} +- {spread.se:.1f} m per m/s of measured wind, within rounds and "
                     f"jumpers on {spread.hills} large hills, Okurayama held out (docs/field_wind.md); the FIS "
                     f"compensation {FIS_WIND_M_PER_M_S[kind]} m", f"{lo:.1f}..{hi:.1f} m (another hill, 95 %)",
                     "pass" if good else "fail"))
    rows.append(("landing angle to the slope at 91 km/h", f"{L[91.0].landing_angle_deg:.1f} deg",
                 "5.2 deg the paper's set; no measured touchdown angle in the repo's sources", "reported", "-"))
    # Measured by benchmarks/bench_capacity.py (docs/capacity.md, "On the field's set"), not here.
    rows.append(("the law's joint torques within the muscles' capacity", "yes: at the 91 km/h optimum the least "
                 "margins are 7.8 N m (shoulder), 9.7 N m (V), 24.8 N m (body-ski); `--capacity` leaves it as it is "
                 "(128.36 m both; docs/capacity.md, 0.5.0)", "the issue's goal", "bounded or paid", "pass"))
    if held:
        res = [held[k][0].jump_length - rd["distance"] for k, rd in enumerate(rounds)]
        mean_res = [held[k][0].jump_length - rd["field_mean"] for k, rd in enumerate(rounds)]
        rows.append(("held out: Okurayama K120, Jan 2014, 4 rounds", f"{np.mean(res):+.1f} m against the rounds' "
                     f"top 3 (RMS {np.sqrt(np.mean(np.square(res))):.1f}); {np.mean(mean_res):+.1f} m against their "
                     "means", "the rounds' measured lengths (docs/field_data.md)", "reported", "-"))
    if grid:
        rows.append(grid_row(grid))
    return md_table(("goal", f"the model ({DEFAULT}, the default)", "source", "range", "verdict"), rows)


def figure(calm: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for aero, style in zip(SETS, ("o--", "s:", "D-")):
        ax.plot(SPEEDS_KMH, [calm[(aero, v)][0].jump_length for v in SPEEDS_KMH], style,
                label=f"four-body optimum, {aero}")
    ax.axhspan(*FIELD_WINNERS_2019, color="tab:green", alpha=0.15, label="2019 winners (K123)")
    ax.axhline(FIELD_MEAN_2019, color="tab:green", label="2019 field mean (89-91 km/h)")
    k = get_hill("okurayama").data.K
    ax.axhline(k, color="grey", lw=0.8, ls=":", label=f"K {k:g} m")
    ax.set_xlabel("in-run speed at the table edge [km/h]")
    ax.set_ylabel("jump length [m]")
    ax.set_title("Okurayama K123, calm, 70 kg + 7.4 kg, from the table edge")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path / "lengths.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", choices=("calm", "holdout", "wind"), default=None)
    ap.add_argument("--grid", nargs="*", default=[], help="bench_requests.py --json files: the grid's rows for the "
                                                         "validation table (their union)")
    a = ap.parse_args(argv)
    calm = sens = wind = held = rounds = None
    if a.only in (None, "calm", "wind"):
        calm = calm_runs()
        print_calm(calm)
        figure(calm, FIG)
        if a.only in (None, "calm"):
            sens = print_sensitivities(calm)
        if a.only in (None, "wind"):
            wind = wind_runs()
            print_wind(calm, wind)
    if a.only in (None, "holdout"):
        rounds = holdout_rounds()
        held = holdout_runs(rounds)
        print_holdout(rounds, held)
    if a.only is None:
        grid = [row for f in a.grid for row in json.loads(Path(f).read_text())]
        table = field_table(calm, sens, wind, rounds, held, grid)
        print("## The model beside the field\n")
        print(table)
        write_field_block(f"## The model beside the field (the request's default set, `{DEFAULT}`)\n\n"
                          "Generated by `scripts/field_aero.py` (docs/field_aero.md has every table behind it).\n\n"
                          + table + "\n\n![lengths](figures/field_aero/lengths.png)\n")


if __name__ == "__main__":
    main()
