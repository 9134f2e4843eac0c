"""Docs that cannot drift: every generated block of README.md and docs/*.md equals its committed result rendered
now (a block edited by hand, or a result file changed without its block, is caught), the README stays a guide,
and no help text quotes a timing."""

from __future__ import annotations

import copy
import dataclasses
import json
import re
import subprocess
import sys

import pytest

from conftest import ROOT, cli

sys.path.insert(0, str(ROOT))
from testbed.docs import build as docs  # noqa: E402
from testbed.docs.blocks import BLOCKS, BY_NAME, EXAMPLES, conclusion  # noqa: E402
from testbed.docs.result_files import load  # noqa: E402


def test_every_generated_block_is_in_its_file():
    found = docs.texts()
    missing = [f"{b.name} ({b.file})" for b in BLOCKS if docs.block(found[b.file], b.name) is None]
    missing += [f"{n} ({f})" for n, f in EXAMPLES.items() if docs.block(found[f], n) is None]
    assert not missing, f"generated blocks lost: {missing}"
    strays = {f: n for f in sorted(found) for n in re.findall(r"<!-- BEGIN (\S+) -->", found[f])
              if n not in BY_NAME and n not in EXAMPLES}
    assert not strays, f"blocks that nothing writes or runs: {strays}"


def test_every_block_but_the_registry_renders_a_committed_result_file():
    """Every generated block renders a result file under version control (docs/results/ for the studies,
    benchmarks/results/ for the timings and the identification), not text captured from a command; only the
    experiments' list is made from the code (the registry's sources)."""
    tracked = set(subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True).stdout.split())
    for b in BLOCKS:
        p = b.result_path()
        if b.kind == "code":
            assert b.name == "scenarios", b
            continue
        rel = str(p.relative_to(ROOT))
        assert p.exists() and (rel in tracked or not tracked), f"{b.name}: {rel} is not a committed result"


def test_every_block_equals_its_committed_result_rendered():
    """Each block, rendered from its committed result, equals the committed text exactly (the render reads
    files only: no arithmetic that rounding moves). python -m testbed.docs writes them."""
    assert docs.stale() == []


def _planted(name: str, pattern: str, group: int, modulo: int) -> dict[str, str]:
    """The file holding block ``name`` with one digit of its first ``pattern`` match changed."""
    f = BY_NAME[name].file
    text = (ROOT / f).read_text()
    body = docs.block(text, name)
    m = re.search(pattern, body)
    assert m, body
    digits = m.group(group)
    planted = body[:m.start(group)] + str((int(digits) + 1) % modulo).zfill(len(digits)) + body[m.end(group):]
    return {f: text.replace(body, planted)}


def test_a_block_edited_by_hand_is_caught():
    """One digit of a t_f in the planner table, or of a mode in the info block, changed in the docs: found."""
    assert docs.stale(_planted("planner", r"\| (\d+)\.(\d{4}) \|", 2, 10000)) == ["planner"]
    assert docs.stale(_planted("info", r"modes \(Hz\)\s+(\d+)\.(\d)", 2, 10)) == ["info"]


def test_a_result_file_changed_without_its_block_is_caught():
    """A study's committed result with one number moved (PID's joint-1 RMS in the compare result) renders
    another block than the committed one: the block is stale, the others are not."""
    b = BY_NAME["compare"]
    env = copy.deepcopy(load(b.result_path()))
    env["data"]["controllers"]["pid"]["rms_theta"][0] *= 1.5
    assert docs.stale(bodies={"compare": b.render(env)}) == ["compare"]


def test_the_conclusion_follows_the_ensemble_s_verdict():
    """The README's conclusion is the ensemble's verdict in words, from the ensemble's committed result (not
    from its block's text): PWA's joint 2 planted as better there makes the committed conclusion stale, and the
    rendered one says it."""
    env = copy.deepcopy(load(BY_NAME["ensemble"].result_path()))
    v = env["data"]["ensemble"]["verdict"]["pwa"]
    assert v["axes"][1] != "better", v["axes"]
    said = lambda t: t.split("PWA is ")[1].split(" (")[0]  # noqa: E731
    assert "better than PID on joint 2" not in said(conclusion(env))
    v[v["axes"][1]] -= 1
    v["axes"][1] = "better"
    v["better"] += 1
    planted = conclusion(env)
    assert docs.stale(bodies={"conclusion": planted}) == ["conclusion"]
    assert "joint 2" in said(planted).split("better than PID on ")[1].split(";")[0]


def test_python_m_testbed_docs_check_says_the_docs_are_current_and_writes_nothing():
    """The docs build as a user runs it, in a fresh process: --check renders every block and writes nothing."""
    before = {f: (ROOT / f).read_text() for f in docs.texts()}
    r = subprocess.run([sys.executable, "-m", "testbed.docs", "--check"], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert {f: (ROOT / f).read_text() for f in before} == before


def test_each_study_result_is_its_command_s_json():
    """A study block's result holds the command that made it and that command's JSON: its ``--json`` flag, run
    from the repository; the info result is testbed info --json now (cheap), up to the paths made portable, as
    the block prints it (3-5 significant digits: the full floats are the CPU's and BLAS's rounding, issue 55)."""
    from testbed.cli.info_command import render
    from testbed.docs.result_files import portable

    for b in BLOCKS:
        if b.kind == "study" and b.command:
            env = load(b.result_path())
            assert env["command"] == list(b.command) and "--json" in b.command, b.name
    r = cli("info", "--json")
    assert r.returncode == 0, r.stderr
    assert render(json.loads(portable(r.stdout))) == render(load(BY_NAME["info"].result_path())["data"])


def test_rerunning_a_study_block_writes_the_committed_result_again(tmp_path, monkeypatch):
    """``python -m testbed.docs --results info``'s step, into a temporary results folder: the info study rerun in
    a fresh process gives the committed data as its block prints it (its digits; the full floats are the CPU's
    rounding), in an envelope with its command, wall time and machine; a failing command leaves no result file."""
    from testbed.cli.info_command import render
    from testbed.docs import build, result_files

    monkeypatch.setattr(result_files, "FOLDER", tmp_path)
    build.rerun(BY_NAME["info"])
    env = json.loads((tmp_path / "info.json").read_text())
    assert env["data"].keys() == load(ROOT / "docs/results/info.json")["data"].keys()
    assert render(env["data"]) == render(load(ROOT / "docs/results/info.json")["data"])
    assert env["command"] == list(BY_NAME["info"].command) and env["wall_s"] > 0 and env["machine"]["cpu_count"]
    bad = dataclasses.replace(BY_NAME["info"], name="bad", command=("-m", "testbed.cli", "info", "--robot", "nope"))
    with pytest.raises(SystemExit, match="failed"):
        build.rerun(bad)
    assert not (tmp_path / "bad.json").exists()


SUBCOMMANDS = ("plan", "simulate", "compare", "certify", "budget", "campaign", "identify", "info", "sweep",
               "export-urdf")
TIMING = re.compile(r"\b(\d+(\.\d+)?|a few|two|three|several)\s+(minutes?|seconds?|min)\b|\btakes? (about )?\d",
                    re.I)


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_help_texts_quote_no_timings(command):
    r = cli(command, "--help")
    assert r.returncode == 0, r.stderr
    text = " ".join(r.stdout.split())
    hits = [m.group(0) for m in TIMING.finditer(text)]
    assert not hits, (command, hits)


def test_the_timing_pattern_sees_a_timing():
    assert TIMING.search("runs in about two minutes") and TIMING.search("takes 240 s") and not TIMING.search(
        "a servo period of 1 ms")


# Every number in the READMEs' prose (outside the generated blocks, code spans and fenced commands) is a constant
# whose definition is named here and must still read so there, a name (a robot, a year, a port), or a small count.
# A measured number belongs in a block that python -m testbed.docs writes; one typed into the prose fails this test.
CONSTANTS: dict[str, tuple[str, str] | None] = {
    "0.02": ("testbed/study_defaults.py", "DEFAULT_LAM = 0.02"),
    "4.238": ("models/m16ib/comparison.json", "[0.02, 4.238]"),
    "18.37": ("models/m16ib/robot.json", "18.37 kg"),
    "0.05": ("testbed/identify/stage2.py", "LOG_STEP = 0.05"),
    "0.8": ("testbed/identify/home.py", "Start(0.0, 0.8)"),
    "1.25": ("testbed/identify/home.py", "Start(0.0, 1.25)"),
    "30": ("testbed/identify/home.py", "Start(0.030)"),
    "100": ("scenarios/identify_k0_floor.py", "Start(0.100)"),
    "0.10": ("scenarios/identify_k0_floor.py", "GOAL = 0.10"),
    "0.1": ("scenarios/pid_row_floor.py", '"payload_rel": 0.001'),
    "1.5": ("tests/test_testbed/test_delta.py", "(ratio <= 1.5)"),
    "48": ("testbed/identify/home.py", "(48,)"),
    "25": ("models/m16ib/printed_gains.json", "\"eta\": 25.0"),
    "150": ("models/m16ib/prior.json", "150..220 kg"),
    "220": ("models/m16ib/prior.json", "150..220 kg"),
    "5e6": ("models/m16ib/prior.json", '"hi": 5000000.0'),
    "50": ("testbed/reference/flexible.py", "END_S = 0.05"),
    "500": ("scenarios/toys.py", "Q_pos=(500.0,)"),
    "90": ("testbed/identify/home.py", "Z_SIGMA = 1.645  # the intervals are 90 %"),  # the 90 % intervals
    "80": ("testbed/studies/ensemble.py", "HELD = 0.8"),
    "95": ("testbed/studies/ensemble.py", "np.percentile(R, 95"),
    "93": ("tests/test_testbed/test_robots.py", '("2dof", 93'),
    "380": ("tests/test_testbed/test_bad_input.py", ">= 380"),
    "3600": ("testbed/time_budget.py", "TIME_BUDGET_S = 3600.0"),
    # names, not quantities: FANUC M-16iB/20, the PUMA 560, the sources' years, Ray's port, a screenshot's size
    **dict.fromkeys(("16", "20", "560", "1986", "1994", "2013", "6379", "1600"), None),
}
REFERENCE = re.compile(r"\b(?:[Ee]qs?\.|Tables?|Figs?\.|Sec\.|section|[Rr]ef\.|Ch\.|[Rr]ound|[Ss]tage|issues?)\s*"
                       r"\[?\d+(?:\.\d+)*\]?(?:-\d+(?:\.\d+)*)?(?:,\s*\d+(?:\.\d+)*)*")


def prose_numbers(text: str) -> list[str]:
    """The numbers of ``text``'s prose: outside generated blocks, fenced code, code spans and citations
    (eq. (2.25), Table 5.1, Fig. 3.5, ref. [15]); small counts (0-10, joints and the like) are left out."""
    text = re.sub(r"<!-- BEGIN (\S+) -->\n.*?<!-- END \1 -->", "", text, flags=re.S)
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    text = re.sub(r"`[^`]*`", "", text)
    text = re.sub(r"\((?:eqs?\. )?\d+\.\d+\)", "", text)
    text = re.sub(r"\[\d+\]", "", REFERENCE.sub("", text))
    found = (t.rstrip(".,") for t in re.findall(r"(?<![\w.])\d[\d.,]*(?:e-?\d+)?", text))
    return [t for t in found if not re.fullmatch(r"(?:10|\d)", t)]


PROSE = ["README.md", "CHANGELOG.md", "models/README.md", *sorted(str(p.relative_to(ROOT)) for p in
                                                                   (ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("readme", PROSE)
def test_every_number_in_the_prose_is_a_named_constant(readme):
    """A number typed into the prose is either a constant whose definition still reads so, or a name; the
    measured ones live in the generated blocks."""
    typed = sorted(set(prose_numbers((ROOT / readme).read_text())) - set(CONSTANTS))
    assert not typed, f"{readme}: numbers in the prose that no code writes: {typed} (move them into a block)"


@pytest.mark.parametrize("number", [k for k, v in CONSTANTS.items() if v is not None])
def test_each_constant_the_prose_quotes_still_reads_so_in_the_code(number):
    path, snippet = CONSTANTS[number]
    assert snippet in (ROOT / path).read_text(), f"README quotes {number}, but {path} no longer has {snippet!r}"


def test_a_planted_measurement_in_the_prose_is_caught():
    text = (ROOT / "docs/identification.md").read_text().replace("# Identification\n",
                                                                  "# Identification\n\nPID lands at 1.48x.\n")
    assert "1.48" in prose_numbers(text) and "1.48" not in CONSTANTS
    assert prose_numbers("(eq. (2.25), Table 5.1, Fig. 3.5, ref. [15], `K = 7.5`)") == []


README_LINES = 300  # the README guides; what explains lives in docs/


def test_the_readme_is_a_guide_of_at_most_300_lines_that_links_every_doc():
    """The README holds the quickstart, the results, the CLI, the API and the way to the rest: at most
    README_LINES lines, and every file in docs/*.md is linked from it (none is orphaned, none is dead)."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= README_LINES, len(text.splitlines())
    linked = set(re.findall(r"\]\((docs/[\w.-]+\.md)\)", text))
    present = {str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md")}
    assert linked == present, (sorted(present - linked), sorted(linked - present))
    for name in ("## Install and quickstart", "## Results", "## Command line", "## Python API"):
        assert name in text, name


GAP_ROUNDING = 1e-8  # "numpy vs solver": |lambda_min(numpy) - mu (solver)| / |mu|, Clarabel's own tolerance (1e-8)


def last_place(text: str) -> float:
    """One unit in the last printed place of the number ``text`` (``0.988`` -> 1e-3, ``2.9e-11`` -> 1e-12)."""
    mant, _, exp = text.lower().partition("e")
    decimals = len(mant.partition(".")[2])
    return 10.0 ** (int(exp or 0) - decimals)


def same_cell(committed: str, now: str, column: str) -> bool:
    """A cell of the certify block as reproducible as it is: text cells exactly; numbers within one unit of the
    committed cell's last printed place (a rounding boundary may move the last digit on another BLAS or CPU);
    the "numpy vs solver" gap, a rounding-level number (measured 2.9e-11 here, 5.7e-11 on another machine),
    only as being below GAP_ROUNDING on both."""
    import math

    try:
        a, b = float(committed), float(now)
    except ValueError:
        return committed == now
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if column == "numpy vs solver":
        return a <= GAP_ROUNDING and b <= GAP_ROUNDING
    return abs(a - b) <= last_place(committed) * (1 + 1e-9)


def _cells(row: str) -> list[str]:
    return [c.strip() for c in row.strip().strip("|").split("|")]


def test_the_certify_block_s_toy_rows_are_what_the_code_gives():
    """The certify block (docs/certificates.md) regenerated where it is cheap: each toy row equals its certificate
    now (issue 41: the committed table said a row the code no longer gave), each cell to what rounding may move
    it (same_cell; issue 55: the gap cell, compared as text, failed on another machine), but for the solve
    time."""
    block = docs.committed("certify").splitlines()
    header = _cells(next(ln for ln in block if ln.startswith("| controller ")))
    committed = [ln for ln in block if ln.startswith("| toy ")]
    assert len(committed) == 2, committed
    from scenarios.certificates import row, row_text, toy_cases

    now = [row_text(row(label, ctl)) for label, ctl in toy_cases()]
    for row_c, row_n in zip(committed, now):
        cells_c, cells_n = _cells(row_c)[:-1], _cells(row_n)[:-1]  # the last cell ends with the wall time
        assert len(cells_c) == len(cells_n) == len(header) - 1, (row_c, row_n)
        assert _cells(row_c)[-1].rsplit(",", 1)[0] == _cells(row_n)[-1].rsplit(",", 1)[0]  # solver and status
        bad = [(h, c, n) for h, c, n in zip(header, cells_c, cells_n) if not same_cell(c, n, h)]
        assert not bad, bad


def test_the_cell_comparison_catches_a_moved_digit():
    """same_cell's tolerance: one unit in the last place passes, two fail; the gap passes at any value below
    its rounding level and fails above it."""
    assert same_cell("0.988", "0.989", "decay") and not same_cell("0.988", "0.990", "decay")
    assert same_cell("0.000972", "0.000973", "margin") and not same_cell("0.000972", "0.000975", "margin")
    assert same_cell("2.9e-11", "5.7e-11", "numpy vs solver") and not same_cell("2.9e-11", "3e-6", "numpy vs solver")
    assert same_cell("nan", "nan", "margin") and not same_cell("nan", "0.1", "margin")
    assert not same_cell("certified", "not certified", "status")


def test_ci_runs_the_readme_s_test_command():
    """.ci/run runs the README's second quickstart command, as written (the two cannot drift apart)."""
    block = re.search(r"## Install and quickstart\s+```bash\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    command = block.group(1).strip().splitlines()[1]
    assert command.startswith("python -m pytest"), command
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert command in ci, (command, ci)
