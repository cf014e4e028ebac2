"""``results/speed/speed.md``: every speed record of the repository in one report, the issue's targets first.

    python benchmarks/speed_report.py --out results/speed      # (also the last step of benchmarks/speed.py)

Nothing is timed here: the report is rebuilt from the records each benchmark wrote, and says which
command and commit each came from — ``stages.json`` (``houseditto bench``), ``pointnet.json``
(``benchmarks/pointnet_speed.py``), ``eval/eval_stages.json`` (``benchmarks/eval_speed.py``),
``geometry.json`` and ``geometry_noisy.json`` (``benchmarks/geometry_speed.py``),
``scaling/scaling.json`` (``benchmarks/scaling.py``), ``threads.json`` (``benchmarks/threads_speed.py``),
``eval_release/eval_against.json`` and its per-scene results (``benchmarks/eval_against.py``)
— and from the per-scene files of the evaluations (``results/test/benchmark_scenes``,
``results/val/benchmark_scenes``: the seconds each scene's evaluation took). A record that is missing
is reported missing.

*One observed interaction* is what a try or a refinement round costs when it moves a part: two
observations, the pull and the estimate, each at its mean per call in the demo's stage table; its
*renders and physics* are the two observations' renders and the pull. Where views are rendered side
by side (``renders side by side``: this process's renders and the helpers' at once), a render's
time is that row's wall time: the renders nested under it are this process's share. A split's *wall time over W
workers* is its scenes' evaluation seconds over W — the wall time of ``houseditto eval --workers W``
when every worker stays busy (a lower bound: the last scene can leave a worker idle).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from houseditto.io_utils import atomic_write_text
from houseditto.speed import markdown

sys.path.insert(0, str(Path(__file__).parent))
from eval_speed import split_seconds

DEMO_SECONDS = 60.0
"""The issue's target for ``houseditto run`` on the demo apartment (s, 2 cores)."""
INTERACTION_SECONDS = 0.7
"""The issue's target for one observed interaction (s) ..."""
INTERACTION_RATIO = 1.5
"""... and for it against its renders and physics (×)."""
POINTNET_RATIO = 3.0
"""The issue's target for our PointNet++ against the straightforward one, inference and training (×) ..."""
POINTNET_POINTS = (4096, 8192)
"""... at these point counts."""
TEST_MINUTES = 15.0
"""The issue's target for ``houseditto eval --split test`` (min, 2 cores)."""
WORKERS = 2
"""The workers a split's cost is divided over (the 2-core machine's ``--workers``)."""


def _load(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.exists() else None


def _row(rows: list[dict], stage: str) -> dict | None:
    return next((r for r in rows if r["stage"] == stage), None)


def _met(ok: bool) -> str:
    return "met" if ok else "**not met**"


def _render_seconds(rows: list[dict], under: str = "") -> float:
    """Wall seconds of the renders in ``rows`` whose stage starts with ``under``: every ``renders side
    by side`` row and every ``renders`` row not nested in one (those are its own share)."""
    return sum(r["seconds"] for r in rows if r["stage"].startswith(under)
               and (r["stage"].endswith(" / renders side by side")
                    or (r["stage"].endswith(" / renders") and " / renders side by side / " not in r["stage"])))


def interaction_cost(stages: dict) -> dict | None:
    """One observed interaction of the demo's stage table (module docstring): its seconds, the renders
    and physics in it, and their ratio."""
    rows = stages["rows"]
    est, obs = _row(rows, "run / interaction / estimate"), _row(rows, "run / interaction / observe")
    pull = _row(rows, "run / interaction / pull physics")
    if not (est and obs and pull and _render_seconds(rows, "run / interaction / observe / ")):
        return None
    renders_s = 2 * _render_seconds(rows, "run / interaction / observe / ") / obs["calls"]  # two observations'
    pull_s = pull["ms_per_call"] / 1000
    total = est["ms_per_call"] / 1000 + 2 * obs["ms_per_call"] / 1000 + pull_s
    return {"seconds": total, "estimate_s": est["ms_per_call"] / 1000, "observations_s": 2 * obs["ms_per_call"] / 1000,
            "renders_and_physics_s": renders_s + pull_s, "ratio": total / (renders_s + pull_s)}


def eval_floor(rows: list[dict]) -> dict:
    """Of one scene's evaluation (``eval_stages.json`` rows): the shares of the renders and of the
    estimates (every ``estimate`` row and Table II's classical ``fit``), and what is left without both."""
    total = rows[0]["seconds"]
    renders = _render_seconds(rows)
    estimates = sum(r["seconds"] for r in rows if r["stage"].endswith(" / estimate")
                    or r["stage"].endswith("table II / fit"))
    return {"renders": renders / total, "estimates": estimates / total, "rest": 1 - (renders + estimates) / total}


def targets(test: Path, stages, pointnet, evals) -> list[str]:
    lines = ["## The issue's targets", "", "| target | measured | record | status |", "|---|---|---|---|"]
    if stages:
        run = stages["rows"][0]["seconds"]
        lines.append(f"| `houseditto run`, demo apartment ≤ {DEMO_SECONDS:.0f} s on 2 cores | {run:.1f} s "
                     f"({stages['headline']['parts found']} parts, {stages['stats']['hotspots_tried']} tries) | "
                     f"`stages.json` ({stages.get('commit', '')[:7]}) | {_met(run <= DEMO_SECONDS)} |")
        one = interaction_cost(stages)
        if one:
            lines.append(f"| one observed interaction ≤ {INTERACTION_SECONDS} s | {one['seconds']:.2f} s (estimate "
                         f"{one['estimate_s']:.2f}, two observations {one['observations_s']:.2f}) | `stages.json` | "
                         f"{_met(one['seconds'] <= INTERACTION_SECONDS)} |")
            lines.append(f"| … ≤ {INTERACTION_RATIO}× its renders and physics | {one['ratio']:.1f}× "
                         f"({one['renders_and_physics_s']:.2f} s of renders and pull) | `stages.json` | "
                         f"{_met(one['ratio'] <= INTERACTION_RATIO)} |")
    else:
        lines.append("| `houseditto run`, one observed interaction | no record | `stages.json` missing | — |")
    if pointnet:
        rows = [r for r in pointnet["rows"] if r["points"] in POINTNET_POINTS]
        worst = min((r[k]["ratio"] for r in rows for k in ("inference", "training step")), default=0.0)
        shown = "; ".join(f"{r['points']}: {r['inference']['ratio']:.2f}× / {r['training step']['ratio']:.2f}×"
                          for r in rows)
        lines.append(f"| PointNet++ ≥ {POINTNET_RATIO:.0f}× the straightforward one at "
                     f"{' and '.join(map(str, POINTNET_POINTS))} points, inference / training | {shown} | "
                     f"`pointnet.json` ({(pointnet.get('commit') or '')[:7]}) | "
                     f"{_met(bool(rows) and worst >= POINTNET_RATIO)} |")
    else:
        lines.append("| PointNet++ against the straightforward one | no record | `pointnet.json` missing | — |")
    seconds = split_seconds(test)
    if seconds:
        wall = sum(seconds) / WORKERS / 60
        lines.append(f"| `houseditto eval --split test` ≤ {TEST_MINUTES:.0f} min on 2 cores | {sum(seconds) / 60:.1f} "
                     f"scene-minutes: ≥ {wall:.1f} min over {WORKERS} workers ({len(seconds)} scenes) | `{test}` | "
                     f"{_met(wall <= TEST_MINUTES)} |")
    else:
        lines.append(f"| `houseditto eval --split test` | no record | no per-scene files in `{test}` | — |")
    lines.append("")
    if evals and seconds:
        f = eval_floor(evals["rows"])
        rest = sum(seconds) * f["rest"] / WORKERS / 60
        lines += [f"In one scene's evaluation (`eval/eval_stages.json`, {evals['scene']}, commit "
                  f"{evals['commit'][:7]}) the renders take "
                  f"{100 * f['renders']:.0f}% and the estimates {100 * f['estimates']:.0f}%. Were both free, the "
                  f"rest ({100 * f['rest']:.0f}%: the scan, the maps and the verifier, fusion, the pulls, the "
                  f"loops' own work) would still take the test split about {rest:.1f} min over {WORKERS} workers.", ""]
    return lines


def split_lines(name: str, records: Path) -> list[str]:
    seconds = split_seconds(records)
    if not seconds:
        return [f"- {name}: no per-scene records in `{records}`."]
    return [f"- {name} (`{records}`): {len(seconds)} scenes, {sum(seconds) / 60:.1f} scene-minutes "
            f"(from {min(seconds) / 60:.1f} to {max(seconds) / 60:.1f} per scene), "
            f"{sum(seconds) / WORKERS / 60:.1f} min over {WORKERS} workers if every worker stays busy."]


def _errors(t: dict) -> str:
    return " / ".join(f"{t[f'axis_deg_{k}']:.2f}" for k in ("mean", "p90", "max"))


def _commit(doc: dict) -> str:
    return f"commit {doc['commit'][:7]}" if doc.get("commit") else "commit not recorded: see the file's git history"


def geometry_lines(doc: dict, label: str) -> list[str]:
    lines = [f"{doc['interactions']} val interactions, looks {label} ({_commit(doc)}); axis errors (deg) mean / "
             "90th percentile / max; the recorded cabinet's drawer and two doors (a person's pulls on a noisy "
             "scan).", "",
             "| method | s per estimate (median) | × the shipped one | mobile IoU | prismatic axis | revolute axis | "
             "recorded cabinet |", "|---|---|---|---|---|---|---|"]
    for name, t in doc["methods"].items():
        recorded = ", ".join(f"{e:.2f}" for e in t.get("recorded_axis_deg", [])) or "—"
        lines.append(f"| {name} | {t['seconds_median']:.2f} | {t['speedup']:.2f} | {t['iou']:.3f} | "
                     f"{_errors(t['prismatic'])} | {_errors(t['revolute'])} | {recorded} |")
    return [*lines, ""]


def scaling_lines(doc: dict) -> list[str]:
    lines = [f"{_commit(doc).capitalize()}.", "", "![scaling](scaling/scaling.png)", "",
             "| points per cloud | s per estimate |", "|---|---|"]
    lines += [f"| {r['points']:,} | {r['estimate_s']:.2f} |" for r in doc["points_per_object"]]
    lines += ["", "| scan points | affordance map (s) | NMS + verifier (s) |", "|---|---|---|"]
    lines += [f"| {r['points']:,} | {r['affordance_map_s']:.1f} | {r['hotspots_s']:.1f} |"
              for r in doc["points_per_scene"]]
    lines += ["", "| rooms | movable parts | scan points | scan (s) | map + hotspots (s) |", "|---|---|---|---|---|"]
    lines += [f"| {r['rooms']} | {r['movable_parts']} | {r['scan_points']:,} | {r['scan_s']:.1f} | "
              f"{r['map_and_hotspots_s']:.1f} |" for r in doc["apartment_size"]]
    costs = sorted(doc["interaction_cost"], key=lambda r: r["size_m"])
    if costs:
        mid = costs[len(costs) // 2]
        lines += ["", f"One interaction per part of val apartment 0 ({len(costs)} parts, "
                  f"{costs[0]['size_m']:.2f}–{costs[-1]['size_m']:.2f} m across): from "
                  f"{min(r['total_s'] for r in costs):.2f} to {max(r['total_s'] for r in costs):.2f} s, the "
                  f"middle-sized part ({mid['part']}, {mid['size_m']:.2f} m) {mid['total_s']:.2f} s."]
    return [*lines, ""]


def side_by_side_lines(out: Path) -> list[str]:
    """Every ``side_by_side_*`` folder of demo runs made one after the other: each run's code, seconds and tries."""
    lines = []
    for folder in sorted(out.glob("side_by_side_*")):
        runs = []
        for f in sorted(folder.glob("*_stages.json")):
            doc = json.loads(f.read_text())
            runs.append(f"{f.name.removesuffix('_stages.json')} {doc['rows'][0]['seconds']:.1f} s "
                        f"({doc['stats']['hotspots_tried']} tries)")
        if runs:
            lines.append(f"- `{folder.name}`: " + ", ".join(runs) + ".")
    if not lines:
        return []
    return ["Demo runs one after the other (code, then the run's number; the order of the files is not the "
            "order of the runs):", "", *lines, ""]


def _pair_facts(doc: dict) -> dict:
    """Of one checkout's result in an ``eval_release`` record: seconds, tries over every loop, the
    number of parts ours' loop found (its match's ``found``: their indices), true parts."""
    r = doc["result"]
    return {"seconds": r["seconds"], "tries": sum(loop["tried"] for loop in r["loops"].values()),
            "found": len(r["loops"]["ours"]["match"]["found"]), "parts": len(r["parts"])}


def release_lines(folder: Path) -> list[str]:
    """The table of ``benchmarks/eval_against.py``'s record in ``folder`` (``eval_against.json`` and
    its per-scene results): each scene's evaluation by the other checkout and by this one, side by
    side on the two cores, and their ratio."""
    record = _load(folder / "eval_against.json")
    if not record or not record["rows"]:
        return []
    old, new = record["other"], record["this"]
    lines = [f"## `houseditto eval` against release {old}, side by side (`benchmarks/eval_against.py`)", "",
             f"One scene's evaluation (every baseline, one thread, as a worker of `houseditto eval`) by {old} and "
             f"by {new} at once, one on each core (`{folder}`, from {record['rows'][0].get('started', '?')}). "
             "Tries are every loop's together; found: the parts ours' loop found.", "",
             f"| scene | true parts | {old}: s / tries / found | {new}: s / tries / found | × |",
             "|---|---|---|---|---|"]
    total = {old: 0.0, new: 0.0}
    for row in record["rows"]:
        facts = {name: _pair_facts(json.loads((folder / f"{row['scene']}_{name}.json").read_text()))
                 for name in (old, new)}
        for name in total:
            total[name] += facts[name]["seconds"]
        cells = [f"{f['seconds']:.0f} / {f['tries']} / {f['found']}" for f in (facts[old], facts[new])]
        lines.append(f"| {row['scene']} | {facts[new]['parts']} | {cells[0]} | {cells[1]} | "
                     f"{facts[old]['seconds'] / facts[new]['seconds']:.2f}× |")
    lines += [f"| all | | {total[old]:.0f} s | {total[new]:.0f} s | {total[old] / total[new]:.2f}× |", ""]
    return lines


def report(out: Path, test: Path, val: Path) -> str:
    """The report's markdown (module docstring), from the records in ``out`` and the split folders."""
    stages, pointnet = _load(out / "stages.json"), _load(out / "pointnet.json")
    evals = _load(out / "eval" / "eval_stages.json")
    lines = ["# Speed", "", "Rebuilt by `python benchmarks/speed_report.py --out results/speed`; "
             "`python benchmarks/speed.py --out results/speed` times the demo and the PointNet++ comparison "
             "again first (`--all`: every record below). Wall clock on a shared 2-core machine whose speed "
             "drifts 15–40% between hours: ratios within one record compare, seconds across records do not.", ""]
    lines += targets(test, stages, pointnet, evals)
    lines += ["## `houseditto run` on the demo apartment (`houseditto bench --threads 2`)", ""]
    lines += [markdown(stages["rows"], stages["title"]).rstrip("\n") if stages else "No `stages.json`.", ""]
    lines += side_by_side_lines(out)
    lines += ["## `houseditto eval`", ""]
    if evals:
        lines += [f"One scene, every stage timed (`python benchmarks/eval_speed.py --scene VAL_0 --out "
                  f"results/speed/eval`, commit {evals['commit'][:7]}):", "",
                  markdown(evals["rows"], evals["title"]).rstrip("\n"), ""]
    lines += ["Whole splits, every baseline (`houseditto eval --split S --out results/S --workers 2`):", ""]
    lines += split_lines("sealed test split", test) + split_lines("val split", val) + [""]
    lines += release_lines(out / "eval_release")
    lines += ["## PointNet++: ours against the straightforward implementation (`benchmarks/pointnet_speed.py`)", ""]
    if pointnet:
        lines += [f"Same weights, centroids and inputs, interleaved in one process, 1 thread, batch "
                  f"{pointnet['rows'][0].get('batch', '?')} (commit {(pointnet.get('commit') or 'not recorded')[:7]}).",
                  "", "| points | max abs difference | inference: ours / straightforward (s) | ratio | training "
                  "step: ours / straightforward (s) | ratio |", "|---|---|---|---|---|---|"]
        for r in pointnet["rows"]:
            i, t = r["inference"], r["training step"]
            lines.append(f"| {r['points']} | {r['max_abs_difference']:.1e} | {i['ours_s']:.3f} / "
                         f"{i['straightforward_s']:.3f} | {i['ratio']:.2f}× | {t['ours_s']:.3f} / "
                         f"{t['straightforward_s']:.3f} | {t['ratio']:.2f}× |")
    lines += ["", "## The geometric stage against a plain ICP and cheaper settings "
              "(`benchmarks/geometry_speed.py`)", ""]
    for name, label in (("geometry.json", "exact"), ("geometry_noisy.json", "through the default sensor model")):
        doc = _load(out / name)
        lines += geometry_lines(doc, label) if doc else [f"No `{name}`.", ""]
    lines += ["## Cost against input size (`benchmarks/scaling.py`, one thread)", ""]
    doc = _load(out / "scaling" / "scaling.json")
    lines += scaling_lines(doc) if doc else ["No `scaling/scaling.json`.", ""]
    threads = _load(out / "threads.json")
    if threads:
        lines += ["## Threads (`benchmarks/threads_speed.py`: the demo run, one run after the other)", "",
                  "| run | s | × the first | same outputs as the first shipped run |", "|---|---|---|---|"]
        lines += [f"| {r['run']} | {r['seconds']:.1f} | {r['speedup_vs_first']:.2f} | "
                  f"{r['same_outputs_as_shipped_first']} |" for r in threads["rows"]]
        lines += ["", f"Commit {threads['meta']['commit'][:7]}, {threads['meta']['date']}.", ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def write(out: Path, test: Path, val: Path) -> str:
    text = report(out, test, val)
    atomic_write_text(out / "speed.md", text)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/speed", help="the folder of the speed records")
    ap.add_argument("--test", default="results/test/benchmark_scenes", help="the sealed split's per-scene records")
    ap.add_argument("--val", default="results/val/benchmark_scenes", help="the val split's per-scene records")
    args = ap.parse_args(argv)
    sys.stdout.write(write(Path(args.out), Path(args.test), Path(args.val)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
