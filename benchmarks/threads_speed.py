"""`houseditto run` on the demo apartment with one thread and with several, one run after the other in
one script, and the outputs checked equal.

    python benchmarks/threads_speed.py --out results/speed/threads.json
    python benchmarks/threads_speed.py --previous /path/to/old/checkout/src --out results/speed/threads.json

Each configuration is a fresh ``houseditto run`` process (``--threads N``; ``--previous``: the same
command with the package imported from another checkout's ``src`` — e.g. a ``git worktree`` of an
earlier commit — on that code's own thread setting); its wall time is measured around the process.
Every run's ``articulation.json`` (its ``source`` path and timings aside: each run writes its own
scene folder) and ``segments.npz`` are compared with those of the shipped code's first run (the
previous code's may differ: it may run another loop, or write other stats), and their ``parts``
alone (joints, ranges, segments' sizes, interactions). Writes the JSON and a markdown table beside it
(``.md``). Run it on an otherwise idle machine: seconds across runs compare only so.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from houseditto.eval.provenance import git_commit
from houseditto.io_utils import atomic_write_json, atomic_write_text


def _run(out: Path, threads: int | None, pythonpath: str | None) -> float:
    """Seconds of one ``houseditto run`` process writing ``out``."""
    cmd = [sys.executable, "-m", "houseditto.cli", "--quiet", "run", "--out", str(out)]
    cmd += [] if threads is None else ["--threads", str(threads)]
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def _outputs(folder: Path) -> tuple[dict, dict]:
    doc = json.loads((folder / "articulation.json").read_text())
    doc.pop("source", None)
    doc.get("stats", {}).pop("timings_s", None)
    with np.load(folder / "segments.npz") as z:
        return doc, {k: z[k] for k in z.files}


def _same(a: tuple[dict, dict], b: tuple[dict, dict]) -> bool:
    return a[0] == b[0] and a[1].keys() == b[1].keys() and all(np.array_equal(a[1][k], b[1][k]) for k in a[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/speed/threads.json")
    ap.add_argument("--threads", default="1,2", help="thread counts to run, comma-separated (default 1,2)")
    ap.add_argument("--previous", default=None, help="another checkout's src folder, run first as the baseline")
    args = ap.parse_args(argv)
    configs = [("previous code", None, args.previous)] if args.previous else []
    configs += [(f"{n} thread(s)", int(n), None) for n in args.threads.split(",")]
    rows, outputs = [], []
    with tempfile.TemporaryDirectory(prefix="hd_threads_") as tmp:
        for i, (name, threads, path) in enumerate(configs):
            folder = Path(tmp) / f"run{i}"
            seconds = _run(folder, threads, path)
            outputs.append(_outputs(folder))
            rows.append({"run": name, "threads": threads, "pythonpath": path, "seconds": round(seconds, 1)})
            print(f"{name}: {seconds:.1f} s")
    reference = outputs[1 if args.previous else 0]  # the shipped code's first run
    for r, o in zip(rows, outputs):
        r["same_outputs_as_shipped_first"] = _same(reference, o)
        r["same_parts_as_shipped_first"] = reference[0]["parts"] == o[0]["parts"]
    base = rows[0]["seconds"]
    for r in rows:
        r["speedup_vs_first"] = round(base / r["seconds"], 2)
    meta = {"commit": git_commit(), "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
            "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "command": " ".join(sys.argv)}
    out = Path(args.out)
    atomic_write_json(out, {"meta": meta, "rows": rows})
    title = f"`houseditto run` on the demo apartment by thread count (commit {meta['commit'][:10]}, {meta['machine']})"
    lines = [f"# {title}",
             "", f"Command: `{meta['command']}`; one run after the other, {meta['date']}.", "",
             "| run | seconds | speed-up against the first | outputs equal to the shipped code's first run | "
             "parts (joints, ranges, interactions) equal to its |", "|---|---|---|---|---|"]
    lines += [f"| {r['run']} | {r['seconds']:.1f} | {r['speedup_vs_first']:.2f}× | "
              f"{r['same_outputs_as_shipped_first']} | {r['same_parts_as_shipped_first']} |" for r in rows]
    atomic_write_text(out.with_suffix(".md"), "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
