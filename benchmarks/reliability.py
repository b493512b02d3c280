"""Rerun the reliability cases of docs/reliability.md and print (or write) their table.

    python benchmarks/reliability.py            # run every case, print the table
    python benchmarks/reliability.py --write    # ... and write it into docs/reliability.md
    python benchmarks/reliability.py --only 2,6 # the cases of these numbers

Each case is a shell command run in a scratch project (a temporary folder
with a tiny recipe built once, bad recipes and bad mesh files), or, where the
case needs a kill at a chosen moment, a read-only folder or a full disk, the
pytest test that stages it (run from the repository). The table gives the
command as a user would type it, what fabkit did at 0b072c7 when an
adversarial session tried it, and what it does now: the exit code and the
first line it printed.
"""

from __future__ import annotations

import argparse
import io
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from benchmarks._common import machine, revision  # noqa: E402

BEGIN, END = "<!-- reliability:begin -->", "<!-- reliability:end -->"


@dataclass(frozen=True)
class Case:
    number: str  # the number of the defect, "·" for a smaller one, "ok" for what was already right
    what: str
    command: str  # run with bash in the scratch project; "pytest ..." runs in the repository
    before: str  # what fabkit did at 0b072c7
    expect: int  # the exit code it gives now
    test: str
    show: str = ""  # the table shows the first output line holding this (default: the first line, stderr first)


CASES = [
    Case("1", "clean the current folder", "fabkit clean .", "deleted all of prints/, README.md too", 2, "test_clean.py"),
    Case("1", "clean an empty name", 'fabkit clean ""', "deleted all of prints/", 2, "test_clean.py"),
    Case("1", "clean a file in prints/", "fabkit clean README.md", "deleted prints/README.md", 2, "test_clean.py"),
    Case("1", "clean a symbolic link", "ln -sfn tiny prints/link && fabkit clean link", "a traceback (rmtree on a link), exit 1", 2, "test_clean.py"),
    Case("1", "clean a folder fabkit did not publish", "mkdir -p prints/mine && fabkit clean mine", "deleted it, the user's files with it", 2, "test_clean.py"),
    Case("1", "clean with the project as cache", "fabkit clean --cache .", "emptied the project, then a traceback", 2, "test_clean.py"),
    Case("1", "clean a published print", "cp -r prints/tiny prints/spare && fabkit clean spare", "removed it", 0, "test_clean.py"),
    Case(
        "2",
        "SIGKILL at each step of publishing a variant over a print",
        "pytest tests/test_publish.py -k sigkill_at_every_step",
        "new STL beside old 3MF and report; the old variant then 'up to date' with the wrong STL",
        0,
        "test_publish.py (slow), and in-process at every step (fast)",
    ),
    Case(
        "2",
        "two variants built at once into one folder",
        "pytest tests/test_publish.py -k two_builds_of_different_variants",
        "mixed folder in about half of the tries",
        0,
        "test_publish.py (slow); the lock itself: test_a_second_build_waits_for_the_print_lock",
    ),
    Case(
        "3",
        "a truncated STL in the print folder",
        "head -c 300 prints/tiny/tiny.stl > t && mv t prints/tiny/tiny.stl && fabkit build tiny.yaml",
        "'up to date', the truncated file kept",
        0,
        "test_publish.py",
        show="republished",
    ),
    Case(
        "4",
        "two clean builds share every cache key",
        "pytest tests/test_runner.py -k 'identical_stl_and_cache_keys or stops_the_rebuild'",
        "no key shared after embed; no early cutoff",
        0,
        "test_runner.py",
    ),
    Case("5", "a YAML alias bomb, 9 levels into embed.seed", "fabkit build bomb.yaml -n", "128 s and 3.1 GB, then one line", 2, "test_recipe.py"),
    Case("5", "the same, 10 levels", "fabkit build bomb10.yaml -n", "out of memory", 2, "test_recipe.py"),
    Case("6", ".fabkit-cache is a file", "mkdir -p blocked && touch blocked/.fabkit-cache && cd blocked && fabkit build ../tiny.yaml", "exit 3 after a full build", 2, "test_environment.py"),
    Case("6", "prints under a file", "fabkit build tiny.yaml --prints tiny.yaml/prints --set thicken.thickness_mm=1.9", "exit 3 after a full build", 2, "test_environment.py"),
    Case("6", "a 300-character name", "fabkit build long.yaml", "exit 3 after a full build", 2, "test_environment.py"),
    Case(
        "6",
        "read-only cache or prints, a full disk",
        "pytest tests/test_environment.py -k 'read_only or full_disk'",
        "exit 3, even for a build with nothing to do",
        0,
        "test_environment.py (simulated: chmod does not stop root)",
    ),
    Case("7", "a recipe's build record holding [1]", "echo '[1]' > .fabkit-cache/recipes/tiny.json && fabkit build tiny.yaml -q", "exit 3 on every build", 0, "test_environment.py"),
    Case("7", "a cache entry's record without its digest", "f=$(ls .fabkit-cache/thicken/*.json | head -1) && echo '{\"size\": 1}' > $f && fabkit build tiny.yaml -q", "exit 3 on every build", 0, "test_environment.py"),
    Case("7", "the print's build record holding [1]", "echo '[1]' > prints/tiny/.fabkit-build.json && fabkit build tiny.yaml -q", "exit 3 on every build", 0, "test_publish.py"),
    Case("8", "--set surface.edge_length=1e-1", "fabkit build disk.yaml -n --set surface.edge_length=1e-1", "'expected a valid number'", 0, "test_recipe.py"),
    Case("8", "edge_length: 2e-1 in the file", "fabkit build disk-e.yaml -n", "'expected a valid number'", 0, "test_recipe.py"),
    Case("9", "support.orient: [.nan, 0, 0]", "fabkit build disk.yaml -n --set 'support.orient=[.nan, 0, 0]'", "NonFiniteVertex in the support stage", 2, "test_recipe.py"),
    Case("9", "validate.printer.bed_mm: [0, 0, 0]", "fabkit build disk.yaml -n --set 'validate.printer.bed_mm=[0, 0, 0]'", "refused at validate, after every other stage", 2, "test_recipe.py"),
    Case("9", "thicken.thickness_mm: .nan", "fabkit build disk.yaml -n --set thicken.thickness_mm=.nan", "'less than or equal to 50'", 2, "test_recipe.py"),
    Case("10", "kind mesh, edge_length 0.001", "fabkit build heptagon.yaml -n --set surface.edge_length=0.001", "ran past 5 minutes (splits stopped at 8)", 2, "test_usermesh.py"),
    Case("·", "edge_length 1e-8 in curvature -1", "fabkit build disk.yaml -n --set surface.edge_length=0.00000001", "passed the budget (the area estimate cancelled to below 0)", 2, "test_hyperbolic_curves.py"),
    Case("11", "check: NaN in a triangle", "fabkit check nan.stl", "'fails solid', exit 1", 2, "test_checkfile.py"),
    Case("12", "check: coordinates of 1e31", "fabkit check huge.stl", "exit 3, 'Values exceed permitted range' (manifold3d 3.5)", 2, "test_checkfile.py"),
    Case("13", "check: header promises more triangles", "fabkit check cut.stl", "'no triangles in the file'", 2, "test_checkfile.py"),
    Case("14", "check --set bed_mm=[1,", "fabkit check box.stl --set 'bed_mm=[1,'", "a traceback, exit 1", 2, "test_checkfile.py"),
    Case("14", "check --set bed_mm=abc", "fabkit check box.stl --set bed_mm=abc", "exit 3", 2, "test_checkfile.py"),
    Case("14", "check --set min_wall_mm=.nan", "fabkit check box.stl --set min_wall_mm=.nan", "accepted", 2, "test_checkfile.py"),
    Case("15", "check a FIFO", "timeout 60 fabkit check fifo.stl", "blocked forever", 2, "test_checkfile.py"),
    Case("·", "check: ASCII STL named 'solid Würfel' (UTF-8)", "fabkit check wurfel.stl", "'binary STL truncated: its header promises 840,970,286 triangles'", 0, "test_checkfile.py", show="printable"),
    Case("·", "check: ASCII STL after a byte-order mark", "fabkit check bom.stl", "'binary STL truncated: its header promises 840,970,286 triangles'", 0, "test_checkfile.py", show="printable"),
    Case("·", "check: a text file renamed .stl", "fabkit check words.stl", "'binary STL truncated: its header promises 1,852,795,936 triangles'", 2, "test_checkfile.py"),
    Case("·", "check: binary STL with 3 bytes appended", "fabkit check trail.stl", "'not a mesh (no triangles in the file)'", 2, "test_checkfile.py"),
    Case("·", "check: binary STL whose header count is 0", "fabkit check zero.stl", "'not a mesh (no triangles in the file)'", 0, "test_checkfile.py", show="note"),
    Case("·", "check: ASCII STL cut in half", "fabkit check half.stl", "'not a mesh (no triangles in the file)'", 2, "test_checkfile.py"),
    Case("·", "check: a 3MF with <model unit=\"inch\">", "fabkit check inch.3mf", "a 20 inch box checked as 20 mm: fits the bed", 1, "test_checkfile.py", show="exceeds"),
    Case("·", "check: a cube centred on the origin (OpenSCAD center=true)", "fabkit check centred.stl", "'fails fit: lowest point at z -10.000 mm: the bed cuts the part', exit 1", 0, "test_checkfile.py", show="printable"),
    Case("·", "check --set layer_mm=1e-9", "fabkit check box.stl --set layer_mm=1e-9", "MemoryError (596 GiB)", 2, "test_checkfile.py"),
    Case("·", "validate.printer.layer_mm: 1e-9", "fabkit build disk.yaml -n --set validate.printer.layer_mm=1e-9", "MemoryError in validate, after every other stage", 2, "test_checkfile.py"),
    Case("·", "check --printer resin --set layer_mm=50", "fabkit check box.stl --printer resin --set layer_mm=50", "accepted (a recipe caps it at 2)", 2, "test_checkfile.py"),
    Case("·", "check --set min_wall_mm=1e308", "fabkit check box.stl --set min_wall_mm=1e308", "accepted (a recipe caps it at 50)", 2, "test_checkfile.py"),
    Case("·", "check --set profile=banana", "fabkit check box.stl --set profile=banana", "ignored, exit 0", 2, "test_checkfile.py"),
    Case("·", "check a folder", "mkdir -p models && fabkit check models", "click's usage block", 2, "test_checkfile.py"),
    Case("·", "check --json of a file that is not a mesh", "fabkit check words.stl --json", "nothing on stdout", 2, "test_checkfile.py", show='"error"'),
    Case("·", "Ctrl-C during check", "pytest tests/test_checkfile.py -k ctrl_c", "click's 'Aborted!', exit 1 ('a check fails')", 0, "test_checkfile.py"),
    Case("·", "check: one face with a repeated corner", "fabkit check dup.stl", "'2 crossing face pairs (3 faces)', '1 open edges', '1 zero-area faces'", 1, "test_checks.py", show="degenerate"),
    Case("·", "-j 2, an internal error in one recipe", "pytest tests/test_runner.py -k internal_error_in_one_recipe", "the other recipe's result lost", 0, "test_runner.py"),
    Case("·", "numpy warnings before an error", "fabkit build disk.yaml -n --set surface.radius=800", "two RuntimeWarning lines, then 'cannot convert float infinity to integer'", 2, "test_recipe.py"),
    Case("·", "a face count of 300 digits", "fabkit build disk.yaml -n --set surface.curvature=0 --set surface.edge_length=1.0e-150", "the count in 301 digits", 2, "test_hyperbolic_curves.py"),
    Case("·", "an unknown top-level key", "fabkit build disk.yaml -n --set validat.renders=false", "listed validate_ among the keys", 2, "test_recipe.py"),
    Case("·", "kind mesh, path is a folder", "fabkit build meshfolder.yaml -n", "'recipe: ... no such file'", 2, "test_usermesh.py"),
    Case("·", "-n with --prints", "fabkit build tiny.yaml -n --prints elsewhere", "showed prints/tiny/", 0, "test_runner.py"),
    Case("·", "a damaged entry found when loading", "pytest tests/test_runner.py -k reported_once", "its stage printed twice", 0, "test_runner.py"),
    Case("ok", "SIGKILL during stages, and while --force replaces a print", "pytest tests/test_faults.py", "no partial file; the next build identical", 0, "test_faults.py (slow)"),
    Case("ok", "a build with nothing to do", "fabkit build tiny.yaml", "nothing ran, 'up to date'", 0, "test_runner.py", show="outputs up to date"),
    Case("ok", "YAML that does not parse", "printf 'surface: {kind: disk\\n' > bad.yaml && fabkit build bad.yaml", "line and column, one line", 2, "test_recipe.py"),
    Case("ok", "an unknown surface kind", "fabkit build disk.yaml -n --set surface.kind=teapot", "one line, the kinds listed", 2, "test_recipe.py"),
    Case("ok", "a missing recipe", "fabkit build nope.yaml", "one line", 2, "test_recipe.py"),
    Case("ok", "a text file as STL", "echo words > notes.stl && fabkit check notes.stl", "one line", 2, "test_checkfile.py"),
    Case("ok", "--until a stage that does not exist", "fabkit build tiny.yaml --until paint", "one line", 2, "test_cli.py"),
]


def scratch_project(root: Path) -> None:
    """The files the cases use, and the tiny print built once."""
    import numpy as np

    from fabkit.io.stl import stl_bytes
    import specimens
    from tests.conftest import TINY_PSEUDOSPHERE

    (root / "tiny.yaml").write_text(TINY_PSEUDOSPHERE)
    disk = "surface: {kind: disk, radius: 1.0, edge_length: 0.2}\nvalidate: {renders: false}\n"
    (root / "disk.yaml").write_text(disk)
    (root / "disk-e.yaml").write_text(disk.replace("0.2}", "2e-1}"))
    (root / "long.yaml").write_text(TINY_PSEUDOSPHERE.replace("name: tiny", "name: " + "n" * 300))
    for levels, name in ((9, "bomb.yaml"), (10, "bomb10.yaml")):
        rungs = ["&l0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]"] + [f"&l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]" for i in range(1, levels)]
        (root / name).write_text("surface: {kind: disk, radius: 1.0}\nembed:\n  seed: [" + ", ".join(rungs) + "]\n")
    hept = (REPO / "recipes" / "heptagon-mesh.yaml").read_text().replace("meshes/heptagon.obj", str(REPO / "recipes" / "meshes" / "heptagon.obj"))
    (root / "heptagon.yaml").write_text(hept)
    (root / "folder.obj").mkdir()
    (root / "meshfolder.yaml").write_text("surface: {kind: mesh, path: folder.obj}\n")
    v, f = specimens.box()
    v = np.asarray(v, float)
    box = stl_bytes(v, f)
    (root / "box.stl").write_bytes(box)
    (root / "huge.stl").write_bytes(stl_bytes(v * 1e30, f))
    (root / "cut.stl").write_bytes(box[: 84 + 50 * 5])
    import trimesh

    text = trimesh.exchange.stl.export_stl_ascii(trimesh.Trimesh(v, f, process=False))
    (root / "wurfel.stl").write_bytes(text.replace("solid", "solid Würfel", 1).encode("utf-8"))
    (root / "bom.stl").write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    (root / "words.stl").write_text("Some notes about the print, long enough to pass for an 84-byte STL header.\n" * 3)
    (root / "trail.stl").write_bytes(box + b"\n\n\0")
    (root / "zero.stl").write_bytes(box[:80] + bytes(4) + box[84:])
    (root / "half.stl").write_text("\n".join(text.splitlines()[: len(text.splitlines()) // 2]) + "\n")
    from fabkit.io.threemf import threemf_bytes

    package = io.BytesIO(threemf_bytes(v, f))
    with zipfile.ZipFile(package) as src, zipfile.ZipFile(root / "inch.3mf", "w") as dst:
        for part in src.namelist():
            body = src.read(part)
            dst.writestr(part, body.replace(b'unit="millimeter"', b'unit="inch"') if part.endswith(".model") else body)
    (root / "centred.stl").write_bytes(stl_bytes(v - v.mean(axis=0), f))
    (root / "dup.stl").write_bytes(stl_bytes(v, np.vstack([f, [f[0][0], f[0][0], f[0][1]]])))
    nan = bytearray(box)
    nan[84 + 50 * 3 + 12 : 84 + 50 * 3 + 16] = np.float32(np.nan).tobytes()
    (root / "nan.stl").write_bytes(bytes(nan))
    os.mkfifo(root / "fifo.stl")
    (root / "prints").mkdir()
    (root / "prints" / "README.md").write_text("# prints\n")
    subprocess.run([sys.executable, "-m", "fabkit", "build", "tiny.yaml", "-q"], cwd=root, check=True, capture_output=True, timeout=600)


def run_case(case: Case, root: Path) -> tuple[int, str]:
    """Exit code and the first line printed (stderr first), for the table."""
    env = dict(os.environ)
    if case.command.startswith("pytest "):
        cmd, cwd = f"{shlex.quote(sys.executable)} -m {case.command} -q -p no:cacheprovider", REPO
    else:
        cmd, cwd = case.command.replace("fabkit ", f"{shlex.quote(sys.executable)} -m fabkit "), root
    proc = subprocess.run(["bash", "-c", cmd], cwd=cwd, capture_output=True, encoding="utf-8", errors="replace", timeout=1800, env=env)
    if case.command.startswith("pytest "):
        lines = [ln for ln in proc.stdout.splitlines() if " passed" in ln or " failed" in ln or " error" in ln]
        first = lines[-1] if lines else proc.stdout.strip().splitlines()[-1:]
    else:
        out = [ln for ln in proc.stderr.splitlines() if ln.strip()] or [ln for ln in proc.stdout.splitlines() if ln.strip()]
        if case.show:
            out = [ln for ln in proc.stderr.splitlines() + proc.stdout.splitlines() if case.show in ln] or out
        first = out[0] if out else ""
    first = str(first).strip().replace(str(root) + "/", "").replace(str(REPO) + "/", "")
    return proc.returncode, first


def table(results: list[tuple[Case, int, str]]) -> list[str]:
    def cell(text: str, limit: int = 150) -> str:
        text = text if len(text) <= limit else text[: limit - 3] + "..."
        return text.replace("|", "\\|")

    rows = ["| # | case | command (in the scratch project; pytest in the repository) | at 0b072c7 | now: exit, first line | as expected | test |", "|---|---|---|---|---|---|---|"]
    for case, code, first in results:
        ok = "yes" if code == case.expect else f"**no** (expected {case.expect})"
        rows.append(f"| {case.number} | {cell(case.what)} | `{cell(case.command)}` | {cell(case.before)} | {code}: {cell(first)} | {ok} | {case.test} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the table into docs/reliability.md")
    ap.add_argument("--only", default="", help="comma-separated case numbers (the # column)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch project and say where it is")
    args = ap.parse_args()
    wanted = {x.strip() for x in args.only.split(",") if x.strip()}
    cases = [c for c in CASES if not wanted or c.number in wanted]
    root = Path(tempfile.mkdtemp(prefix="fabkit-reliability-"))
    t0 = time.perf_counter()
    try:
        scratch_project(root)
        results = []
        for case in cases:
            code, first = run_case(case, root)
            results.append((case, code, first))
            print(f"{case.number:>3} {'ok ' if code == case.expect else 'NO '} exit {code}  {case.what}: {first[:100]}", file=sys.stderr)
    finally:
        if args.keep:
            print(f"scratch project kept in {root}", file=sys.stderr)
        else:
            shutil.rmtree(root, ignore_errors=True)
    rows = table(results)
    passed = sum(code == case.expect for case, code, _ in results)
    header = f"Run by `python benchmarks/reliability.py` on {machine()}, {revision()}: {passed} of {len(results)} cases as expected, in {time.perf_counter() - t0:.0f} s."
    print(header)
    print("\n".join(rows))
    if args.write:
        doc = REPO / "docs" / "reliability.md"
        text = doc.read_text()
        start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
        doc.write_text(text[:start] + "\n\n" + header + "\n\n" + "\n".join(rows) + "\n\n" + text[end:])
    sys.exit(0 if passed == len(results) else 1)


if __name__ == "__main__":
    main()
