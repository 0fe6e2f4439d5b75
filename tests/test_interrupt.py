"""Ctrl-C: a real SIGINT to a command running in its own process.

Each case starts the command in a subprocess, waits until it is at work
(a line it prints on stderr, then a moment), sends SIGINT to that process
only (as a test harness or ``kill -INT`` would; a terminal's Ctrl-C also
reaches the children, which ignore it or are ended alike), and checks: exit
130, the last line on stderr ``mlcms CMD: interrupted``, no traceback, no
process of the run left (each is found by a marker in its environment), the
previous outputs as they were and no temporary folder left
(docs/testing.md, "Ctrl-C").
"""

import os
import signal
import subprocess
import sys
import threading
import time
import uuid

import pytest

from mlcms import ROOT

#: Runs ``mlcms.cli.main`` with ``build/`` moved to argv[1] (the benches
#: write there), so that a test never touches the tree's own build/.
LAUNCH = """
import sys
from pathlib import Path
import mlcms, mlcms.bench, mlcms.commands.loopback as lb
b = Path(sys.argv[1])
mlcms.BUILD = mlcms.bench.BUILD = lb.BUILD = b
import mlcms.toolchain as t
t.BUILD = b
import os
if os.environ.get("MLCMS_TEST_LOADER"):     # mlcms program: a loader that blocks as a flash write does
    import mlcms.commands.program as program
    program.loader = lambda: os.environ["MLCMS_TEST_LOADER"]
sys.argv = ["mlcms", *sys.argv[2:]]
sys.exit(__import__("mlcms.cli").cli.main())
"""


def _marked(tag):
    """Processes whose environment holds ``tag`` (the run's, however deep)."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                if tag.encode() in f.read():
                    found.append(int(entry))
        except OSError:
            pass
    return found


def interrupt(argv, marker, build, delay=1.0, timeout=120, processes=1, wait=30, env=None):
    """Run ``mlcms argv``, SIGINT it ``delay`` s after ``marker`` shows on
    stderr (a progress bar's text too, before its line ends) and at least
    ``processes`` processes of the run are alive (itself included: a tool
    under way); returns ``(exit status, stderr, processes of the run seen
    at work, processes of the run left afterwards)``. ``env``: more of the
    run's environment."""
    tag = f"MLCMS_TEST_RUN={uuid.uuid4().hex}"
    env = {**os.environ, "PYTHONPATH": str(ROOT), tag.split("=")[0]: tag.split("=")[1], **(env or {})}
    with subprocess.Popen([sys.executable, "-c", LAUNCH, str(build), *argv], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) as p:
        chunks = []

        def read():
            while chunk := os.read(p.stderr.fileno(), 65536):
                chunks.append(chunk)

        def text():
            return b"".join(chunks).decode(errors="replace")

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        try:
            t0 = time.monotonic()
            while marker not in text():
                assert p.poll() is None, f"{argv} ended before {marker!r}: {text()[-2000:]}"
                assert time.monotonic() - t0 < timeout, f"no {marker!r} within {timeout} s"
                time.sleep(0.05)
            while len(at_work := _marked(tag)) < processes:
                assert p.poll() is None, f"{argv} ended before {processes} processes ran"
                assert time.monotonic() - t0 < timeout, f"not {processes} processes within {timeout} s"
                time.sleep(0.1)
            time.sleep(delay)
            assert p.poll() is None, f"{argv} ended before the SIGINT"
            p.send_signal(signal.SIGINT)
            code = p.wait(timeout=wait)
        finally:
            if p.poll() is None:            # a failed case: end what it left
                for pid in _marked(tag):
                    os.kill(pid, signal.SIGKILL)
                p.wait()
            reader.join(timeout=5)
    time.sleep(0.5)
    return code, text(), at_work, _marked(tag)


def _no_staging_left(*folders):
    for folder in folders:
        if folder.exists():
            assert not [p for p in folder.rglob(".staging-*")], f"a temporary folder left in {folder}"


def test_ctrl_c_in_verilog_leaves_the_old_files_as_they_were(tmp_path):
    out = tmp_path / "v"
    out.mkdir()
    for name in ("platform.v", "ground.v", "selftest.v"):
        (out / name).write_text(f"old {name}\n")
    code, err, _, left = interrupt(["verilog", "--out", str(out), "--clk-hz", "30000000"], "[3/",
                                   tmp_path / "build", delay=0.5)
    assert (code, err.splitlines()[-1], left) == (130, "mlcms verilog: interrupted", [])
    assert "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["ground.v", "platform.v", "selftest.v"]
    assert all((out / n).read_text() == f"old {n}\n" for n in ("platform.v", "ground.v", "selftest.v"))
    _no_staging_left(out)


@pytest.mark.long(25)
def test_ctrl_c_in_build_ends_yosys_and_nextpnr_and_leaves_the_old_tree(tmp_path):
    out = tmp_path / "b"
    (out / "boards" / "icebreaker" / "selftest").mkdir(parents=True)
    (out / "summary.json").write_text("old\n")
    (out / "boards" / "icebreaker" / "selftest" / "selftest.bin").write_text("old bitstream\n")
    code, err, at_work, left = interrupt(["build", "--no-cores", "--design", "selftest", "--out", str(out)],
                                         "synthesise", tmp_path / "build", delay=0.3, processes=4)
    assert len(at_work) >= 4, "the SIGINT came before the toolchain ran (two pool workers and a tool)"
    assert (code, err.splitlines()[-1], left) == (130, "mlcms build: interrupted", [])
    assert "Traceback" not in err
    assert (out / "summary.json").read_text() == "old\n"
    assert (out / "boards" / "icebreaker" / "selftest" / "selftest.bin").read_text() == "old bitstream\n"
    assert sorted(p.name for p in out.iterdir()) == ["boards", "summary.json"]
    _no_staging_left(out)


@pytest.mark.long(15)
def test_ctrl_c_in_a_bench_ends_its_synthesis_and_keeps_the_old_json(tmp_path):
    build = tmp_path / "build"
    (build / "bench").mkdir(parents=True)
    (build / "bench" / "cpt.json").write_text("{\"old\": 1}\n")
    # cpt's bench ends in the iCE40 synthesis of its two cores (YoWASP Yosys)
    code, err, at_work, left = interrupt(["bench", "cpt", "--quick"], "bench cpt", build, delay=1.0,
                                         processes=2)
    assert len(at_work) >= 2, "the SIGINT came before Yosys ran"
    assert (code, err.splitlines()[-1], left) == (130, "mlcms bench: interrupted", [])
    assert "Traceback" not in err
    assert (build / "bench" / "cpt.json").read_text() == "{\"old\": 1}\n"
    assert sorted(p.name for p in (build / "bench").iterdir()) == ["cpt.json"]


@pytest.mark.long(15)
def test_ctrl_c_in_cpt_makes_no_out_folder(tmp_path):
    out = tmp_path / "new" / "cpt"
    code, err, _, left = interrupt(["cpt", "--out", str(out)], "cpt study", tmp_path / "build", delay=2.0)
    assert (code, err.splitlines()[-1], left) == (130, "mlcms cpt: interrupted", [])
    assert "Traceback" not in err
    assert not (tmp_path / "new").exists() or not any((tmp_path / "new").iterdir())
    assert not out.exists()


@pytest.mark.long(20)
def test_ctrl_c_in_a_verilator_compile_ends_make_and_its_compilers(tmp_path, sim_name):
    if sim_name != "verilator":
        pytest.skip("the compile of interest is Verilator's (make and g++)")
    # a clock of its own: a design no cache holds, so that make runs
    code, err, at_work, left = interrupt(
        ["loopback", "--hdl", "--packets", "25", "--clk-hz", "24756013"], "building the loopback design",
        tmp_path / "build", delay=2.0, timeout=120, processes=3)
    assert len(at_work) >= 3, "the SIGINT came before Verilator or make ran"
    assert (code, err.splitlines()[-1], left) == (130, "mlcms loopback: interrupted", [])
    assert "Traceback" not in err


@pytest.mark.long(30)
def test_ctrl_c_in_a_bench_of_threads_starts_none_of_its_queued_runs(tmp_path, sim_name):
    """`mlcms bench system` runs two system benches at a time on threads; a
    thread still emitting when Ctrl-C comes would start its compile after
    it, and the queued runs would follow: the command ends them all."""
    build = tmp_path / "build"
    code, err, at_work, left = interrupt(["bench", "system", "--quick"], "bench system", build, delay=2.0,
                                         processes=3, timeout=200)
    assert len(at_work) >= 3, "the SIGINT came before a compile ran"
    assert (code, err.splitlines()[-1], left) == (130, "mlcms bench: interrupted", [])
    assert "Traceback" not in err
    assert not (build / "bench").exists()


@pytest.mark.long(20)
@pytest.mark.parametrize("argv, marker", [
    (["control", "--quick"], "control study"),
    (["manipulator", "--quick"], "manipulator study"),
    (["actuator", "--quick"], "mlcms actuator"),
], ids=["control", "manipulator", "actuator"])
def test_ctrl_c_in_a_study_makes_no_out_folder_and_is_one_line(tmp_path, argv, marker):
    """The studies that the cases above do not reach: each interrupted while at
    work, before it writes anything."""
    out = tmp_path / "new" / argv[0]
    code, err, _, left = interrupt([*argv, "--out", str(out)], marker, tmp_path / "build", delay=1.5)
    assert (code, err.splitlines()[-1], left) == (130, f"mlcms {argv[0]}: interrupted", []), err[-2000:]
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.long(15)
def test_ctrl_c_in_system_ends_the_simulator_and_leaves_the_old_outputs(tmp_path):
    """Interrupted while the simulator runs (the design configured over the
    simulated UART; the compiled design is the tree's, in build/sim/, as the
    other system tests use it)."""
    out = tmp_path / "system"
    out.mkdir()
    for name in ("system.json", "run.json", "system_delays.png"):
        (out / name).write_text(f"old {name}\n")
    code, err, at_work, left = interrupt(["system", "--packets", "200", "--out", str(out)], "configuring over the UART",
                                         ROOT / "build", delay=1.0, processes=2, timeout=300)
    assert len(at_work) >= 2, "the SIGINT came before the simulator ran"
    assert (code, err.splitlines()[-1], left) == (130, "mlcms system: interrupted", []), err[-2000:]
    assert "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["run.json", "system.json", "system_delays.png"]
    assert all((out / n).read_text() == f"old {n}\n" for n in ("system.json", "run.json", "system_delays.png"))
    _no_staging_left(out)


def test_ctrl_c_in_program_ends_the_loader(tmp_path):
    """No board here: a loader that blocks as a flash write does (and says it
    began), put in place of openFPGALoader; the bitstream it reads is left
    as it was."""
    bitstream = tmp_path / "ground.bin"
    bitstream.write_bytes(b"\xff\x00\x00\xff")
    began = tmp_path / "began"
    loader = tmp_path / "openfpgaloader-cli"
    loader.write_text(f"#!/bin/sh\necho \"$@\" > {began}\nexec sleep 60\n")
    loader.chmod(0o755)
    code, err, at_work, left = interrupt(
        ["program", "--board", "icebreaker", "--design", "ground", "--bitstream", str(bitstream)],
        "mlcms program: writing ground", tmp_path / "build", delay=0.5, processes=2,
        env={"MLCMS_TEST_LOADER": str(loader)})
    assert len(at_work) >= 2 and began.read_text() == f"-b ice40_generic -f {bitstream}\n", \
        "the SIGINT came before the loader ran"
    assert (code, err.splitlines()[-1], left) == (130, "mlcms program: interrupted", []), err[-2000:]
    assert "Traceback" not in err
    assert bitstream.read_bytes() == b"\xff\x00\x00\xff"
