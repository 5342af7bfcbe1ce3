"""A batch's three reports, from its rows (gcs_tools/batch.py) and its scenarios' checks.

    batch.csv    one row per run: scenario, seed, outcome, passed, wall time, every check's value
    junit.xml    one testsuite per scenario; per seed a testcase "run completes [seed N]" (an
                 error when the run crashed) and one per check "CHECK [seed N]" (a failure
                 with the value and the bounds); what CI servers (Jenkins, GitLab, GitHub
                 actions) show
    summary.md   per scenario and check, across seeds: mean, worst, p95, how many passed

"Worst" and "p95" look toward the check's bound: the largest value and the 95th percentile
for a maximum, the smallest and the 5th percentile for a minimum, and for a check with both,
toward the bound the seeds come closest to.
"""

from __future__ import annotations

import csv
import math
import socket
import xml.etree.ElementTree as ET
from datetime import datetime
from pathlib import Path

import numpy as np

from .scenario import Check, Scenario

FIXED_COLUMNS = ("scenario", "seed", "outcome", "passed", "wall_time_s")


def check_labels(scenario: Scenario) -> list[str]:
    """The checks' names, made unique within the scenario (a second 'x' becomes 'x (2)')."""
    labels: list[str] = []
    for check in scenario.checks:
        label, n = check.name, 2
        while label in labels:
            label, n = f"{check.name} ({n})", n + 1
        labels.append(label)
    return labels


def check_value(row: dict, index: int) -> float:
    """The row's value of its scenario's check number `index` (NaN: not judged)."""
    checks = row["checks"]
    value = checks[index]["value"] if index < len(checks) else None
    return math.nan if value is None else float(value)


def write_csv(rows: list[dict], scenarios: dict[str, Scenario], path: Path) -> None:
    columns = list(FIXED_COLUMNS)
    for scenario in scenarios.values():
        columns += [label for label in check_labels(scenario) if label not in columns]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, columns + ["run_dir"])
        writer.writeheader()
        for row in rows:
            line = {k: row[k] for k in FIXED_COLUMNS}
            line["wall_time_s"] = f"{row['wall_time_s']:.2f}"
            for k, label in enumerate(check_labels(scenarios[row["scenario"]])):
                value = check_value(row, k)
                line[label] = "" if math.isnan(value) else repr(value)
            writer.writerow({**line, "run_dir": row["run_dir"]})


# --- junit.xml ---------------------------------------------------------------------------
def _seconds(value: float) -> str:
    return f"{value:.3f}"


def _bounds(check: Check) -> str:
    low = "-inf" if check.min is None else f"{check.min:g}"
    high = "inf" if check.max is None else f"{check.max:g}"
    return f"[{low}, {high}]"


def _run_case(row: dict, classname: str) -> ET.Element:
    case = ET.Element("testcase", name=f"run completes [seed {row['seed']}]",
                      classname=classname, time=_seconds(row["wall_time_s"]))
    if row["outcome"].startswith("crashed"):
        error = ET.SubElement(case, "error", type="crashed", message=row["outcome"][:500])
        error.text = row["outcome"]
    ET.SubElement(case, "system-out").text = f"run directory: {row['run_dir']}"
    return case


def _check_case(row: dict, check: Check, label: str, index: int,
                classname: str) -> ET.Element:
    case = ET.Element("testcase", name=f"{label} [seed {row['seed']}]", classname=classname,
                      time="0")
    value = check_value(row, index)
    judged = row["checks"][index] if index < len(row["checks"]) else None
    what = (f"{check.stat} of {check.signal} over {check.from_s:g}-{check.to_s:g} s = "
            f"{value:.6g}, allowed {_bounds(check)}")
    if judged is None and row["outcome"].startswith("crashed"):
        ET.SubElement(case, "error", type="not judged",
                      message=f"not judged: the run {row['outcome']}"[:500])
    elif judged is None or not judged["passed"]:
        failure = ET.SubElement(case, "failure", type="check failed", message=what)
        failure.text = f"{what}\nrun directory: {row['run_dir']}"
    return case


def _suite(scenario: Scenario, rows: list[dict], timestamp: str) -> ET.Element:
    classname = f"autogyro.{scenario.name}"
    cases = []
    for row in rows:
        cases.append(_run_case(row, classname))
        cases += [_check_case(row, check, label, k, classname) for k, (check, label) in
                  enumerate(zip(scenario.checks, check_labels(scenario)))]
    suite = ET.Element("testsuite", name=scenario.name, tests=str(len(cases)),
                       failures=str(_count(cases, "failure")), errors=str(_count(cases, "error")),
                       skipped="0", time=_seconds(sum(r["wall_time_s"] for r in rows)),
                       timestamp=timestamp, hostname=socket.gethostname())
    properties = ET.SubElement(suite, "properties")
    ET.SubElement(properties, "property", name="seeds",
                  value=",".join(str(r["seed"]) for r in rows))
    suite.extend(cases)
    return suite


def _count(elements, tag: str) -> int:
    return sum(len(e.findall(tag)) for e in elements)


def write_junit(rows: list[dict], scenarios: dict[str, Scenario], path: Path,
                wall_time_s: float) -> None:
    timestamp = datetime.now().astimezone().isoformat(timespec="seconds")
    suites = [_suite(s, [r for r in rows if r["scenario"] == name], timestamp)
              for name, s in scenarios.items()]
    root = ET.Element("testsuites", name="autogyro batch", time=_seconds(wall_time_s),
                      tests=str(sum(int(s.get("tests")) for s in suites)),
                      failures=str(sum(int(s.get("failures")) for s in suites)),
                      errors=str(sum(int(s.get("errors")) for s in suites)))
    root.extend(suites)
    tree = ET.ElementTree(root)
    ET.indent(tree)
    tree.write(path, encoding="utf-8", xml_declaration=True)


# --- summary.md --------------------------------------------------------------------------
def check_statistics(check: Check, values: list[float]) -> dict:
    """mean, worst, p95 (toward the bound; see the module's doc) of the judged values."""
    judged = np.array([v for v in values if math.isfinite(v)])
    if judged.size == 0:
        return {"n": 0, "mean": math.nan, "worst": math.nan, "p95": math.nan}
    high_is_worse = check.min is None or (
        check.max is not None and check.max - judged.max() <= judged.min() - check.min)
    return {"n": int(judged.size), "mean": float(judged.mean()),
            "worst": float(judged.max() if high_is_worse else judged.min()),
            "p95": float(np.percentile(judged, 95 if high_is_worse else 5))}


def _number(value: float) -> str:
    return "n/a" if math.isnan(value) else f"{value:.4g}"


def _scenario_section(scenario: Scenario, rows: list[dict]) -> list[str]:
    outcomes = [r["outcome"].split(":")[0] for r in rows]
    lines = [f"## {scenario.name}", "",
             f"{len(rows)} seeds ({', '.join(str(r['seed']) for r in rows)}): "
             + ", ".join(f"{outcomes.count(o)} {o}" for o in ("controlled", "degraded",
                                                               "crashed") if o in outcomes)
             + f"; wall time per run {min(r['wall_time_s'] for r in rows):.0f}-"
             f"{max(r['wall_time_s'] for r in rows):.0f} s", "",
             "| check | bounds | mean | worst | p95 | passed |", "|---|---|---|---|---|---|"]
    for k, (check, label) in enumerate(zip(scenario.checks, check_labels(scenario))):
        values = [check_value(r, k) for r in rows]
        stats = check_statistics(check, values)
        passed = sum(bool(r["checks"][k]["passed"]) for r in rows if k < len(r["checks"]))
        lines.append(f"| {label} | {_bounds(check)} | {_number(stats['mean'])} | "
                     f"{_number(stats['worst'])} | {_number(stats['p95'])} | "
                     f"{passed}/{len(rows)} |")
    failed = [r for r in rows if not r["passed"]]
    if failed:
        lines += ["", "Runs that did not pass:", ""]
        lines += [f"- seed {r['seed']}: {r['outcome'].splitlines()[0]} (`{r['run_dir']}`)"
                  for r in failed]
    return lines + [""]


def write_markdown(rows: list[dict], scenarios: dict[str, Scenario], path: Path,
                   wall_time_s: float) -> None:
    passed = sum(r["passed"] for r in rows)
    lines = ["# autogyro batch", "",
             f"{len(rows)} runs of {len(scenarios)} scenario(s): {passed} passed, "
             f"{len(rows) - passed} did not; {wall_time_s:.0f} s wall time in all.", ""]
    for name, scenario in scenarios.items():
        lines += _scenario_section(scenario, [r for r in rows if r["scenario"] == name])
    path.write_text("\n".join(lines))
