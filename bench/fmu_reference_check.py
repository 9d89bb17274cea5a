#!/usr/bin/python3
"""tcrl-fmu --simulate against FMUs nobody here wrote: the FMI 2.0 builds of
modelica/Reference-FMUs and the reference results (*_out.csv) that repository ships.

The Reference FMUs are not part of tcrl (their code is not ours); build them in /tmp:
    git clone https://github.com/modelica/Reference-FMUs /tmp/reffmu
    cmake -S /tmp/reffmu -B /tmp/reffmu/build -DFMI_VERSION=2 -DWITH_FMUSIM=OFF
    cmake --build /tmp/reffmu/build -j2
then:
    bench/fmu_reference_check.py --tcrl-fmu build/bin/tcrl-fmu --source /tmp/reffmu

For each model it runs tcrl-fmu --simulate with the FMU's default experiment and no
inputs (the shipped Feedthrough_out.csv holds the outputs' start values throughout, so it
was made without inputs), then compares every column the two files share at every time they
share (the last row of a time the reference lists twice, an event's after-value) and prints
the worst absolute deviation per model as a Markdown table. One more row feeds Feedthrough
the repository's Feedthrough_in.csv (the columns an FMI 2.0 Feedthrough has) and checks that
each output equals the input it feeds through, at every step.
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile

MODELS = ["BouncingBall", "Dahlquist", "VanDerPol", "Stair", "Feedthrough"]


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, body = rows[0], [r for r in rows[1:] if r]
    table = {}
    for row in body:  # a repeated time keeps its last row
        table[round(float(row[0]), 9)] = row
    return header, table


def number(cell):
    if cell in ("true", "false"):
        return 1.0 if cell == "true" else 0.0
    return float(cell)


def fmi2_inputs(source_csv, fmu_path, tcrl_fmu, out_path):
    """The reference input file with only the columns this FMU has as inputs."""
    described = subprocess.run([tcrl_fmu, "--fmu", fmu_path, "--describe"], capture_output=True, text=True, check=True)
    table = [line[2:].split() for line in described.stdout.splitlines() if line.startswith("# ")]
    inputs = {cells[0] for cells in table if len(cells) > 3 and cells[1] == "input" and cells[3] != "String"}
    with open(source_csv) as f:
        rows = list(csv.reader(f))
    keep = [0] + [i for i, name in enumerate(rows[0]) if name in inputs]
    with open(out_path, "w", newline="") as f:
        csv.writer(f).writerows([[row[i] for i in keep] for row in rows if row])
    return [rows[0][i] for i in keep[1:]]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tcrl-fmu", required=True)
    parser.add_argument("--source", required=True, help="the Reference-FMUs checkout, with build/fmus/*.fmu")
    args = parser.parse_args()
    print("| model | inputs | columns compared | times compared | worst absolute deviation | where |")
    print("|---|---|---|---|---|---|")
    failed = False
    with tempfile.TemporaryDirectory() as tmp:
        for model in MODELS:
            fmu = os.path.join(args.source, "build", "fmus", f"{model}.fmu")
            reference = os.path.join(args.source, model, f"{model}_out.csv")
            out = os.path.join(tmp, f"{model}.csv")
            command = [args.tcrl_fmu, "--fmu", fmu, "--simulate", "--output", out]
            used_inputs = []
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode != 0:
                print(f"| {model} | | | | tcrl-fmu failed: {done.stderr.strip()} | |")
                failed = True
                continue
            ours_header, ours = read_csv(out)
            ref_header, ref = read_csv(reference)
            columns = [c for c in ours_header[1:] if c in ref_header[1:]]
            times = sorted(set(ours) & set(ref))
            worst, where = 0.0, ""
            for t in times:
                for c in columns:
                    d = abs(number(ours[t][ours_header.index(c)]) - number(ref[t][ref_header.index(c)]))
                    if d > worst:
                        worst, where = d, f"{c} at t = {t:g}"
            print(f"| {model} | {', '.join(used_inputs) or '-'} | {', '.join(columns)} | {len(times)} of {len(ref)} | "
                  f"{worst:.3g} | {where or '-'} |")
        failed |= feedthrough_with_inputs(args, tmp)
    sys.exit(1 if failed else 0)


def feedthrough_with_inputs(args, tmp):
    """Feedthrough fed Feedthrough_in.csv: each X_output equals X_input (held between rows) as
    set at the start of the step that output ends (a co-simulation step's outputs show the
    inputs it was stepped with)."""
    fmu = os.path.join(args.source, "build", "fmus", "Feedthrough.fmu")
    inputs, out = os.path.join(tmp, "Feedthrough_in.csv"), os.path.join(tmp, "Feedthrough_fed.csv")
    used = fmi2_inputs(os.path.join(args.source, "Feedthrough", "Feedthrough_in.csv"), fmu, args.tcrl_fmu, inputs)
    done = subprocess.run([args.tcrl_fmu, "--fmu", fmu, "--simulate", "--inputs", inputs, "--output", out],
                          capture_output=True, text=True)
    if done.returncode != 0:
        print(f"| Feedthrough fed its inputs | | | | tcrl-fmu failed: {done.stderr.strip()} | |")
        return True
    header, table = read_csv(out)
    with open(inputs) as f:
        rows = [r for r in csv.reader(f)][1:]
    worst, where = 0.0, ""
    times = sorted(table)
    for i, t in enumerate(times):
        row, applied_at = table[t], times[max(0, i - 1)]
        fed = [r for r in rows if float(r[0]) <= applied_at + 1e-9][-1]
        for k, name in enumerate(used):
            d = abs(number(row[header.index(name.replace("_input", "_output"))]) - number(fed[k + 1]))
            if d > worst:
                worst, where = d, f"{name} at t = {t:g}"
    print(f"| Feedthrough fed Feedthrough_in.csv | {', '.join(used)} | "
          f"{', '.join(n.replace('_input', '_output') for n in used)} against the inputs | {len(table)} | "
          f"{worst:.3g} | {where or '-'} |")
    return False


if __name__ == "__main__":
    main()
