"""The README as a contract: its shell blocks run as a user types them, and the figures it quotes
are the ones measured.

Every ```sh block of README.md is run, command by command and in order, by ``readme_shell``
against the built-in vehicle, in a temporary copy of the repository's root (outputs such as
``out/paper`` land there). The commands are read from README.md at collection, so an edited
README is what is run. Ports are the README's own (udp 14540 and 14550, tcp 5760): one README
run at a time holds them (a lock file), and a run whose udp ports another program holds, or to
which another vehicle already sends, fails saying so.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from readme_shell import README, ROOT, Command, Shell, commands, make_recipe

import sitl

pytestmark = pytest.mark.readme

RESULTS = ROOT / "benchmarks" / "RESULTS.md"
SITL_RUN_ENV = "MAVPLAN_README_SITL"
SITL_BUILDS = {"PX4_AUTOPILOT_DIR": "px4", "ARDUPILOT_DIR": "arducopter"}
"""The environment variable a README command sets to a SITL tree -> the build (tests/sitl.py)."""
GCS_URL = "udpin://0.0.0.0:14550"
FLEET_INSTANCES = (1, 2, 3)
"""The ``--instance`` numbers of the README's fleet of built-in vehicles: PX4 SITL's instances
1-3 send to the same udp ports (14541-14543), so the README run holds their locks."""
PORTS = (14540, 14550, *(14540 + i for i in FLEET_INSTANCES))
"""The udp ports the README's commands listen on: fly's default, a second ground station's and
the fleet's (ArduPilot SITL's tcp 5760, a server's, is its launcher's to bind, and says so when
it cannot)."""
HEARD_S = 2.5
"""Wall seconds udp 14540 is listened to for another vehicle (a heartbeat a second) before."""

COMMANDS = commands()


def _sitl_build(command: Command) -> str | None:
    m = re.match(r"(\w+)=\S+\s", command.text)
    return SITL_BUILDS.get(m.group(1)) if m else None


def _skip_reason(command: Command) -> str | None:
    """Why ``command`` is not run here, or None."""
    if command.kind == "example":
        return f"{command.where} is an example to copy with one's own file ({command.comment})"
    if command.kind == "make" and command.text.split()[1:] == ["test"]:
        return "make test runs this suite: running it from inside the suite would recurse"
    block = [c for c in COMMANDS if c.block == command.block and c.line <= command.line]
    if any(_sitl_build(c) for c in block):  # the block's vehicle is a real autopilot
        if not os.environ.get(sitl.SITL_ENV):
            return f"real SITL: set {sitl.SITL_ENV} to a folder of SITL builds (as ../shared/sitl)"
        if not os.environ.get(SITL_RUN_ENV):
            return (
                "real SITL: this block flies the paper plan on a real autopilot for minutes, "
                f"beyond the suite's budget (tests/test_real_*.py fly the same launchers); "
                f"{SITL_RUN_ENV}=1 runs it"
            )
    return None


def _param(command: Command):
    marks = []
    reason = _skip_reason(command)
    if reason:
        marks.append(pytest.mark.skip(reason=reason))
    return pytest.param(command, marks=marks, id=f"{command.where} {command.text[:60]}")


@pytest.fixture(scope="module")
def shell() -> Iterator[Shell]:
    """One terminal for the whole README, holding its ports (and the PX4 SITL instances that
    share them); the vehicles stopped at the end."""
    lock = Path(tempfile.gettempdir()) / "mavplan-readme.lock"
    with contextlib.ExitStack() as stack:
        held = stack.enter_context(lock.open("w"))
        fcntl.flock(held, fcntl.LOCK_EX)  # another README run on this machine: wait for it
        stack.enter_context(sitl.holding_instances("px4", FLEET_INSTANCES))
        tmp = stack.enter_context(tempfile.TemporaryDirectory(prefix="readme-"))
        busy = [str(p) for p in PORTS if not sitl._free(socket.SOCK_DGRAM, p)]
        assert not busy, f"the README's udp ports are in use on this machine: {', '.join(busy)}"
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("0.0.0.0", 14540))
            s.settimeout(HEARD_S)
            with contextlib.suppress(TimeoutError):
                _, sender = s.recvfrom(1024)
                pytest.fail(f"a vehicle at {sender} already sends to udp 14540, the README's port")
        terminal = Shell(Path(tmp))
        try:
            yield terminal
        finally:
            terminal.stop_vehicle()


@pytest.mark.parametrize("command", [_param(c) for c in COMMANDS])
def test_readme_command(shell: Shell, command: Command) -> None:
    """Each README command runs as written (see tests/readme_shell.py for how)."""
    text = command.text
    build = _sitl_build(command)
    if build:
        name = re.match(r"\w+", text).group(0)
        text = re.sub(r"^\w+=\S+", f"{name}={sitl.build_dir(build)}", text)
    if command.kind == "make":
        for recipe in make_recipe(command.text.split()[1]):
            shell.run(recipe, command.where)
    elif command.kind == "vehicle":
        shell.start_vehicle(text, command.where, beside=command.beside)
    elif command.kind == "interrupted":
        # a PX4 SITL of another test would be heard on 14550 too (and taken for the vehicle)
        with sitl.gcs_port(exclusive=True) if GCS_URL in text else contextlib.nullcontext():
            shell.interrupted(text, command.where)
    else:
        shell.run(text, command.where)


# ---------------------------------------------------------------- figures quoted from RESULTS.md
CITATION = re.compile(r"RESULTS\.md, (\w+), (\d{4}-\d{2}-\d{2}), (\d+) cores[);]")
"""How the README cites a measured figure: ``(RESULTS.md, SECTION, DATE, N cores)`` after it,
SECTION a ``<!-- SECTION -->`` of benchmarks/RESULTS.md, DATE and N its ``_Ran ..._`` line's."""
MENTION = re.compile(r"(?<![/`])RESULTS\.md,")
"""A mention of RESULTS.md that reads as a citation (not a path in code or a link)."""
NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.]*\w)")


def _sections(text: str) -> dict[str, str]:
    return dict(re.findall(r"<!-- (\w+) -->\n(.*?)<!-- /\1 -->", text, re.S))


def _cited(readme: str) -> list[tuple[str, str, str, str]]:
    """(quoted text, section, date, cores) for each citation of RESULTS.md in ``readme``: the
    text is the sentence before the citation, from the previous citation in it, without
    inline code (commands and file names are not figures)."""
    cited = []
    for paragraph in re.split(r"\n\s*\n|\n(?=- )", readme):
        for sentence in re.split(r"(?<=[.!?])\s+(?=[A-Z*`(])", " ".join(paragraph.split())):
            start = 0
            for m in CITATION.finditer(sentence):
                quoted = re.sub(r"`[^`]*`", "", sentence[start : m.start()])
                cited.append((quoted, *m.groups()))
                start = m.end()
    return cited


def _matches(figure: str, numbers: list[float]) -> bool:
    """``figure`` as quoted is one of ``numbers`` rounded to the digits it shows."""
    digits = len(figure.partition(".")[2])
    return any(abs(float(figure) - x) <= 0.5 * 10.0**-digits + 1e-9 for x in numbers)


def test_readme_figures_are_those_of_the_results_section_they_cite() -> None:
    """Every figure the README quotes from benchmarks/RESULTS.md is in the section it cites,
    whose run has the date and core count the README gives: a rerun that changes a number
    fails here until the README quotes the new one."""
    sections = _sections(RESULTS.read_text())
    readme = README.read_text()
    cited = _cited(readme)
    flat = " ".join(readme.split())
    unread = [flat[m.start() : m.start() + 60] for m in MENTION.finditer(flat)]
    unread = [u for u in unread if not CITATION.match(u)]
    assert not unread, f"citations not as CITATION reads them: {unread}"
    assert cited
    wrong = []
    for quoted, name, date, cores in cited:
        section = sections.get(name)
        if section is None:
            wrong.append(f"no section {name!r} in RESULTS.md (cited after {quoted!r})")
            continue
        ran = re.search(r"_Ran (\d{4}-\d{2}-\d{2}) .*?, (\d+) cores,", section)
        if ran is None or ran.groups() != (date, cores):
            wrong.append(f"{name} ran {ran and ran.groups()}, not ({date}, {cores}): {quoted!r}")
        numbers = [float(n) for n in re.findall(r"\d+(?:\.\d+)?", section)]
        missing = [f for f in NUMBER.findall(quoted) if not _matches(f, numbers)]
        if missing:
            wrong.append(f"{', '.join(missing)} of {quoted!r} are not in section {name}")
    assert not wrong, "\n".join(wrong)


def test_citations_are_read_as_written() -> None:
    """The reading of a citation: its sentence's figures, outside code, each number once."""
    text = (
        "Intro 3 s. The `--n 40` plan takes 0.02 s and 9.6 s (RESULTS.md, speed, 2026-01-02,"
        " 2 cores), then 63 s (7 of 8, RESULTS.md, other, 2026-01-03, 4 cores).\n\n- 5 s"
        " untouched, in `benchmarks/RESULTS.md`, and RESULTS.md, badly cited."
    )
    cited = _cited(text)
    assert cited == [
        ("The  plan takes 0.02 s and 9.6 s (", "speed", "2026-01-02", "2"),
        (", then 63 s (7 of 8, ", "other", "2026-01-03", "4"),
    ]
    assert len(MENTION.findall(text)) == 3
    assert NUMBER.findall(cited[0][0]) == ["0.02", "9.6"]
    assert _matches("9.6", [9.572]) and _matches("63", [63.073]) and _matches("0.02", [0.016])
    assert not _matches("7", [9.572]) and not _matches("0.95", [1.04])


# ------------------------------------------------------- figures checked by running what they say
def _said(pattern: str) -> re.Match:
    """The README's sentence ``pattern`` (whitespace-insensitive), which a test checks."""
    m = re.search(pattern, " ".join(README.read_text().split()))
    assert m, f"the README no longer says {pattern!r}: check its figures here anew"
    return m


def test_readme_output_examples_are_what_its_commands_print(shell: Shell) -> None:
    """Each example of output the README quotes (``e.g. *...*``) is printed by the README's
    commands as they ran above (so this runs after test_readme_command)."""
    quotes = re.findall(r"e\.g\. \*([^*]+)\*", " ".join(README.read_text().split()))
    printed = " ".join(" ".join(shell.outputs.values()).split())
    assert quotes
    assert [q for q in quotes if q not in printed] == []


def test_readme_demo_figures_are_what_make_demo_printed(shell: Shell) -> None:
    said = _said(
        r"flown K equals the planned K \((\d+) of (\d+)\) and the top ground speed is "
        r"([\d.]+) m/s"
    )
    demo = next(c for c in COMMANDS if c.kind == "make" and c.text.split()[1:] == ["demo"])
    printed = shell.outputs[demo.where]
    k = re.search(r"^flown\s+K = (\d+) of (\d+) planned", printed, re.M)
    top = re.search(r"^speed\s+max ([\d.]+) m/s", printed, re.M)
    assert k and top, printed
    assert k.groups() == said.groups()[:2]
    assert f"{float(top.group(1)):.1f}" == said.group(3)


def test_readme_fig2_figures_are_those_of_the_bundled_layout() -> None:
    """Fig. 2 as `mavplan reproduce` plans it (margin 0, the paper's schemes at T = 400 s)."""
    from mavplan.experiments import METHODS, Setup, paper_plan, paper_scenario

    said = _said(
        r"At T = (\d+) s on the bundled layout greedy \([^)]*\) visits all (\d+) with a "
        r"([\d.]+) km path, the strip (\d+) and the zig-zag (\d+) with the whole (\d+) km"
    )
    setup = Setup()
    one = paper_scenario(setup)
    greedy, strip, zigzag = (paper_plan(one, m, setup.solver) for m in METHODS)
    assert f"{setup.t_fig2_s:g}" == said.group(1)
    assert (greedy.k, f"{greedy.length_m / 1000:.1f}") == (int(said.group(2)), said.group(3))
    assert (strip.k, zigzag.k) == (int(said.group(4)), int(said.group(5)))
    budget_km = setup.v_max_m_s * setup.t_fig2_s / 1000
    assert f"{budget_km:g}" == said.group(6)
    assert strip.length_m == pytest.approx(budget_km * 1000) == zigzag.length_m


def test_readme_turn_radii_are_those_of_a_30_degree_bank() -> None:
    from mavplan.scenario import DEFAULT_BANK_DEG, turn_radius_for_bank

    said = _said(r"plans a (\d+)° bank \(ρ = ([\d.]+) m at (\d+) m/s\)")
    px4 = _said(r"turning at the (\d+)° bank's radius at (\d+) m/s \((\d+) m\)")
    assert float(said.group(1)) == float(px4.group(1)) == DEFAULT_BANK_DEG
    rho = turn_radius_for_bank(float(said.group(3)), DEFAULT_BANK_DEG)
    assert f"{rho:.1f}" == said.group(2)
    assert f"{turn_radius_for_bank(float(px4.group(2)), DEFAULT_BANK_DEG):.0f}" == px4.group(3)
