"""Behaviour before and after a restructuring: the §6.7 examples, the demo and the four smoke campaigns.

``python bench/equality.py --write before.json`` records what flexrr answers; after the change,
``python bench/equality.py --compare before.json`` runs the same and lists every difference.
What depends on the clock (CPU and wall times, time stamps, versions, recorded commands) is left out,
so two runs of the same code compare equal.

The smoke campaigns take a few minutes each; ``--no-campaigns`` keeps to the examples and the demo.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

EXAMPLES = {
    "rover-scenario1": ["rover", "fig6-2", "fig6-2", "--events", "scenario1"],
    "rover-scenario2": ["rover", "fig6-2", "fig6-2", "--events", "scenario2"],
    "zeno-fig6-8": ["zenotravel", "fig6-7", "fig6-7", "--events", "fig6-8"],
    "zeno-fig6-9": ["zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9"],
}
CAMPAIGNS = ("competence", "scaling", "optimise", "kernel-replanning")
CLOCK_WORDS = ("cpu", "wall", "time_s", "_at", "elapsed", "versions", "command", "seconds", "_ms")


def _flexrr(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    cmd = [sys.executable, "-m", "flexrr.cli.main", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)


def _timeless(value: Any) -> Any:
    """``value`` without the entries whose key names a clock reading."""
    if isinstance(value, dict):
        return {k: _timeless(v) for k, v in value.items() if not any(w in k.lower() for w in CLOCK_WORDS)}
    if isinstance(value, list):
        return [_timeless(v) for v in value]
    return value


def _log(path: Path) -> list[Any]:
    return [_timeless(json.loads(line)) for line in path.read_text(encoding="utf-8").splitlines() if line]


def examples(folder: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, args in EXAMPLES.items():
        for reserve in ("0", "3"):
            log = folder / f"{name}-{reserve}.jsonl"
            done = _flexrr("run", *args, "--reserve", reserve, "--log", str(log), "--json")
            out[f"{name} --reserve {reserve}"] = {
                "exit": done.returncode,
                "summary": _timeless(json.loads(done.stdout)) if done.stdout.strip() else None,
                "log": _log(log) if log.exists() else None,
            }
    demo = folder / "demo"
    done = _flexrr("demo", "--out", str(demo))
    out["demo"] = {"exit": done.returncode, "log": _log(demo / "run.jsonl")}
    return out


def campaigns(folder: Path) -> dict[str, Any]:
    db = folder / "smoke.sqlite"
    out: dict[str, Any] = {}
    for campaign in CAMPAIGNS:
        done = _flexrr("bench", campaign, "--smoke", "--db", str(db), "--workers", "2")
        out[f"{campaign} exit"] = done.returncode
    with sqlite3.connect(db) as con:
        con.row_factory = sqlite3.Row
        rows = con.execute("SELECT * FROM runs ORDER BY campaign, case_id, config").fetchall()
    for row in rows:
        record = dict(row)
        for key in ("stats", "seed_info", "repair_cpu"):
            if isinstance(record.get(key), str):
                record[key] = json.loads(record[key])
        out[f"{record['campaign']}/{record['case_id']}/{record['config']}"] = _timeless(record)
    return out


def differences(before: Any, after: Any, where: str = "") -> list[str]:
    if isinstance(before, dict) and isinstance(after, dict):
        found: list[str] = []
        for key in sorted(set(before) | set(after)):
            if key not in after:
                found.append(f"{where}/{key}: gone")
            elif key not in before:
                found.append(f"{where}/{key}: new")
            else:
                found += differences(before[key], after[key], f"{where}/{key}")
        return found
    if isinstance(before, list) and isinstance(after, list) and len(before) == len(after):
        return [
            d
            for i, (b, a) in enumerate(zip(before, after, strict=True))
            for d in differences(b, a, f"{where}[{i}]")
        ]
    return [] if before == after else [f"{where}: {before!r} -> {after!r}"]


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", metavar="FILE", help="record the answers into FILE")
    group.add_argument("--compare", metavar="FILE", help="compare the answers with those recorded in FILE")
    parser.add_argument("--no-campaigns", action="store_true", help="only the §6.7 examples and the demo")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        answers = {"examples": examples(Path(tmp))}
        if not args.no_campaigns:
            answers["campaigns"] = campaigns(Path(tmp))
    if args.write:
        Path(args.write).write_text(json.dumps(answers, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(
            f"wrote {args.write}: {len(answers['examples'])} examples, {len(answers.get('campaigns', {}))} campaign rows"
        )
        return 0
    before = json.loads(Path(args.compare).read_text(encoding="utf-8"))
    if args.no_campaigns:
        before.pop("campaigns", None)
    found = differences(before, answers)
    for line in found[:200]:
        print(line)
    print(f"{len(found)} difference(s)" if found else "no differences")
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
