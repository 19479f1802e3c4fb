"""Tutorial: a phase diagram on a Dask cluster.

Where does rigid single-layer graphene align, over aspect ratios 5 to 1000 and slip lengths 0.1 to 100
times its half-thickness? A sweep file names the task (the flat body's Bretherton law at each point),
a base scene and the axes; dynplate runs its points on a local Dask cluster of two worker processes
(or on a running scheduler: ``scheduler="tcp://host:8786"``), writes the NetCDF as they finish and
draws the map with the critical slip curve lambda_c(a/b) on top. Writes docs/tutorials/phase_diagram.png
and .json (about a minute on two cores).
"""

import json
from pathlib import Path

import dynplate as dp

OUT = Path(__file__).resolve().parents[1] / "docs" / "tutorials"
SWEEP = Path(__file__).resolve().parent / "sweeps" / "tutorial_phase_diagram.toml"


# --8<-- [start:main]
def main() -> None:
    dp.enable_float64()
    output = Path("outputs/tutorial_phase_diagram.nc")
    output.parent.mkdir(parents=True, exist_ok=True)
    output.unlink(missing_ok=True)
    summary = dp.sweep(SWEEP, output, workers=2)  # a LocalCluster of 2 single-threaded workers
    print(f"{summary.points} points, {summary.computed} computed, {summary.failed} failed")
    atlas = summary.to_dataset()  # xarray: one dimension per axis
    aligned = (atlas.outcome == "aligned").sum("platelet.slip_over_b").values
    for aspect, count in zip(atlas["platelet.aspect_ratio"].values, aligned):
        print(f"a/b = {aspect:7.1f}: {int(count)} of 8 slips align")
    OUT.mkdir(parents=True, exist_ok=True)
    figure = dp.plot_sweep(output, OUT / "phase_diagram.png")
    (OUT / "phase_diagram.json").write_text(
        json.dumps(
            {
                "points": summary.points,
                "failed": summary.failed,
                "aligned_per_aspect_ratio": [int(c) for c in aligned],
                "critical_curve_slip_over_b": figure.critical_curve["platelet.slip_over_b"][::6],
            },
            indent=1,
        )
    )


# --8<-- [end:main]
if __name__ == "__main__":
    main()
