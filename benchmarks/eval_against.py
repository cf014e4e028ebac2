"""One scene's evaluation by two checkouts side by side, one on each core: what an older release costs.

    python benchmarks/eval_against.py --other-src /path/to/release/src --other-name c53bf7e \
        --scene /path/to/val_3 --scene /path/to/val_0 --out results/speed/eval_release

For each scene, this checkout and the other (its ``src`` folder put first on ``PYTHONPATH``) each
evaluate it as one worker of ``houseditto eval`` does (:func:`~houseditto.eval.benchmark.
evaluate_scene`, default :class:`~houseditto.eval.benchmark.BenchmarkConfig`, one thread), in two
processes started together. Whichever ends first is started again, and again, until the other ends
(the repeat still running then is stopped): so each first run had the other core busy throughout,
as a worker of ``houseditto eval --workers 2`` does, and both met the same machine at the same hour
(its speed drifts 15–40% between hours, so only such pairs compare). Writes, per scene and checkout,
the first run's result ``OUT/<scene>_<name>.json`` (its commit, and the result as ``evaluate_scene``
returns it: ``seconds``, tries and matches per loop; this checkout's name is its short commit) and
``OUT/eval_against.json`` (the two names; per scene each checkout's seconds, its repeats' seconds,
its commit), from which ``benchmarks/speed_report.py`` builds its table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from houseditto.eval.provenance import git_commit
from houseditto.io_utils import atomic_write_json

CHILD = """
import json, subprocess, sys
from pathlib import Path
import houseditto
import houseditto.eval.benchmark as bm
from houseditto.threads import limit_threads
limit_threads(1)
result = bm.evaluate_scene(sys.argv[1], bm.BenchmarkConfig())
src = Path(houseditto.__file__).parent
sha = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=src).stdout.strip()
Path(sys.argv[2]).write_text(json.dumps({"commit": sha, "result": result}))
"""
"""The child: one scene evaluated by whichever ``houseditto`` ``PYTHONPATH`` finds first (the same code
path in every release since the benchmark's splits: ``evaluate_scene`` and ``limit_threads``)."""

POLL_S = 1.0
"""How often the parent looks whether a child has ended (s)."""


def _start(src: Path, scene: Path, out: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)}
    return subprocess.Popen([sys.executable, "-c", CHILD, str(scene), str(out)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _finished(p: subprocess.Popen, out: Path, what: str) -> dict:
    err = p.stderr.read() if p.stderr else ""
    if p.returncode != 0 or not out.exists():
        last = (err.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"eval_against: {what} failed (exit {p.returncode}): {last}")
    return json.loads(out.read_text())


def pair(scene: Path, sources: dict[str, Path], out_dir: Path) -> dict:
    """``scene`` evaluated by every checkout of ``sources`` (name → its ``src``) at once (module
    docstring): per name its first run's seconds and commit, and the seconds of its repeats."""
    tmp = out_dir / ".runs"
    tmp.mkdir(parents=True, exist_ok=True)
    firsts = {name: tmp / f"{scene.name}_{name}_0.json" for name in sources}
    running = {name: (_start(src, scene, firsts[name]), firsts[name], 0) for name, src in sources.items()}
    done: dict[str, dict] = {}
    repeats: dict[str, list[float]] = {name: [] for name in sources}
    try:
        while len(done) < len(sources):
            time.sleep(POLL_S)
            for name, (p, path, k) in list(running.items()):
                if p.poll() is None:
                    continue
                doc = _finished(p, path, f"{name} on {scene}")
                if k == 0:
                    done[name] = doc
                else:
                    repeats[name].append(doc["result"]["seconds"])
                del running[name]
                if len(done) < len(sources):  # keep this core busy until every first run has ended
                    again = tmp / f"{scene.name}_{name}_{k + 1}.json"
                    running[name] = (_start(sources[name], scene, again), again, k + 1)
    finally:  # the repeat still running, or every child when one failed
        for p, _, _ in running.values():
            p.kill()
            p.wait()
    row = {"scene": scene.name, "runs": {}}
    for name, doc in done.items():
        atomic_write_json(out_dir / f"{scene.name}_{name}.json", doc)
        row["runs"][name] = {"seconds": doc["result"]["seconds"], "commit": doc["commit"],
                             "repeats_seconds": repeats[name]}
    for f in tmp.glob(f"{scene.name}_*.json"):
        f.unlink()
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--other-src", required=True, help="the other checkout's src folder (holding houseditto/)")
    ap.add_argument("--other-name", required=True, help="a short name for it in the records (e.g. its commit)")
    ap.add_argument("--scene", action="append", required=True, help="a scene folder (repeat for more)")
    ap.add_argument("--out", required=True, help="the folder the records go to")
    args = ap.parse_args(argv)
    other = Path(args.other_src).resolve()
    if not (other / "houseditto" / "eval" / "benchmark.py").is_file():
        raise SystemExit(f"eval_against: {other}: no houseditto/eval/benchmark.py there (give a checkout's src folder)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    here = git_commit()[:7] or "this"
    if here == args.other_name:
        raise SystemExit(f"eval_against: --other-name {here} is this checkout's own name")
    sources = {args.other_name: other, here: Path(__file__).resolve().parent.parent / "src"}
    record_path = out / "eval_against.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {"rows": []}
    record |= {"other": args.other_name, "this": here}
    for scene in map(Path, args.scene):
        started = datetime.now(UTC).isoformat(timespec="seconds")
        row = {**pair(scene, sources, out), "started": started}
        record["rows"] = [r for r in record["rows"] if r["scene"] != row["scene"]] + [row]
        atomic_write_json(record_path, record)
        print(f"{scene.name}: " + ", ".join(f"{n} {row['runs'][n]['seconds']:.0f} s" for n in sources), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
