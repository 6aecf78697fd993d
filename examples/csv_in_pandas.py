"""Read a plan's CSV with pandas: per segment its kind, duration and fastest joint, and the
contact coordinates of one finger over time.

    hyperjump plan problems/baton.yaml --out baton.csv
    python examples/csv_in_pandas.py baton.csv

The columns are described in the README (one row per sample, SI units, every value finite).
"""

import sys

import pandas as pd


def main(path: str) -> int:
    frame = pd.read_csv(path)
    rates = frame.filter(like="thetadot_")
    frame["fastest_joint"] = rates.abs().idxmax(axis=1).str.removeprefix("thetadot_")
    frame["fastest_rate"] = rates.abs().max(axis=1)
    segments = frame.groupby("segment").agg(
        kind=("kind", "first"),
        start_s=("t", "min"),
        end_s=("t", "max"),
        fastest_rate=("fastest_rate", "max"),
    )
    segments["duration_s"] = segments["end_s"] - segments["start_s"]
    print(segments[["kind", "duration_s", "fastest_rate"]].to_string())
    finger = frame.filter(like="contact_").columns[0].removeprefix("contact_")
    columns = ["t", f"contact_{finger}", f"uo1_{finger}", f"uo2_{finger}", f"psi_{finger}"]
    print(frame[columns].iloc[:: max(1, len(frame) // 8)].to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
