"""Behaviour before and after a restructuring: the §6.7 examples, the demo and the four smoke campaigns.

``python bench/equality.py --write before.json`` records what flexrr answers; after the change,
``python bench/equality.py --compare before.json`` runs the same and lists every difference.

Left out when recorded, so that two runs of the same code compare equal:

* clock readings: every key ending in ``_s`` or ``_ms`` (the event log's convention for timings: wall
  and CPU seconds of repairs, of jobs, of ReCon's build/solve/update phases, of the original plan), except
  budgets and limits (``*budget*_s``, ``timeout_s``, ``limit_s``: settings) and ``duration_s`` (a simulated
  drive's time); ``repair_cpu`` (CPU seconds per impasse); the third element of each §8.5 ``attempts``
  entry (its CPU seconds); ``started_at``/``finished_at``/``claimed_at`` (time stamps);
* where it ran: ``versions`` and ``command``.

Compared, but a difference is *clock-decided* (listed, not counted) when the answer was decided by a
wall-clock budget, on either side — measured: three runs of the same commit (02b3165) under the shared
machine's load differed in exactly these:

* a row whose ``outcome`` is ``timeout`` on either side (killed at its hard limit, or no answer within
  the budget): every column beyond the job's identity and set-up;
* §7.3/§7.4 rows whose solver stopped at its budget on either side (``reason`` "optimality not proven",
  ``stats.detail`` "budget ran out"): ``stats.nodes``, ``stats.changed``, ``stats.conflict``,
  ``stats.detail``, ``objective``, ``optimal``, ``reason`` — an anytime search returns the best it found
  when the clock stops it, after as many nodes as the clock allowed;
* §7.2 rows (``competence``): the run's course — ``outcome``, ``reason``, ``repairs``, ``replans``,
  ``reconfigurations``, ``final_length``, ``stability`` and ``stats.calls``/``proactive``/``via_replan``/
  ``end`` — because every repair is made under a wall-clock budget whose answer depends on the load: the
  planner's first complete search gets min(1 s, 10 % of the budget) (``plan.planner.PROBE_S``) and its plan
  is kept only if it finishes in time, ReCon's ``auto`` portfolio takes the first backend to answer, a
  proactive reconfiguration keeps the best found within its budget; the plan chosen decides the rest of
  the run (seen: a replan proving the goal unreachable in one run and succeeding in another). The case,
  its seeds, noise, bounds and budgets are compared as usual.

The §6.7 examples and the demo have no clock-decided fields: their logs and summaries must be equal.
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
FORMAT = 2
#: What the first version of this script left out (key substrings): applied to both sides of a --compare
#: against a file it wrote (no "format" in it), which lacks these keys.
LEGACY_WORDS = ("cpu", "wall", "time_s", "_at", "elapsed", "versions", "command", "seconds", "_ms")
STAMPS = ("started_at", "finished_at", "claimed_at", "repair_cpu", "versions", "command")
SETTINGS = ("timeout_s", "limit_s", "duration_s")
#: The columns of a row that say which job it is and how it was set up (never clock-decided).
IDENTITY = ("campaign", "smoke", "case_id", "config", "domain", "variant", "size", "seed", "noise_seed")
IDENTITY += ("noise_level", "plan_length", "seed_info")
SOLVER_CUT = ("nodes", "changed", "conflict", "detail")
COURSE = ("outcome", "reason", "repairs", "replans", "reconfigurations", "final_length", "stability")
COURSE_STATS = ("calls", "proactive", "via_replan", "end")


def _flexrr(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    cmd = [sys.executable, "-m", "flexrr.cli.main", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)


def _clock(key: str) -> bool:
    """Whether ``key`` names a clock reading (or where the run was made), not an answer."""
    k = key.lower()
    if k in STAMPS:
        return True
    return (k.endswith(("_s", "_ms")) and "budget" not in k and k not in SETTINGS) or k == "elapsed"


def _timeless(value: Any) -> Any:
    """``value`` without the entries whose key names a clock reading (and the CPU seconds of §8.5 attempts)."""
    if isinstance(value, dict):
        out = {k: _timeless(v) for k, v in value.items() if not _clock(k)}
        if isinstance(out.get("attempts"), list):
            out["attempts"] = [a[:2] if isinstance(a, list) and len(a) == 3 else a for a in out["attempts"]]
        return out
    if isinstance(value, list):
        return [_timeless(v) for v in value]
    return value


def _legacy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _legacy(v) for k, v in value.items() if not any(w in k.lower() for w in LEGACY_WORDS)}
    if isinstance(value, list):
        return [_legacy(v) for v in value]
    return value


def clock_decided(before: dict[str, Any], after: dict[str, Any]) -> set[str]:
    """The paths (``column`` or ``stats/key``) of two versions of a row whose values a clock decided."""
    sides = (before, after)
    if any(r.get("outcome") == "timeout" for r in sides):
        return {k for k in set(before) | set(after) if k not in IDENTITY}
    if before.get("campaign") in ("scaling", "optimise") and any(
        "not proven" in str(r.get("reason")) or (r.get("stats") or {}).get("detail") == "budget ran out"
        for r in sides
    ):
        return {"objective", "optimal", "reason", *(f"stats/{k}" for k in SOLVER_CUT)}
    if before.get("campaign") == "competence":
        return {*COURSE, *(f"stats/{k}" for k in COURSE_STATS)}
    return set()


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


def compare(before: dict[str, Any], after: dict[str, Any]) -> tuple[list[str], list[str]]:
    """(differences, clock-decided differences) between two recordings."""
    found = differences(before.get("examples"), after.get("examples"), "/examples")
    decided: list[str] = []
    rows_before, rows_after = before.get("campaigns", {}), after.get("campaigns", {})
    for key in sorted(set(rows_before) | set(rows_after)):
        b, a = rows_before.get(key), rows_after.get(key)
        lines = differences(b, a, f"/campaigns/{key}")
        if not (isinstance(b, dict) and isinstance(a, dict)):
            found += lines
            continue
        paths = clock_decided(b, a)
        for line in lines:
            path = line.split(": ", 1)[0].removeprefix(f"/campaigns/{key}/")
            top = "/".join(path.split("/")[:2]).split("[")[0]
            (decided if top in paths or path.split("/")[0] in paths else found).append(line)
    return found, decided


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
        answers: dict[str, Any] = {"format": FORMAT, "examples": examples(Path(tmp))}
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
    if before.pop("format", None) is None:  # written by the first version of this script
        answers = _legacy(answers)
    before = _timeless(before)
    found, decided = compare(before, answers)
    for line in decided:
        print("clock-decided (not counted): " + line)
    for line in found[:200]:
        print(line)
    rows = len({"/".join(line.split(": ", 1)[0].split("/")[2:5]) for line in decided})
    print(f"{len(decided)} clock-decided difference(s) in {rows} row(s), not counted")
    print(f"{len(found)} difference(s)" if found else "no differences")
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
