"""The closing lines of a CI run: each step's duration, the tests' totals and the slowest tests.

Usage: summary.py STEPS_FILE JUNIT_FILE [N]. STEPS_FILE has a line per step: start and end in
seconds since the epoch, then the step's name. JUNIT_FILE is what cargo-nextest writes.
"""
import sys
import xml.etree.ElementTree as ET


def steps(path):
    rows = []
    with open(path) as f:
        for line in f:
            start, end, name = line.rstrip("\n").split(" ", 2)
            rows.append((name, float(end) - float(start)))
    return rows


def tests(path):
    cases = []
    for case in ET.parse(path).getroot().iter("testcase"):
        failed = case.find("failure") is not None or case.find("error") is not None
        skipped = case.find("skipped") is not None
        cases.append((float(case.get("time", "0")), case.get("classname", ""),
                      case.get("name", ""), failed, skipped))
    return cases


def main():
    steps_file, junit = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 15
    print("\nstep durations:")
    total = 0.0
    for name, s in steps(steps_file):
        total += s
        print(f"  {s / 60:6.1f} min  {name}")
    print(f"  {total / 60:6.1f} min  in all")
    try:
        cases = tests(junit)
    except (OSError, ET.ParseError) as e:
        print(f"no test report ({e})")
        return
    print(f"\nthe {n} slowest tests:")
    for t, cls, name, _, _ in sorted(cases, reverse=True)[:n]:
        print(f"  {t:7.1f} s  {cls} {name}")
    failed = sum(1 for c in cases if c[3])
    skipped = sum(1 for c in cases if c[4])
    print(f"\ntests: {len(cases) - failed - skipped} passed, {failed} failed, {skipped} skipped")


if __name__ == "__main__":
    main()
