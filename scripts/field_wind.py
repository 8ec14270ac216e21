"""The field's length per m/s of measured wind (studies/field_wind.py; docs/field_wind.md):
the within-round, within-jumper fit on the cleaned 2013/14 World Cup file, pooled over the
large hills, split into head and tail wind, and per hill.  Prints markdown tables.

    .venv/bin/python scripts/field_wind.py
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skijump_pin.studies import field_data as fd  # noqa: E402
from skijump_pin.studies import field_wind as fw  # noqa: E402


def pm(f: fw.WindFit, name: str) -> str:
    return f"{f.coef[name]:+.2f} ± {f.se[name]:.2f}"


def main() -> None:
    jumps = fd.load()
    large = fw.large_hills(jumps)
    print("| jumps | fit | wind (m per m/s) | head | tail | speed (m per km/h) | gate (m per gate) | "
          "sigma (m) | jumps, rounds, jumpers |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, js in (("large hills (K116-130)", large), ("all, with Kulm", jumps)):
        for fe, kw in (("round", dict(jumper_effects=False)), ("round + jumper", {})):
            f, s = fw.wind_fit(js, **kw), fw.wind_fit(js, split=True, **kw)
            print(f"| {label} | {fe} | {pm(f, 'wind')} | {pm(s, 'head')} | {pm(s, 'tail')} | {pm(f, 'speed')} | "
                  f"{pm(f, 'gate')} | {f.sigma_m:.2f} | {f.jumps}, {f.rounds}, {f.jumpers} |")
    print("\nPer hill (round effects only: too few jumps per jumper on one hill):\n")
    print("| hill | wind (m per m/s) | jumps | rounds |")
    print("|---|---|---|---|")
    for hill, f in fw.by_group(jumps, lambda j: j.hill, jumper_effects=False).items():
        print(f"| {hill} | {pm(f, 'wind')} | {f.jumps} | {f.rounds} |")
    for label, held_out in (("the large hills", ()), ("the large hills but Okurayama", (fd.HOLDOUT_HILL,))):
        h = fw.field_reference(jumps, held_out)
        print(f"\n- {label} ({h.hills}): random-effects mean {h.mean:.2f} ± {h.se:.2f} m per m/s, between hills "
              f"tau {h.tau:.2f}; 95 % prediction interval for another hill {h.interval[0]:.1f}..{h.interval[1]:.1f}")


if __name__ == "__main__":
    main()
